#include "report/report_figures.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <vector>

#include "core/error.h"

namespace mrid::report_internal {

namespace fs = std::filesystem;

std::string run_figure(std::size_t run_index, const char* kind) {
  return "run" + std::to_string(run_index) + "_" + kind;
}

namespace {

// gnuplot single-quoted string: no escapes except '' for a quote.
std::string gp_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("''") : std::string(1, c);
  return q + "'";
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.7g", v);
  return buf;
}

std::string exact(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

class DataFile {
 public:
  explicit DataFile(fs::path path) : path_(std::move(path)), out_(path_) {
    if (!out_) throw Error(path_.string() + ": cannot write a report data file");
  }
  template <typename... T>
  void row(const T&... values) {
    bool first = true;
    ((out_ << (first ? "" : " ") << num(values), first = false), ...);
    out_ << '\n';
  }
  void blank() { out_ << '\n'; }
  void close() {
    out_.close();
    if (!out_) throw Error(path_.string() + ": writing a report data file failed");
  }

 private:
  fs::path path_;
  std::ofstream out_;
};

// The polynomial as a gnuplot expression in x (Horner form).
std::string gp_polynomial(const Polynomial& p) {
  if (p.coefficients.empty()) return "0";
  // Built with a stream: g++ 12 warns falsely (-Wrestrict) on "(" + std::string.
  std::ostringstream e;
  const std::size_t n = p.coefficients.size();
  for (std::size_t k = 0; k + 1 < n; ++k) e << "(" << exact(p.coefficients[k]) << " + x*";
  e << exact(p.coefficients.back()) << std::string(n - 1, ')');
  return e.str();
}

constexpr const char* kPreamble = R"(set encoding utf8
set termoption noenhanced
set grid lc rgb '#d8d8d8' lw 0.6
set border lc rgb '#444444'
set style line 1 lc rgb '#8c8c8c' lw 1.6
set style line 2 lc rgb '#d62728' lw 1.1
set style line 3 lc rgb '#1f77b4' lw 1.0
set style line 4 lc rgb '#1f77b4' lw 1.4
set style line 5 lc rgb '#ff7f0e' lw 1.4 dt 2
set key Left reverse opaque box lc rgb '#cccccc' samplen 1.5 spacing 1.1 font ',9'
set palette defined (0 '#440154', 1 '#3b528b', 2 '#21918c', 3 '#5ec962', 4 '#fde725')
)";

// Loops: the key above the plot in one line, where it cannot hide the loop.
constexpr const char* kLoopKey = "set key outside top center horizontal noopaque nobox\n";

class Script {
 public:
  explicit Script(const fs::path& dir) : dir_(dir) { s_ << kPreamble; }
  // Starts a figure: its own terminal size, output file, and a clean state.
  void figure(const std::string& name, int width, int height) {
    s_ << "reset session\n" << kPreamble << "set terminal svg size " << width << "," << height
       << " font 'sans,10' background rgb 'white'\n"
       << "set output " << gp_quote((dir_ / (name + ".svg")).string()) << "\n";
    names_.push_back(name);
  }
  std::ostream& operator()() { return s_; }
  fs::path path(const std::string& file) const { return dir_ / file; }
  std::string data(const std::string& file) const { return gp_quote(path(file).string()); }
  const std::vector<std::string>& names() const { return names_; }
  std::string text() const { return s_.str() + "unset output\n"; }

