// mrid simulate FIT INPUT -o OUT.csv: the fit's joint model (any family,
// the coil's lag where fitted) driven by a user's displacement and current
// from rest at the first sample, as `mrid validate` drives it — the signal
// taken as given (no filter, no centring unless --centre). INPUT is a CSV
// with time, displacement and current columns (a velocity column optional);
// --stroke F,X simulates a sine instead.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/fit_json_arg.h"
#include "cli/stroke_flag.h"
#include "core/error.h"
#include "damper/damper.h"
#include "io/csv.h"

namespace mrid::cli {

namespace {

namespace fs = std::filesystem;

struct SimulateArgs {
  std::string fit_json, input, out;
  std::string t_column = "t_s", x_column = "x_mm", v_column = "v_mm_s", current_column = "current_a";
  bool v_column_given = false, derive_velocity = false, centre = false, quiet = false;
  std::optional<double> current_a;
  std::string stroke;
  double rate_hz = 1000.0, cycles = 5.0;
};

struct Signal {
  Eigen::VectorXd t, x, v, i;
  bool v_given = false;
};

// The cells of a CSV line, trimmed and unquoted (to see which columns the header has).
std::vector<std::string> cells_of(const std::string& line) {
  const char sep = line.find(',') != std::string::npos ? ',' : (line.find(';') != std::string::npos ? ';' : '\t');
  std::vector<std::string> cells;
  std::size_t start = 0;
  while (start <= line.size()) {
    const std::size_t end = std::min(line.find(sep, start), line.size());
    std::string c = line.substr(start, end - start);
    const auto blank = [](char ch) { return ch == ' ' || ch == '\t' || ch == '\r' || ch == '"'; };
    while (!c.empty() && blank(c.front())) c.erase(c.begin());
    while (!c.empty() && blank(c.back())) c.pop_back();
    cells.push_back(c);
    start = end + 1;
  }
  return cells;
}

// The header line as read_csv finds it: the first holding the time and
// displacement names.
std::vector<std::string> header_of(const fs::path& file, const SimulateArgs& a) {
  std::ifstream in(file);
  if (!in) throw Error(file.string() + ": cannot open the input signal");
  std::string line;
  while (std::getline(in, line)) {
    const std::vector<std::string> cells = cells_of(line);
    const auto has = [&](const std::string& name) { return std::find(cells.begin(), cells.end(), name) != cells.end(); };
    if (has(a.t_column) && has(a.x_column)) return cells;
  }
  throw Error(file.string() + ": no header line names the time column '" + a.t_column +
              "' and the displacement column '" + a.x_column + "' (--time-column, --x-column)");
}

Signal read_signal(const SimulateArgs& a) {
  const fs::path file = a.input;
  if (!fs::is_regular_file(file)) throw Error(file.string() + ": no input signal file here");
  const std::vector<std::string> header = header_of(file, a);
  const auto has = [&](const std::string& name) { return std::find(header.begin(), header.end(), name) != header.end(); };
  const bool use_v = !a.derive_velocity && (a.v_column_given || has(a.v_column));
  if (use_v && !has(a.v_column))
    throw Error(file.string() + ": no velocity column '" + a.v_column + "' (--v-column)");
  const bool use_i = !a.current_a;
  if (use_i && !has(a.current_column))
    throw Error(file.string() + ": no current column '" + a.current_column +
                "' (name it with --current-column, or give a constant --current)");
  CsvReadOptions o;
  o.numeric = {a.t_column, a.x_column};
  if (use_v) o.numeric.push_back(a.v_column);
  if (use_i) o.numeric.push_back(a.current_column);
  const CsvTable table = read_csv(file, o);
  Signal s;
  s.t = table.column(a.t_column, file);
  s.x = table.column(a.x_column, file);
  if (s.t.size() == 0) throw Error(file.string() + ": the input signal has no samples");
  for (Eigen::Index k = 1; k < s.t.size(); ++k)
    if (!(s.t[k] > s.t[k - 1]))
      throw Error(file.string() + ":" + std::to_string(table.row_lines[static_cast<std::size_t>(k)]) + ": column '" +
                  a.t_column + "': time must increase from row to row");
  const auto finite_column = [&](const Eigen::VectorXd& c, const std::string& name) {
    for (Eigen::Index k = 0; k < c.size(); ++k)
      if (!std::isfinite(c[k]))
        throw Error(file.string() + ":" + std::to_string(table.row_lines[static_cast<std::size_t>(k)]) +
                    ": column '" + name + "': not a finite number");
  };
  finite_column(s.t, a.t_column);
  finite_column(s.x, a.x_column);
  if (use_v) {
    s.v = table.column(a.v_column, file);
    s.v_given = true;
    finite_column(s.v, a.v_column);
  }
  s.i = use_i ? table.column(a.current_column, file) : Eigen::VectorXd::Constant(s.t.size(), *a.current_a);
  if (use_i) finite_column(s.i, a.current_column);
  return s;
}

// x = X·sin(2πft) sampled at the rate, with its exact velocity.
Signal sine_signal(const SimulateArgs& a) {
  const Stroke stroke = parse_stroke(a.stroke);
  if (!a.current_a) throw Error("--stroke needs --current: the coil current of the sine");
  if (!(a.rate_hz > 0) || !std::isfinite(a.rate_hz) || a.rate_hz > 1e6)
    throw Error("--rate " + std::to_string(a.rate_hz) + ": expected a sample rate above 0 and at most 1e6 Hz");
  if (!(a.cycles > 0) || !std::isfinite(a.cycles) || a.cycles > 1e5)
    throw Error("--cycles " + std::to_string(a.cycles) + ": expected above 0 and at most 1e5 stroke cycles");
  const double samples = std::round(a.cycles * a.rate_hz / stroke.frequency_hz);
  if (samples > 1e8) throw Error("--stroke, --rate and --cycles ask for more than 1e8 samples");
  const auto n = static_cast<Eigen::Index>(samples) + 1;
  Signal s;
  s.t = Eigen::VectorXd::LinSpaced(n, 0.0, static_cast<double>(n - 1)) / a.rate_hz;
  const double w = 2 * M_PI * stroke.frequency_hz;
  s.x = stroke.amplitude_mm * (w * s.t.array()).sin();
  s.v = stroke.amplitude_mm * w * (w * s.t.array()).cos();
  s.v_given = true;
  s.i = Eigen::VectorXd::Constant(n, *a.current_a);
  return s;
}

void run_simulate(SimulateArgs& a) {
  if (a.input.empty() == a.stroke.empty())
    throw Error(a.input.empty() ? "mrid simulate needs an INPUT signal file or --stroke F,X"
                                : "INPUT '" + a.input + "' and --stroke are alternatives: give one");
  if (a.current_a && !std::isfinite(*a.current_a)) throw Error("--current: not a finite number");
  const fs::path out(a.out);
  if (fs::is_directory(out)) throw Error(out.string() + ": is a folder; -o names the CSV file to write");
  if (!out.parent_path().empty() && !fs::is_directory(out.parent_path()))
    throw Error(out.string() + ": the folder " + out.parent_path().string() + " does not exist");
  Damper damper = Damper::load(a.fit_json);
  Signal s = a.stroke.empty() ? read_signal(a) : sine_signal(a);
  if (a.centre) s.x.array() -= s.x.mean();
  if (!s.v_given) s.v = signal_velocity(s.t, s.x);
  damper.set_rk4_substeps(damper.validate_rk4_substeps(s.x));  // as validate integrates a record
  const Damper::Simulation sim = damper.simulate(s.t, s.x, s.v, s.i);

  const double tol = std::max(0.02, 0.05 * damper.current_max_a());
  const double lo = s.i.minCoeff(), hi = s.i.maxCoeff();
  if (lo < damper.current_min_a() - tol || hi > damper.current_max_a() + tol)
    std::cerr << "mrid: warning: current " << lo << " … " << hi << " A lies beyond the fitted runs' currents ("
              << damper.current_min_a() << " … " << damper.current_max_a()
              << " A): the force extrapolates the model's current dependence\n";

  std::vector<std::string> header{"t_s", "x_mm", "v_mm_s", "current_a", "coil_current_a", "force_n"};
  std::vector<Eigen::VectorXd> columns{s.t, s.x, s.v, s.i, sim.coil_current_a, sim.force_n};
  for (int j = 0; j < damper.state_count(); ++j) {
    header.push_back(damper.state_names()[static_cast<std::size_t>(j)]);
    columns.push_back(sim.states.col(j));
  }
  write_csv(out, header, columns, 17);
  if (!a.quiet)
    std::cout << "simulated " << s.t.size() << " samples with the " << damper.family() << " model of "
              << a.fit_json << "; wrote " << out.string() << "\n";
}

}  // namespace

void add_simulate_command(CLI::App& app) {
  auto a = std::make_shared<SimulateArgs>();
  auto* cmd = app.add_subcommand(
      "simulate", "Drive a fit's joint model with your own displacement and current signal (CSV out)");
  cmd->add_option("fit_json", a->fit_json, "fit.json written by `mrid fit`, or its output folder")
      ->required()
      ->transform(fit_json_path());
  cmd->add_option("input", a->input,
                  "CSV signal: time, displacement and current columns (velocity optional)");
  cmd->add_option("-o,--out", a->out, "CSV to write: t_s, x_mm, v_mm_s, current_a, coil_current_a, force_n, states")
      ->required();
  cmd->add_option("--time-column", a->t_column, "Time column [s]")->capture_default_str();
  cmd->add_option("--x-column", a->x_column, "Displacement column [mm]")->capture_default_str();
  cmd->add_option("--v-column", a->v_column,
                  "Velocity column [mm/s]; used when present, else the velocity is the 3-point derivative of x")
      ->capture_default_str()
      ->each([a](const std::string&) { a->v_column_given = true; });
  cmd->add_option("--current-column", a->current_column, "Driver's current column [A]")->capture_default_str();
  cmd->add_flag("--derive-velocity", a->derive_velocity, "Ignore a velocity column: differentiate x");
  cmd->add_option("--current", a->current_a, "Constant coil current [A] (instead of a current column)");
  cmd->add_flag("--centre", a->centre, "Remove the mean displacement before simulating");
  cmd->add_option("--stroke", a->stroke, "Simulate the sine x = X·sin(2πft) instead of INPUT: F_HZ,X_MM");
  cmd->add_option("--rate", a->rate_hz, "Sample rate of --stroke [Hz]")->capture_default_str();
  cmd->add_option("--cycles", a->cycles, "Stroke cycles of --stroke")->capture_default_str();
  cmd->add_flag("-q,--quiet", a->quiet, "No summary line");
  cmd->callback([a] { run_simulate(*a); });
}

}  // namespace mrid::cli
