// `mrid loop FIT [--tables DIR] -o DIR`: the closed-loop check of the tables
// in the seat controllers they are made for (docs/loop.md). The fit's
// damper is the plant; the controllers read the tables of DIR (or tables
// built from the fit in memory, as `mrid tables FIT` would write them).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/fit_json_arg.h"
#include "cli/output_folder.h"
#include "cli/stroke_flag.h"
#include "core/error.h"
#include "core/format.h"
#include "damper/damper.h"
#include "loop/loop.h"
#include "loop/loop_manifest.h"
#include "loop/loop_page.h"
#include "tables/tables.h"

namespace mrid::cli {

namespace {

namespace fs = std::filesystem;

struct LoopArgs {
  std::string fit_json, tables_dir, out_dir, manifest, compare_dir, stroke, current_range;
  std::vector<std::string> controllers, excitations;
  std::optional<double> mass_kg, stiffness_n_mm, rate_hz, max_change_percent;
  std::optional<int> substeps;
  bool no_report = false, table_plant = false;
};

CurrentRange parse_range(const std::string& text) {
  const auto comma = text.find(',');
  try {
    std::size_t a = 0, b = 0;
    if (comma == std::string::npos) throw std::invalid_argument("no comma");
    const double lo = std::stod(text.substr(0, comma), &a), hi = std::stod(text.substr(comma + 1), &b);
    if (a != comma || b != text.size() - comma - 1 || !(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi))
      throw std::invalid_argument("range");
    return {lo, hi};
  } catch (const std::exception&) {
    throw Error("--current-range '" + text + "': expected MIN_A,MAX_A with MAX > MIN (e.g. 0,1)");
  }
}

ClosedLoopOptions options_from(const LoopArgs& a) {
  ClosedLoopOptions o;
  if (!a.manifest.empty()) read_loop_manifest(a.manifest, o);
  // Flags win over the manifest.
  if (a.mass_kg) o.loop.seat.mass_kg = *a.mass_kg;
  if (a.stiffness_n_mm) o.loop.seat.stiffness_n_mm = *a.stiffness_n_mm;
  if (a.rate_hz) o.loop.controller_rate_hz = *a.rate_hz;
  if (a.substeps) o.loop.substeps = *a.substeps;
  if (!a.current_range.empty()) o.loop.current = parse_range(a.current_range), o.current_range_given = true;
  if (!a.controllers.empty()) {
    o.controllers.clear();
    for (const std::string& c : a.controllers) o.controllers.push_back(parse_controller(c));
  }
  if (!a.excitations.empty()) {
    o.excitations.clear();
    for (const std::string& e : a.excitations) o.excitations.push_back(parse_excitation(e));
  }
  o.table_plant = a.table_plant;
  if (!(o.loop.seat.mass_kg > 0.0) || !(o.loop.seat.stiffness_n_mm > 0.0))
    throw Error("--mass and --stiffness must be positive");
  if (!(o.loop.controller_rate_hz >= 10.0) || o.loop.substeps < 1 ||
      !(o.loop.controller_rate_hz * o.loop.substeps >= 1000.0))
    throw Error("--rate must be at least 10 Hz and --rate × --substeps at least 1000 Hz (the W_k band reaches 100 Hz)");
  // Runs are found by their names (loop.json, --compare, the file names).
  for (std::size_t i = 0; i < o.controllers.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (o.controllers[i].name == o.controllers[j].name)
        throw Error("controller '" + o.controllers[i].name + "' is given twice");
  for (std::size_t i = 0; i < o.excitations.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (file_stem(o.excitations[i].name) == file_stem(o.excitations[j].name))
        throw Error("excitation '" + o.excitations[i].name + "' is given twice");
  return o;
}

// OLD_DIR/loop.json for --compare.
nlohmann::json read_old_loop(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw Error(file.string() + ": cannot open it (--compare wants a folder `mrid loop` wrote)");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw Error(file.string() + ": not valid JSON: " + e.what());
  }
}

// The tables of --tables, or those `mrid tables FIT` would build.
TableSet tables_for(const LoopArgs& a, nlohmann::json& provenance) {
  if (!a.tables_dir.empty()) {
    const fs::path file = fs::is_directory(a.tables_dir) ? fs::path(a.tables_dir) / "tables.json" : fs::path(a.tables_dir);
    provenance["tables"] = file.string();
    try {
      return load_table_set(file);
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {  // the lookup's errors name the file and key
      throw Error(e.what());
    }
  }
  const FitRecord record = read_fit_record(a.fit_json);
  TableOptions options;
  if (!a.stroke.empty()) options.stroke = parse_stroke(a.stroke);
  options.stroke = table_stroke(record, options, a.fit_json);
  resolve_table_axes(record, *options.stroke, {}, options);
  provenance["tables"] = "built from the fit in memory";
  provenance["table_stroke"] = {options.stroke->frequency_hz, options.stroke->amplitude_mm};
  return build_tables(record, options);
}

void print_summary(const ClosedLoopSummary& s) {
  std::printf("mrid loop: %s damper (plant: %s), seat %g kg on %g N/mm, %g … %g A, controller %g Hz, step %g ms\n",
              s.family.c_str(), s.plant == "tables" ? "the forward table" : "the fitted model", s.seat.mass_kg, s.seat.stiffness_n_mm, s.current.min_a, s.current.max_a,
              s.controller_rate_hz, 1000.0 * s.step_s);
  std::printf("  %-18s %-18s %9s %9s %9s %9s %11s %9s %9s\n", "controller", "excitation", "a_w m/s2", "VDV",
              "a(f) g", "stroke mm", "force N", "I rms A", "track N");
  for (const LoopRun& r : s.runs) {
    const LoopMetrics& m = r.metrics;
    fmt::print("  {:<18} {:<18} {:9.4f} {:9.4f} {:9.4f} {:9.3f} {:>11} {:9.3f} {:9.1f}\n", r.controller, r.excitation,
               m.aw_rms_m_s2, m.vdv_m_s175, m.accel_at_frequency_g, m.stroke_peak_mm,
               fmt::format("{:.0f}/{:.0f}", m.force_min_n, m.force_max_n), m.current_rms_a, m.tracking_rms_n);
  }
}

// Prints every change beyond 0.05 % and returns the largest |change| in %.
double print_changes(const std::vector<MetricChange>& changes, const std::string& old_file) {
  double largest = 0.0;
  std::printf("mrid loop: compared with %s (%zu metrics)\n", old_file.c_str(), changes.size());
  for (const MetricChange& c : changes) {
    largest = std::max(largest, std::abs(c.percent));
    if (std::abs(c.percent) > 0.05)
      std::printf("  %-18s %-18s %-22s %12.6g → %-12.6g %+8.2f %%\n", c.controller.c_str(), c.excitation.c_str(),
                  c.metric.c_str(), c.old_value, c.new_value, c.percent);
  }
  std::printf("  largest change: %.3g %%\n", largest);
  return largest;
}

void run_loop(const LoopArgs& a) {
  check_output_folder(a.out_dir);
  const ClosedLoopOptions options = options_from(a);
  std::optional<nlohmann::json> old_loop;
  const fs::path old_file = a.compare_dir.empty() ? fs::path() : fs::path(a.compare_dir) / "loop.json";
  if (!a.compare_dir.empty()) old_loop = read_old_loop(old_file);
  nlohmann::json provenance{{"fit", a.fit_json}, {"mrid", MRID_VERSION}};
  const TableSet tables = tables_for(a, provenance);
  Damper damper = Damper::load(a.fit_json);
  const ClosedLoopSummary summary = run_closed_loop(damper, tables, options);
  std::vector<MetricChange> changes;
  if (old_loop) changes = compare_loop(*old_loop, loop_json(summary, provenance), old_file.string());
  create_output_folder(a.out_dir);
  write_loop_outputs(a.out_dir, summary, provenance, changes);
  if (!a.no_report) write_loop_page(fs::path(a.out_dir) / "loop.html", summary, changes, {});
  print_summary(summary);
  std::printf("  wrote %s/loop.json%s and %zu series CSVs\n", a.out_dir.c_str(), a.no_report ? "" : ", loop.html",
              summary.runs.size());
  if (!old_loop) return;
  const double largest = print_changes(changes, old_file.string());
  // A guard that compared nothing must not pass.
  if (changes.empty() && a.max_change_percent)
    throw Error(old_file.string() + ": shares no controller, excitation and metric with this run; --max-change "
                "has nothing to compare");
  if (a.max_change_percent && largest > *a.max_change_percent) {
    std::cerr << "mrid: loop: a metric moved by " << largest << " %, more than --max-change " << *a.max_change_percent
              << " %\n";
    throw ExitCode{1};
  }
}

}  // namespace

void add_loop_command(CLI::App& app) {
  auto a = std::make_shared<LoopArgs>();
  CLI::App* cmd = app.add_subcommand(
      "loop", "Closed-loop check: the fit's damper in a seat, the tables in its controllers (docs/loop.md)");
  cmd->add_option("FIT_JSON", a->fit_json, "fit.json written by `mrid fit`, or its output folder")
      ->required()
      ->transform(fit_json_path());
  cmd->add_option("-o,--output", a->out_dir, "output folder (loop.json, series CSVs, loop.html)")->required();
  cmd->add_option("--tables", a->tables_dir,
                  "tables `mrid tables` wrote (folder or tables.json); default: built from the fit in memory");
  cmd->add_option("--stroke", a->stroke, "stroke FREQUENCY_HZ,AMPLITUDE_MM of the tables built in memory");
  cmd->add_option("--manifest", a->manifest, "loop.toml: [seat], rate_hz, substeps, current_range, controllers, excitations");
  cmd->add_option("--controller", a->controllers,
                  "controller (repeatable): min, max, constant=I, skyhook-onoff, skyhook[:alpha=A], groundhook, "
                  "clipped-optimal[:q=Q11;Q22,r=R], fuzzy[:scale=V,max=I]");
  cmd->add_option("--excitation", a->excitations,
                  "excitation (repeatable): harmonic:f=HZ,g=G|mm=MM; step:mm=MM,at=S; random:psd=F:S;…,seed=N,"
                  "duration=S; record:file=CSV,column=NAME; sweep:f0=HZ,f1=HZ,points=N,g=G");
  cmd->add_option("--mass", a->mass_kg, "seat mass [kg] (default 80)");
  cmd->add_option("--stiffness", a->stiffness_n_mm, "seat spring [N/mm] (default 13)");
  cmd->add_option("--rate", a->rate_hz, "controller rate [Hz] (default 1000)");
  cmd->add_option("--substeps", a->substeps, "integration steps per controller sample (default 5: 5 kHz)");
  cmd->add_option("--current-range", a->current_range, "MIN_A,MAX_A the controllers may command (default: the fit's)");
  cmd->add_option("--compare", a->compare_dir, "an earlier `mrid loop` output folder: print each metric's change");
  cmd->add_option("--max-change", a->max_change_percent,
                  "with --compare: exit 1 when any metric moved by more than P %");
  cmd->add_flag("--table-plant", a->table_plant,
                "the forward table as the plant's damper (the seed's own simulations) instead of the fitted model");
  cmd->add_flag("--no-report", a->no_report, "write no loop.html");
  cmd->callback([a] {
    if (a->max_change_percent && a->compare_dir.empty()) throw Error("--max-change needs --compare OLD_DIR");
    if (!a->stroke.empty() && !a->tables_dir.empty())
      throw Error("--stroke sets the stroke of tables built in memory; the tables of --tables have their own");
    run_loop(*a);
  });
}

}  // namespace mrid::cli