 private:
  fs::path dir_;
  std::ostringstream s_;
  std::vector<std::string> names_;
};

void run_figures(Script& sc, const RunCurves& run, std::size_t i, int max_points) {
  const std::string loops = "run" + std::to_string(i) + ".dat";
  const std::string resid = "run" + std::to_string(i) + "_res.dat";
  DataFile d(sc.path(loops));
  for (Eigen::Index k : thinned_indices(run.x_mm.size(), max_points))
    d.row(run.x_mm[k], run.v_mm_s[k], run.force_filtered_n[k], run.force_model_n[k]);
  d.close();
  const Eigen::VectorXd r = run.residual_n();
  DataFile dr(sc.path(resid));
  for (Eigen::Index k : envelope_indices(r, max_points)) dr.row(run.t_s[k], r[k]);
  dr.close();

  const std::string measured = " with lines ls 1 title 'measured (filtered)'";
  const std::string fitted = " with lines ls 2 title 'fitted'";
  sc.figure(run_figure(i, "fx"), 400, 300);
  sc() << kLoopKey << "set xlabel 'x [mm]'\nset ylabel 'F [N]'\n"
       << "plot " << sc.data(loops) << " using 1:3" << measured << ", '' using 1:4" << fitted
       << "\n";
  sc.figure(run_figure(i, "fv"), 400, 300);
  sc() << kLoopKey << "set xlabel 'v [mm/s]'\nset ylabel 'F [N]'\n"
       << "plot " << sc.data(loops) << " using 2:3" << measured << ", '' using 2:4" << fitted
       << "\n";
  const std::string record = "run" + std::to_string(i) + "_x.dat";
  DataFile dx(sc.path(record));
  for (Eigen::Index k : envelope_indices(run.record_x_mm, max_points))
    dx.row(run.record_t_s[k], run.record_x_mm[k]);
  dx.close();
  sc.figure(run_figure(i, "window"), 400, 300);
  sc() << "set key off\nset tmargin 2.5\nset xlabel 't [s]'\nset ylabel 'x (centred) [mm]'\n"
       << "set object 1 rect from " << num(run.window_t0_s) << ", graph 0 to "
       << num(run.window_t1_s) << ", graph 1 behind fc rgb '#cfe3f5' fs solid 0.6 noborder\n"
       << "plot " << sc.data(record) << " using 1:2 with lines ls 3\n";
  sc.figure(run_figure(i, "res"), 400, 300);
  sc() << "set key off\nset tmargin 2.5\nset xlabel 't [s]'\nset ylabel 'residual F [N]'\n"
       << "plot " << sc.data(resid) << " using 1:2 with lines ls 3, 0 with lines ls 1 notitle\n";
}

void current_figure(Script& sc, const char* name, const std::string& ylabel,
                    const std::vector<RunFit>& runs, double BoucWenParams::*param,
                    const Polynomial& per_run_fit, const Polynomial& joint) {
  const std::string file = std::string(name) + ".dat";
  DataFile d(sc.path(file));
  double lo = runs.front().current_a, hi = lo;
  for (const RunFit& r : runs) {
    d.row(r.current_a, r.params.value.*param, r.params.std_error.*param);
    lo = std::min(lo, r.current_a);
    hi = std::max(hi, r.current_a);
  }
  d.close();
  const double pad = std::max(0.05 * (hi - lo), 0.02);
  sc.figure(name, 520, 360);
  sc() << "set key top left\nset samples 300\nset xlabel 'I [A]'\nset ylabel " << gp_quote(ylabel)
       << "\nset xrange [" << num(lo - pad) << ":" << num(hi + pad) << "]\n"
       << "p(x) = " << gp_polynomial(per_run_fit) << "\n"
       << "j(x) = " << gp_polynomial(joint) << "\n"
       << "plot " << sc.data(file)
       << " using 1:2:3 with yerrorbars pt 7 ps 0.6 lc rgb '#1f77b4' title 'per-run fit ± 1 s.e.', "
       << "p(x) with lines ls 4 title 'cubic fit to per-run values', "
       << "j(x) with lines ls 5 title 'joint model'\n";
}

// rows × cols grid over (row axis, column axis), drawn with columns along x.
void heat_map(Script& sc, const char* name, const Grid& g, const std::vector<double>& row_axis,
              const std::vector<double>& col_axis, const std::string& xlabel,
              const std::string& ylabel, const std::string& cblabel, bool x_is_rows,
              double peak_velocity) {
  const std::string file = std::string(name) + ".dat";
  DataFile d(sc.path(file));
  // gnuplot's image style wants scan lines of constant y separated by blank lines.
  if (x_is_rows) {
    for (std::size_t c = 0; c < g.cols; ++c) {
      for (std::size_t r = 0; r < g.rows; ++r) d.row(row_axis[r], col_axis[c], g(r, c));
      d.blank();
    }
  } else {
    for (std::size_t r = 0; r < g.rows; ++r) {
      for (std::size_t c = 0; c < g.cols; ++c) d.row(col_axis[c], row_axis[r], g(r, c));
      d.blank();
    }
  }
  d.close();
  sc.figure(name, 480, 360);
  sc() << "set key off\nset autoscale xfix\nset autoscale yfix\nset xlabel " << gp_quote(xlabel)
       << "\nset ylabel " << gp_quote(ylabel) << "\nset cblabel " << gp_quote(cblabel) << " offset 1.5,0\nset rmargin 11"
       << "\nset grid front lc rgb '#ffffff' lw 0.3\n";
  if (peak_velocity > 0)  // beyond ±peak the table holds the value at peak velocity
    for (double v : {-peak_velocity, peak_velocity})
      sc() << "set arrow from " << num(v) << ", graph 0 to " << num(v)
           << ", graph 1 nohead front lc rgb '#ffffff' dt 2 lw 1.2\n";
  sc() << "plot " << sc.data(file) << " using 1:2:3 with image\n";
}

void table_figures(Script& sc, const TableSet& t) {
  const double peak = t.peak_velocity_mm_s;
  heat_map(sc, kTableFigures[0], t.force_accel_n, t.current_a, t.velocity_mm_s, "v [mm/s]",
           "I [A]", "F [N]", false, peak);
  heat_map(sc, kTableFigures[1], t.force_decel_n, t.current_a, t.velocity_mm_s, "v [mm/s]",
           "I [A]", "F [N]", false, peak);
  heat_map(sc, kTableFigures[2], t.current_accel_a, t.velocity_mm_s, t.force_n, "v [mm/s]",
           "F [N]", "I [A]", true, peak);
  heat_map(sc, kTableFigures[3], t.current_decel_a, t.velocity_mm_s, t.force_n, "v [mm/s]",
           "F [N]", "I [A]", true, peak);
}

std::string read_file(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(file.string() + ": gnuplot did not write this figure");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

std::map<std::string, std::string> draw_figures(const FitRecord& record,
                                                const RebuiltCampaign& campaign,
                                                const std::optional<TableSet>& tables,
                                                const fs::path& scratch,
                                                const FigureOptions& options) {
  Script sc(scratch);
  for (std::size_t i = 0; i < campaign.runs.size(); ++i)
    run_figures(sc, campaign.runs[i], i, options.max_points_per_plot);
  const FitSummary& s = record.summary;
  if (!s.runs.empty()) {
    const std::string alpha_unit = record.thesis ? "α [N per unit z]" : "α [N]";
    current_figure(sc, kAlphaFigure, alpha_unit, s.runs, &BoucWenParams::alpha,
                   s.alpha_poly.poly, s.joint.model.alpha);
    current_figure(sc, kK0Figure, "k0 [N/mm]", s.runs, &BoucWenParams::k0, s.k0_poly.poly,
                   s.joint.model.k0);
  }
  if (tables) table_figures(sc, *tables);

  const fs::path script = scratch / "report.gp";
  {
    std::ofstream out(script);
    out << sc.text();
    if (!out) throw Error(script.string() + ": cannot write the gnuplot script");
  }
  run_gnuplot(script, scratch / "gnuplot.log", options.gnuplot);

  std::map<std::string, std::string> svgs;
  int k = 0;
  for (const std::string& name : sc.names()) {
    const fs::path file = scratch / (name + ".svg");
    std::ostringstream prefix;
    prefix << "f" << k++ << "-";
    svgs[name] = inline_svg(read_file(file), prefix.str(), file.string());
  }
  return svgs;
}

}  // namespace mrid::report_internal
