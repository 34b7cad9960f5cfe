#include "report/report_figures.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>

#include "core/error.h"
#include "core/format.h"
#include "report/figure_script.h"

namespace mrid::report_internal {

namespace fs = std::filesystem;

std::string run_figure(std::size_t run_index, const char* kind) {
  return "run" + std::to_string(run_index) + "_" + kind;
}

void loop_figures(Script& sc, std::size_t i, const LoopCurves& c, int width_px, int height_px) {
  const std::string stem = "run" + std::to_string(i) + "_";
  for (const char* kind : {"fx", "fv"}) {
    const Eigen::VectorXd& along = kind[1] == 'x' ? c.x_mm : c.v_mm_s;
    const std::string measured = stem + kind + "_measured.dat", model = stem + kind + "_" + c.model_name + ".dat";
    write_visible_curve(sc.path(measured), along, c.measured_n, width_px, height_px);
    write_visible_curve(sc.path(model), along, c.model_n, width_px, height_px);
    sc.figure(run_figure(i, kind), width_px, height_px);
    sc() << kLoopKey << (kind[1] == 'x' ? "set xlabel 'x [mm]'\n" : "set xlabel 'v [mm/s]'\n")
         << "set ylabel 'F [N]'\nplot " << sc.data(measured) << " using 1:2 with lines ls 1 title "
         << gp_quote(c.measured_title) << ", " << sc.data(model) << " using 1:2 with lines ls 2 title "
         << gp_quote(c.model_title) << "\n";
  }
}

namespace {

std::string exact(double v) {
  return fmt::format("{:.17g}", v);
}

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

// Figures are kWidth × kHeight pixels; the curves are drawn at that resolution.
constexpr int kWidth = 400, kHeight = 300;

void run_figures(Script& sc, const RunCurves& run, std::size_t i, int max_points) {
  const std::string stem = "run" + std::to_string(i);
  const std::string resid = stem + "_res.dat";
  loop_figures(sc, i, {run.x_mm, run.v_mm_s, run.force_filtered_n, run.force_model_n, "measured (filtered)", "fitted", "fitted"},
               kWidth, kHeight);
  // Time traces: per pixel column the smallest and largest sample.
  const int trace_points = std::min(max_points, 2 * kWidth);
  const Eigen::VectorXd r = run.residual_n();
  DataFile dr(sc.path(resid));
  for (Eigen::Index k : envelope_indices(r, trace_points)) dr.row(run.t_s[k], r[k]);
  dr.close();

  const std::string record = stem + "_x.dat";
  DataFile dx(sc.path(record));
  for (Eigen::Index k : envelope_indices(run.record_x_mm, trace_points))
    dx.row(run.record_t_s[k], run.record_x_mm[k]);
  dx.close();
  sc.figure(run_figure(i, "window"), kWidth, kHeight);
  sc() << "set key off\nset tmargin 2.5\nset xlabel 't [s]'\nset ylabel 'x (centred) [mm]'\n"
       << "set object 1 rect from " << gp_num(run.window_t0_s) << ", graph 0 to "
       << gp_num(run.window_t1_s) << ", graph 1 behind fc rgb '#cfe3f5' fs solid 0.6 noborder\n"
       << "plot " << sc.data(record) << " using 1:2 with lines ls 3\n";
  sc.figure(run_figure(i, "res"), kWidth, kHeight);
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
       << "\nset xrange [" << gp_num(lo - pad) << ":" << gp_num(hi + pad) << "]\n"
       << "p(x) = " << gp_polynomial(per_run_fit) << "\n"
       << "j(x) = " << gp_polynomial(joint) << "\n"
       << "plot " << sc.data(file)
       << " using 1:2:3 with yerrorbars pt 7 ps 0.6 lc rgb '#1f77b4' title 'per-run fit ± 1 s.e.', "
       << "p(x) with lines ls 4 title 'cubic fit to per-run values', "
       << "j(x) with lines ls 5 title 'joint model'\n";
}

// rows × cols grid over (row axis, column axis), drawn with columns along x
// (or rows, x_is_rows). The cells go to gnuplot as raw doubles on the grid's
// uniform axes (mrid's table axes are min + k·step): no text to parse, the
// same image.
void heat_map(Script& sc, const char* name, const Grid& g, const std::vector<double>& row_axis,
              const std::vector<double>& col_axis, const std::string& xlabel,
              const std::string& ylabel, const std::string& cblabel, bool x_is_rows,
              double peak_velocity) {
  const std::string file = std::string(name) + ".bin";
  const std::vector<double>& xs = x_is_rows ? row_axis : col_axis;
  const std::vector<double>& ys = x_is_rows ? col_axis : row_axis;
  for (const auto* a : {&xs, &ys})
    for (std::size_t k = 0; k < a->size(); ++k)  // a tables.json edited by hand could break this
      if (std::abs((*a)[k] - (a->front() + (a->back() - a->front()) * static_cast<double>(k) /
                                                 static_cast<double>(std::max<std::size_t>(1, a->size() - 1)))) >
          1e-9 * (std::abs(a->back() - a->front()) + 1.0))
        throw Error(std::string("heat map ") + name + ": the table's axes are not evenly spaced");
  std::vector<double> cells;  // x fastest, as gnuplot's binary array reads them
  cells.reserve(g.values.size());
  for (std::size_t iy = 0; iy < ys.size(); ++iy)
    for (std::size_t ix = 0; ix < xs.size(); ++ix) cells.push_back(x_is_rows ? g(ix, iy) : g(iy, ix));
  {
    std::ofstream out(sc.path(file), std::ios::binary);
    out.write(reinterpret_cast<const char*>(cells.data()), static_cast<std::streamsize>(cells.size() * sizeof(double)));
    if (!out) throw Error(sc.path(file).string() + ": cannot write a report data file");
  }
  auto step = [](const std::vector<double>& a) {
    return a.size() > 1 ? (a.back() - a.front()) / static_cast<double>(a.size() - 1) : 1.0;
  };
  sc.figure(name, 480, 360);
  sc() << "set key off\nset autoscale xfix\nset autoscale yfix\nset xlabel " << gp_quote(xlabel)
       << "\nset ylabel " << gp_quote(ylabel) << "\nset cblabel " << gp_quote(cblabel) << " offset 1.5,0\nset rmargin 11"
       << "\nset grid front lc rgb '#ffffff' lw 0.3\n";
  if (peak_velocity > 0)  // beyond ±peak the table holds the value at peak velocity
    for (double v : {-peak_velocity, peak_velocity})
      sc() << "set arrow from " << gp_num(v) << ", graph 0 to " << gp_num(v)
           << ", graph 1 nohead front lc rgb '#ffffff' dt 2 lw 1.2\n";
  sc() << "plot " << sc.data(file) << " binary array=(" << xs.size() << "," << ys.size() << ") dx="
       << exact(step(xs)) << " dy=" << exact(step(ys)) << " origin=(" << exact(xs.front()) << ","
       << exact(ys.front()) << ") format='%float64' using 1 with image\n";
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

  return render_figures(sc, "report.gp", options.gnuplot);
}

}  // namespace mrid::report_internal
