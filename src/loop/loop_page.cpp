#include "loop/loop_page.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "core/atomic_file.h"
#include "core/format.h"
#include "report/figure_script.h"
#include "report/html.h"

namespace mrid {

namespace {

using namespace report_internal;

// The sample range a trace shows: a harmonic's steady window, else all of
// it; a stride keeping at most max_points.
struct TraceRange {
  std::size_t first = 0, last = 0, stride = 1;
};

TraceRange trace_range(const LoopSeries& s, const ExcitationSpec& e, const LoopPageOptions& o) {
  TraceRange r{0, s.size(), 1};
  if (e.kind == ExcitationKind::harmonic || e.kind == ExcitationKind::sweep) {
    const double dt = s.t_s[1] - s.t_s[0];
    r.first = std::min(s.size() - 1, static_cast<std::size_t>(e.settle_s / dt));
    r.last = std::min(s.size(), r.first + static_cast<std::size_t>(o.time_window_s / dt));
  }
  r.stride = std::max<std::size_t>(1, (r.last - r.first) / static_cast<std::size_t>(o.max_points_per_trace));
  return r;
}

void write_traces(Script& sc, const std::string& file, const LoopSeries& s, const TraceRange& r) {
  DataFile d(sc.path(file));
  const double s0 = s.x_mm[0] - s.y_mm[0];
  for (std::size_t k = r.first; k < r.last; k += r.stride)
    d.row(s.t_s[k], 1e-3 * s.a_mm_s2[k], s.x_mm[k] - s.y_mm[k] - s0, s.current_a[k], s.y_mm[k], s.x_mm[k]);
  d.close();
}

// One solid colour per controller (the house styles have five, two of them
// alike): up to ten controllers distinct, then repeating.
std::string trace_style(std::size_t i) {
  static const char* colours[] = {"#8c8c8c", "#d62728", "#1f77b4", "#2ca02c", "#ff7f0e",
                                  "#9467bd", "#17becf", "#8c564b", "#e377c2", "#000000"};
  return std::string("lc rgb '") + colours[i % std::size(colours)] + "' lw 1.3";
}

std::string figure_id(const std::string& what, std::size_t e) { return what + "_" + std::to_string(e); }

void time_figures(Script& sc, const ClosedLoopSummary& s, const LoopPageOptions& o) {
  for (std::size_t e = 0; e < s.excitations.size(); ++e) {
    const ExcitationSpec& ex = s.excitations[e];
    std::vector<std::pair<std::string, std::string>> files;  // (title, data)
    for (std::size_t c = 0; c < s.controllers.size(); ++c) {
      const LoopRun* run = s.find(s.controllers[c].name, ex.name);
      const std::string file = "trace_" + std::to_string(e) + "_" + std::to_string(c) + ".dat";
      write_traces(sc, file, run->series, trace_range(run->series, ex, o));
      files.emplace_back(run->controller, file);
    }
    const struct {
      const char* what;
      const char* ylabel;
      int column;
    } plots[] = {{"accel", "seat acceleration [m/s²]", 2}, {"displacement", "seat x and base y [mm]", 6},
                 {"stroke", "stroke x − y (from rest) [mm]", 3}, {"current", "commanded current [A]", 4}};
    for (const auto& p : plots) {
      sc.figure(figure_id(p.what, e), 1000, 260);
      sc() << kLoopKey << "set xlabel 't [s]'\nset ylabel '" << p.ylabel << "'\nset autoscale xfix\nplot ";
      for (std::size_t c = 0; c < files.size(); ++c)
        sc() << (c ? ", " : "") << sc.data(files[c].second) << " using 1:" << p.column << " with lines "
             << trace_style(c) << " title " << gp_quote(files[c].first);
      if (p.column == 6 && !files.empty())
        sc() << ", " << sc.data(files.front().second) << " using 1:5 with lines lc rgb '#000000' lw 1 dt 2 title 'base y'";
      sc() << "\n";
    }
  }
}

void bar_figure(Script& sc, const ClosedLoopSummary& s) {
  DataFile d(sc.path("bars.dat"));
  for (std::size_t c = 0; c < s.controllers.size(); ++c) {
    for (std::size_t e = 0; e < s.excitations.size(); ++e) {
      const LoopRun* r = s.find(s.controllers[c].name, s.excitations[e].name);
      d.row(static_cast<double>(c), static_cast<double>(e), r->metrics.aw_rms_m_s2, r->metrics.vdv_m_s175);
    }
  }
  d.close();
  const double n = static_cast<double>(s.excitations.size());
  for (const auto& [name, column, label] : {std::tuple{"bars_aw", 3, "a_w RMS [m/s²]"},
                                            std::tuple{"bars_vdv", 4, "VDV [m/s^{1.75}]"}}) {
    sc.figure(name, 1000, 300);
    sc() << kLoopKey << "set style fill solid 0.8 noborder\nset boxwidth " << gp_num(0.8 / n)
         << "\nset ylabel '" << label << "'\nset yrange [0:*]\nset xtics (";
    for (std::size_t c = 0; c < s.controllers.size(); ++c)
      sc() << (c ? ", " : "") << gp_quote(s.controllers[c].name) << " " << c;
    sc() << ")\nplot ";
    for (std::size_t e = 0; e < s.excitations.size(); ++e)
      sc() << (e ? ", " : "") << sc.data("bars.dat") << " every " << s.excitations.size() << "::" << e << " using ($1+"
           << gp_num((static_cast<double>(e) - (n - 1) / 2) * 0.8 / n) << "):" << column << " with boxes " << trace_style(e) << " title "
           << gp_quote(s.excitations[e].name);
    sc() << "\n";
  }
}

void tracking_figure(Script& sc, const ClosedLoopSummary& s) {
  // The first excitation, every controller: delivered at t_{k+1} against the demand at t_k.
  if (s.excitations.empty()) return;
  const ExcitationSpec& ex = s.excitations.front();
  sc.figure("tracking", 560, 480);
  sc() << kLoopKey << "set xlabel 'demanded force [N]'\nset ylabel 'delivered force [N]'\nset size square\nplot ";
  for (std::size_t c = 0; c < s.controllers.size(); ++c) {
    const LoopRun* r = s.find(s.controllers[c].name, ex.name);
    const std::string file = "tracking_" + std::to_string(c) + ".dat";
    DataFile d(sc.path(file));
    const TraceRange range = trace_range(r->series, ex, {});
    for (std::size_t k = range.first; k + 1 < range.last; k += range.stride)
      d.row(r->series.demanded_n[k], r->series.delivered_n[k + 1]);
    d.close();
    sc() << sc.data(file) << " using 1:2 with points " << trace_style(c) << " pt 7 ps 0.3 title " << gp_quote(r->controller)
         << ", ";
  }
  sc() << "x with lines lc rgb '#888888' dt 2 title 'delivered = demanded'\n";
}

bool transmissibility_figure(Script& sc, const ClosedLoopSummary& s) {
  bool any = false;
  for (std::size_t e = 0; e < s.excitations.size(); ++e) {
    if (s.excitations[e].kind != ExcitationKind::sweep) continue;
    any = true;
    sc.figure(figure_id("transmissibility", e), 800, 360);
    sc() << kLoopKey << "set logscale x\nset xlabel 'f [Hz]'\nset ylabel '|ẍ| / |ÿ| at f'\nplot ";
    for (std::size_t c = 0; c < s.controllers.size(); ++c) {
      const LoopRun* r = s.find(s.controllers[c].name, s.excitations[e].name);
      const std::string file = "sweep_" + std::to_string(e) + "_" + std::to_string(c) + ".dat";
      DataFile d(sc.path(file));
      for (const TransmissibilityPoint& p : r->sweep) d.row(p.frequency_hz, p.transmissibility);
      d.close();
      sc() << (c ? ", " : "") << sc.data(file) << " using 1:2 with linespoints " << trace_style(c) << " pt 7 ps 0.5 title "
           << gp_quote(r->controller);
    }
    sc() << "\n";
  }
  return any;
}

std::string cell(double v, fmt::format_string<double> format) {
  return std::isfinite(v) ? fmt::vformat(format, fmt::make_format_args(v)) : "—";
}

void metrics_table(std::ostream& o, const ClosedLoopSummary& s) {
  o << "<h2 id=\"metrics\">Metrics</h2>\n<div class=\"scroll\"><table>\n<tr><th class=\"l\">controller</th>"
    << "<th class=\"l\">excitation</th><th>a_w RMS [m/s²]</th><th>VDV [m/s<sup>1.75</sup>]</th><th>crest</th>"
    << "<th>MTVV [m/s²]</th><th>ẍ at f [g]</th><th>seat amplitude [mm]</th><th>stroke peak [mm]</th>"
    << "<th>stroke RMS [mm]</th><th>force min / max [N]</th><th>I RMS [A]</th><th>tracking RMS / worst [N]</th></tr>\n";
  for (const LoopRun& r : s.runs) {
    const LoopMetrics& m = r.metrics;
    o << "<tr><td class=\"l\">" << html_escape(r.controller) << "</td><td class=\"l\">" << html_escape(r.excitation)
      << "</td><td>" << cell(m.aw_rms_m_s2, "{:.4f}") << "</td><td>" << cell(m.vdv_m_s175, "{:.4f}") << "</td><td>"
      << cell(m.crest_factor, "{:.2f}") << "</td><td>" << cell(m.mtvv_m_s2, "{:.4f}") << "</td><td>"
      << cell(m.accel_at_frequency_g, "{:.4f}") << "</td><td>" << cell(m.mass_amplitude_mm, "{:.3f}") << "</td><td>"
      << cell(m.stroke_peak_mm, "{:.3f}") << "</td><td>" << cell(m.stroke_rms_mm, "{:.3f}") << "</td><td>"
      << cell(m.force_min_n, "{:.0f}") << " / " << cell(m.force_max_n, "{:.0f}") << "</td><td>"
      << cell(m.current_rms_a, "{:.3f}") << "</td><td>" << cell(m.tracking_rms_n, "{:.1f}") << " / "
      << cell(m.tracking_worst_n, "{:.1f}") << "</td></tr>\n";
  }
  o << "</table></div>\n";
}

void changes_table(std::ostream& o, const std::vector<MetricChange>& changes) {
  if (changes.empty()) return;
  o << "<h2 id=\"compare\">Change against the earlier run</h2>\n<div class=\"scroll\"><table>\n"
    << "<tr><th class=\"l\">controller</th><th class=\"l\">excitation</th><th class=\"l\">metric</th>"
    << "<th>before</th><th>now</th><th>change [%]</th></tr>\n";
  for (const MetricChange& c : changes)
    o << "<tr><td class=\"l\">" << html_escape(c.controller) << "</td><td class=\"l\">" << html_escape(c.excitation)
      << "</td><td class=\"l\">" << html_escape(c.metric) << "</td><td>" << cell(c.old_value, "{:.6g}") << "</td><td>"
      << cell(c.new_value, "{:.6g}") << "</td><td>" << cell(c.percent, "{:+.2f}") << "</td></tr>\n";
  o << "</table></div>\n";
}

}  // namespace

void write_loop_page(const std::filesystem::path& file, const ClosedLoopSummary& s,
                     const std::vector<MetricChange>& changes, const LoopPageOptions& options) {
  const ScratchFolder scratch("mrid-loop-");
  Script sc(scratch.path());
  time_figures(sc, s, options);
  bar_figure(sc, s);
  tracking_figure(sc, s);
  const bool sweeps = transmissibility_figure(sc, s);
  std::map<std::string, std::string> svg =
      render_figures(sc, "loop.gp", {options.gnuplot, options.gnuplot_timeout_s});
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\">\n<title>mrid loop — " << html_escape(s.family)
    << " damper</title>\n<style>" << kPageStyle << "</style></head><body>\n<h1>Closed loop: " << html_escape(s.family)
    << " damper in the seat</h1>\n<table class=\"meta\">\n<tr><td>Seat</td><td>" << fmt::format("{:g}", s.seat.mass_kg)
    << " kg on " << fmt::format("{:g}", s.seat.stiffness_n_mm) << " N/mm</td></tr>\n<tr><td>Currents</td><td>"
    << fmt::format("{:g}", s.current.min_a) << " … " << fmt::format("{:g}", s.current.max_a) << " A</td></tr>\n<tr><td>Controller rate</td><td>"
    << fmt::format("{:g}", s.controller_rate_hz) << " Hz, zero-order hold; integration step " << fmt::format("{:g}", 1000.0 * s.step_s)
    << " ms</td></tr>\n<tr><td>LQR gain (clipped-optimal)</td><td>K = [" << fmt::format("{:.5g}", s.lqr_gain[0]) << " N/m, "
    << fmt::format("{:.5g}", s.lqr_gain[1]) << " N·s/m]</td></tr>\n</table>\n";
  metrics_table(o, s);
  changes_table(o, changes);
  o << "<h2>a_w and VDV per controller</h2>\n" << svg["bars_aw"] << svg["bars_vdv"] << "\n";
  for (std::size_t e = 0; e < s.excitations.size(); ++e) {
    o << "<h2>" << html_escape(s.excitations[e].name) << "</h2>\n";
    for (const char* what : {"accel", "displacement", "stroke", "current"}) o << svg[figure_id(what, e)] << "\n";
    if (sweeps && svg.count(figure_id("transmissibility", e))) o << svg[figure_id("transmissibility", e)] << "\n";
  }
  if (!s.excitations.empty())
    o << "<h2>Force tracking under " << html_escape(s.excitations.front().name)
      << "</h2>\n<p>The force each controller counted on at a sample against the force the damper delivered at the "
         "next one.</p>\n"
      << svg["tracking"] << "\n";
  o << "</body></html>\n";
  const std::string text = o.str();
  write_text_atomically(file, [&](std::ostream& out) { out << text; });
}

}  // namespace mrid
