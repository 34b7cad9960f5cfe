#include "report/validation_page.h"

#include <map>
#include <sstream>

#include "core/atomic_file.h"
#include "core/format.h"
#include "core/number_text.h"
#include "report/figure_script.h"
#include "report/html.h"
#include "report/report_data.h"
#include "report/report_figures.h"

namespace mrid {

namespace fs = std::filesystem;
using namespace report_internal;

namespace {

// The scoring window's shading (an object behind the traces, and its key entry).
constexpr const char* kWindowFill = "fc rgb '#fbe7b5' fs solid 0.6 noborder";
// The level calibration's window (--calibrate-level), before the scored rest.
constexpr const char* kCalibrationFill = "fc rgb '#cfe3f5' fs solid 0.6 noborder";

// A trace over the whole record, its envelope kept (noise-like and long).
void write_trace(const fs::path& file, const Eigen::VectorXd& y, double sample_rate_hz,
                 int max_points) {
  DataFile d(file);
  for (Eigen::Index k : envelope_indices(y, max_points))
    d.row(static_cast<double>(k) / sample_rate_hz, y[k]);
  d.close();
}

void time_figure(Script& sc, const ConditionedRun& run, const RunValidation& v, std::size_t i,
                 int max_points) {
  const std::string measured = "run" + std::to_string(i) + "_measured.dat";
  const std::string predicted = "run" + std::to_string(i) + "_predicted.dat";
  // 1000 px wide: per pixel column the smallest and largest sample.
  const int points = std::min(max_points, 2 * 1000);
  write_trace(sc.path(measured), run.force_raw_n, run.sample_rate_hz, points);
  write_trace(sc.path(predicted), v.predicted_n, run.sample_rate_hz, points);
  const double t0 = static_cast<double>(v.window.first) / run.sample_rate_hz;
  const double t1 = static_cast<double>(v.window.first + v.window.count) / run.sample_rate_hz;
  sc.figure(run_figure(i, "time"), 1000, 280);
  sc() << kLoopKey << "set xlabel 't [s]'\nset ylabel 'F [N]'\nset autoscale xfix\n"
       << "set object 1 rect from " << gp_num(t0) << ", graph 0 to " << gp_num(t1)
       << ", graph 1 " << kWindowFill << " behind\n";
  if (v.calibration) {
    const Span& c = v.calibration->window;
    sc() << "set object 2 rect from " << gp_num(static_cast<double>(c.first) / run.sample_rate_hz) << ", graph 0 to "
         << gp_num(static_cast<double>(c.first + c.count) / run.sample_rate_hz) << ", graph 1 " << kCalibrationFill
         << " behind\n";
  }
  sc() << "plot " << sc.data(measured) << " using 1:2 with lines ls 1 title 'measured (unfiltered)', "
       << sc.data(predicted) << " using 1:2 with lines ls 2 title '"
       << (v.calibration ? "predicted, level calibrated" : "predicted") << "', "
       << "NaN with boxes " << kWindowFill << " title 'scoring window'"
       << (v.calibration ? std::string(", NaN with boxes ") + kCalibrationFill + " title 'level calibration'" : "")
       << "\n";
}

void loop_figures(Script& sc, const ConditionedRun& run, const RunValidation& v, std::size_t i) {
  constexpr int kWidth = 480, kHeight = 340;
  const Eigen::Index first = v.window.first, count = v.window.count;
  const Eigen::VectorXd x = run.x_mm.segment(first, count), vel = run.v_mm_s.segment(first, count);
  const Eigen::VectorXd measured_f = run.force_raw_n.segment(first, count);
  const Eigen::VectorXd predicted_f = v.predicted_n.segment(first, count);
  loop_figures(sc, i, {x, vel, measured_f, predicted_f, "measured (unfiltered)", "predicted", "predicted"}, kWidth,
               kHeight);
}

std::map<std::string, std::string> draw(const ValidationSummary& s,
                                        const ValidationPageOptions& options) {
  const ScratchFolder scratch("mrid-validate-");
  Script sc(scratch.path());
  for (std::size_t i = 0; i < s.runs.size(); ++i) {
    time_figure(sc, s.conditioned[i], s.runs[i], i, options.max_points_per_plot);
    loop_figures(sc, s.conditioned[i], s.runs[i], i);
  }
  return render_figures(sc, "validation.gp", {options.gnuplot, options.gnuplot_timeout_s});
}

std::string run_name(const RunValidation& r) {
  return r.file + (r.segment ? " (segment " + std::to_string(*r.segment) + ")" : "");
}

void header(std::ostream& o, const ValidationSummary& s) {
  const auto row = [&o](const std::string& k, const std::string& v) {
    o << "<tr><td>" << k << "</td><td>" << v << "</td></tr>\n";
  };
  o << "<h1>Validation: " << html_escape(s.campaign_name) << "</h1>\n<table class=\"meta\">\n";
  row("Fit record", "<code>" + html_escape(s.fit_json.string()) + "</code>");
  row("Campaign", html_escape(s.campaign_name) + " — <code>" +
                      html_escape(s.campaign_source.string()) + "</code>");
  if (!s.tool_version.empty()) row("Validated with", "mrid " + html_escape(s.tool_version));
  if (s.family_joint) {
    const FamilyModel& fm = s.family_joint->model;
    row("Model", html_escape(fm.family->name()) + ": " + html_escape(fm.family->summary()));
    for (int j = 0; j < fm.family->parameter_count(); ++j) {
      const ParameterSpec& p = fm.family->parameters()[static_cast<std::size_t>(j)];
      row((fm.log_link[static_cast<std::size_t>(j)] ? "ln " : "") + html_escape(p.name) + "(I) [" +
              html_escape(p.unit) + "]",
          polynomial_text(Polynomial{fm.coefficients[static_cast<std::size_t>(j)]}));
    }
  } else {
    const CurrentModel& m = s.joint.model;
    row("Model shape", "γ = " + fmt::format("{:.5g}", m.shape.gamma) + ", β = " + fmt::format("{:.5g}", m.shape.beta) +
                           ", A = " + fmt::format("{:.5g}", m.shape.A) + ", n = " + fmt::format("{:.4g}", m.shape.n));
    row("c0, f0", "c0 = " + fmt::format("{:.5g}", m.c0) + " N·s/mm, f0 = " + fmt::format("{:.5g}", m.f0) + " N");
    row("α(I) [N]", polynomial_text(m.alpha));
    row("k0(I) [N/mm]", polynomial_text(m.k0));
  }
  const bool converged = s.family_joint ? s.family_joint->converged : s.joint.converged;
  row("Joint fit", converged ? "<span class=\"ok\">converged</span>"
                             : "<span class=\"bad\">NOT converged</span>");
  row("Prediction", "the joint model at each run's current, from the record's first sample "
                    "(z = 0) along the conditioned displacement; no refit");
  row("Runs", std::to_string(s.runs.size()));
  o << "</table>\n";
}

void warnings(std::ostream& o, const ValidationSummary& s) {
  if (s.warnings.empty()) return;
  o << "<div class=\"note\"><b>Warnings</b><ul>\n";
  for (const std::string& w : s.warnings) o << "<li>" << html_escape(w) << "</li>\n";
  o << "</ul></div>\n";
}

std::string with_error(double value, double se, fmt::format_string<double> format) {
  return fmt::vformat(format, fmt::make_format_args(value)) + " ± " + fmt::vformat(format, fmt::make_format_args(se));
}

void score_table(std::ostream& o, const ValidationSummary& s) {
  const bool calibrated = s.calibrate_level_s.has_value();
  o << "<h2 id=\"scores\">Scores</h2>\n<div class=\"scroll\"><table>\n<tr><th class=\"l\">file</th>"
    << "<th>I [A]</th><th>RMSE [N]</th><th>NRMSE [%]</th><th>offset-free NRMSE [%]</th>"
    << "<th>shape NRMSE [%]</th>" << (calibrated ? "<th>uncalibrated NRMSE [%]</th>" : "")
    << "<th>gain</th><th>offset [N]</th>"
    << "<th>R²</th><th>RMSE / SD [%]</th><th>samples</th><th>window [s]</th><th class=\"l\">window</th></tr>\n";
  for (const RunValidation& r : s.runs) {
    const LevelFit& f = r.calibration ? r.calibration->fit : r.level;
    const std::string drift = level_drifted(f) ? " class=\"bad\"" : "";
    const double t0 = static_cast<double>(r.window.first) / r.sample_rate_hz;
    const double t1 = static_cast<double>(r.window.first + r.window.count) / r.sample_rate_hz;
    o << "<tr><td class=\"l\">" << html_escape(run_name(r)) << "</td><td>"
      << fmt::format("{:.3g}", r.current_a) << "</td><td>" << fmt::format("{:.3f}", r.scores.rmse_n) << "</td><td>"
      << fmt::format("{:.3f}", 100 * r.scores.nrmse) << "</td><td>"
      << fmt::format("{:.3f}", 100 * r.scores.nrmse_offset_free) << "</td><td>" << fmt::format("{:.3f}", 100 * r.level.nrmse_shape)
      << "</td>"
      << (calibrated ? "<td>" + (r.calibration ? fmt::format("{:.3f}", 100 * r.calibration->uncalibrated.nrmse) : "") + "</td>"
                     : "")
      << "<td" << drift << ">" << with_error(f.gain, f.gain_se, "{:.4f}") << "</td><td>"
      << with_error(f.offset_n, f.offset_se_n, "{:.2f}") << "</td><td>" << fmt::format("{:.5f}", r.scores.r2)
      << "</td><td>" << fmt::format("{:.3f}", 100 * r.scores.nrmse_sd) << "</td><td>" << r.scores.samples << "</td><td>" << fmt::format("{:.3f}", t0) << " – "
      << fmt::format("{:.3f}", t1) << "</td><td class=\"l\">" << to_string(r.window_source)
      << "</td></tr>\n";
  }
  o << "</table></div>\n<p class=\"se\">Against the calibrated, unfiltered force over each run's "
       "window. NRMSE = RMSE / peak |measured force| in the window; the offset-free NRMSE "
       "removes the mean error first (a load cell's zero moves between sessions); RMSE / SD "
       "divides by the measured force's standard deviation, the score of white-noise tests, "
       "whose peak is one rare excursion. Gain and offset: the least-squares fit measured ≈ gain · "
       "predicted + offset over the window, ± their standard errors (Newey–West, for the model's error "
       "repeats every cycle); the shape NRMSE is the error left after them, RMS / peak |measured − offset|: "
       "a record stronger or weaker than the fitted damper as a whole (another session: temperature, "
       "settled fluid, the current driver's or the load cell's calibration) scores as well there as "
       "one without drift. A gain whose ≈ 95 % interval (± 2 SE) lies outside 1 ± 5 % is marked and "
       "warned of. Worst NRMSE "
    << fmt::format("{:.3f}", 100 * s.worst_nrmse()) << " %, offset-free "
    << fmt::format("{:.3f}", 100 * s.worst_nrmse_offset_free()) << " %, shape "
    << fmt::format("{:.3f}", 100 * s.worst_nrmse_shape()) << " %.</p>\n";
  if (calibrated)
    o << "<p class=\"se\">Level calibrated: gain and offset fitted on the first "
      << html_escape(general_text(*s.calibrate_level_s, 6))
      << " s of each run's window and applied to the prediction; the scores, the shape NRMSE and the "
         "window are over the rest, the uncalibrated NRMSE is the prediction without them over the same "
         "samples.</p>\n";
}

std::string figure(const std::map<std::string, std::string>& svg, const std::string& name,
                   const std::string& caption) {
  return "<figure>" + svg.at(name) + "<figcaption>" + caption + "</figcaption></figure>\n";
}

void run_sections(std::ostream& o, const ValidationSummary& s,
                  const std::map<std::string, std::string>& svg, int max_points) {
  o << "<h2 id=\"runs\">Runs</h2>\n<p>Force over time: the whole record, scoring window "
       "shaded. Loops: the window; measured is the unfiltered force the scores are against. "
       "Curves are drawn at the figure's resolution: loops keep every sample that reaches a "
       "pixel the curve had not yet passed, time traces the smallest and largest sample per "
       "pixel column (at most "
    << max_points << " points).</p>\n";
  for (std::size_t i = 0; i < s.runs.size(); ++i) {
    const RunValidation& r = s.runs[i];
    const LevelFit& f = r.calibration ? r.calibration->fit : r.level;
    o << "<h3>" << html_escape(run_name(r)) << " — " << fmt::format("{:.3g}", r.current_a) << " A, NRMSE "
      << fmt::format("{:.3f}", 100 * r.scores.nrmse) << " %, R² " << fmt::format("{:.5f}", r.scores.r2) << ", gain "
      << fmt::format("{:.3f}", f.gain) << "</h3>\n"
      << figure(svg, run_figure(i, "time"), "measured and predicted force, scoring window shaded")
      << "<div class=\"grid2\">\n"
      << figure(svg, run_figure(i, "fx"), "force–displacement over the window")
      << figure(svg, run_figure(i, "fv"), "force–velocity over the window") << "</div>\n";
  }
}

}  // namespace

std::string render_validation_page(const ValidationSummary& s,
                                   const ValidationPageOptions& options) {
  const std::map<std::string, std::string> svg = draw(s, options);
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
    << "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
    << "<title>mrid validation — " << html_escape(s.campaign_name) << "</title>\n<style>"
    << kPageStyle << "</style>\n</head>\n<body>\n";
  header(o, s);
  warnings(o, s);
  score_table(o, s);
  run_sections(o, s, svg, options.max_points_per_plot);
  o << "</body>\n</html>\n";
  return o.str();
}

void write_validation_page(const fs::path& file, const ValidationSummary& summary,
                           const ValidationPageOptions& options) {
  const std::string html = render_validation_page(summary, options);
  write_text_atomically(file, [&html](std::ostream& out) { out << html; });
}

}  // namespace mrid
