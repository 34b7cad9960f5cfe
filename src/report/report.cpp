#include "report/report.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <map>
#include <optional>
#include <sstream>

#include "core/atomic_file.h"
#include "core/format.h"
#include "core/error.h"
#include "model/family/family.h"
#include "report/gnuplot.h"
#include "report/html.h"
#include "report/report_data.h"
#include "report/report_figures.h"
#include "tables/lookup.h"
#include "tables/tables.h"

namespace mrid {

namespace fs = std::filesystem;
using namespace report_internal;

namespace {

std::string value_with_error(double value, double std_error) {
  return fmt::format("{:.5g}", value) + "<span class=\"se\"> ± " + fmt::format("{:.2g}", std_error) + "</span>";
}

std::string fit_json_time(const fs::path& file) {
  std::error_code ec;
  const auto ftime = fs::last_write_time(file, ec);
  if (ec) return "unknown";
  const std::time_t t =
      std::chrono::system_clock::to_time_t(std::chrono::file_clock::to_sys(ftime));
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S UTC", &tm);
  return buf;
}

struct Page {
  const FitRecord& record;
  const fs::path& fit_json;
  const RebuiltCampaign& campaign;
  const std::optional<TableSet>& tables;
  const std::string& tables_error;
  const std::map<std::string, std::string>& svg;
  const ReportOptions& options;
};

std::string figure(const Page& p, const std::string& name, const std::string& caption) {
  return "<figure>" + p.svg.at(name) + "<figcaption>" + caption + "</figcaption></figure>\n";
}

std::string join(const std::vector<std::string>& parts, const std::string& separator) {
  std::string out;
  for (const std::string& part : parts) out += (out.empty() ? "" : separator) + part;
  return out;
}

std::string stroke_text(const Stroke& s) {
  return fmt::format("{:.4g}", s.frequency_hz) + " Hz, amplitude " + fmt::format("{:.4g}", s.amplitude_mm) + " mm";
}

// What one fitted run was conditioned and fitted over: the settings that
// are chosen per run (the automatic cut-off follows each run's stroke, the
// sample rate each file's rig, the window each record), for the runs table
// and for the header, which may state one value only if every run shares it.
struct RunConditioning {
  std::string current;  // "0.5", or "0 … 1" for a run with a current channel
  std::string file;
  std::optional<int> segment;
  std::string stroke;   // "none" for a record without a periodic stroke
  std::string window;   // how the span was chosen
  double t0_s = NAN, t1_s = NAN;
  std::string cycles;
  double sample_rate_hz = 0.0, cutoff_hz = 0.0, x_offset_mm = 0.0;
};

// `record_cutoff_hz`: records from before per-run cut-offs hold the first run's only.
template <class Fit>
RunConditioning conditioning_of(const Fit& r, const std::string& file, double record_cutoff_hz) {
  RunConditioning c;
  c.file = file;
  c.segment = r.segment;
  c.window = r.span_source;
  const double fs = r.sample_rate_hz > 0 ? r.sample_rate_hz : NAN;
  c.t0_s = r.span_first / fs;
  c.t1_s = (r.span_first + r.span_count) / fs;
  c.sample_rate_hz = r.sample_rate_hz;
  c.cutoff_hz = r.cutoff_hz > 0 ? r.cutoff_hz : record_cutoff_hz;
  c.x_offset_mm = r.x_offset_mm;
  return c;
}

template <class Fit>
RunConditioning fitted_run_conditioning(const Fit& r, const std::string& file, double record_cutoff_hz) {
  RunConditioning c = conditioning_of(r, file, record_cutoff_hz);
  c.current = fmt::format("{:.3g}", r.current_a);
  c.stroke = stroke_text(r.stroke);
  c.cycles = std::to_string(r.span_cycles);
  return c;
}

// In the page's run order (p.campaign.runs): per-run fits, then runs with a current channel.
std::vector<RunConditioning> run_conditioning(const Page& p) {
  std::vector<RunConditioning> out;
  const auto file = [&p](std::size_t i) { return p.campaign.runs[i].file; };
  const double cutoff = p.record.cutoff_hz;
  if (!p.record.family) {
    for (const RunFit& r : p.record.summary.runs) out.push_back(fitted_run_conditioning(r, file(out.size()), cutoff));
    return out;
  }
  for (const FamilyRunFit& r : p.record.family->runs)
    out.push_back(fitted_run_conditioning(r, file(out.size()), cutoff));
  for (const FamilyVaryingRun& r : p.record.family->varying) {
    RunConditioning c = conditioning_of(r, file(out.size()), cutoff);
    c.current = fmt::format("{:.3g}", r.current_min_a) + " … " + fmt::format("{:.3g}", r.current_max_a);
    c.stroke = r.has_stroke ? stroke_text(r.stroke) : "none";
    c.cycles = "—";
    out.push_back(c);
  }
  return out;
}

// The one value every run shares, as the page prints it (`format`), or
// nothing when they differ at that precision.
std::optional<std::string> shared_value(const std::vector<RunConditioning>& runs,
                                        double RunConditioning::*field, fmt::format_string<double> format) {
  std::optional<std::string> shared;
  for (const RunConditioning& r : runs) {
    const std::string text = fmt::vformat(format, fmt::make_format_args(r.*field));
    if (shared && *shared != text) return std::nullopt;
    shared = text;
  }
  return shared;
}

// "2.3 … 45.9 Hz, differs per run (see Fitted windows)".
std::string per_run_range(const std::vector<RunConditioning>& runs, double RunConditioning::*field,
                          const char* unit) {
  double lo = INFINITY, hi = -INFINITY;
  for (const RunConditioning& r : runs) lo = std::min(lo, r.*field), hi = std::max(hi, r.*field);
  return fmt::format("{:.4g}", lo) + " … " + fmt::format("{:.4g}", hi) + " " + unit +
         ", differs per run (see <a href=\"#windows\">Fitted windows</a>)";
}

void header(std::ostream& o, const Page& p) {
  const FitRecord& r = p.record;
  const auto row = [&o](const std::string& k, const std::string& v) {
    o << "<tr><td>" << k << "</td><td>" << v << "</td></tr>\n";
  };
  o << "<h1>Fit report: " << html_escape(r.campaign_name) << "</h1>\n<table class=\"meta\">\n";
  row("Campaign", html_escape(r.campaign_name));
  row("Source", "<code>" + html_escape(r.campaign_source.string()) + "</code>");
  row("Fit record", "<code>" + html_escape(p.fit_json.string()) + "</code>");
  row("Fitted with", "mrid " + html_escape(r.tool_version));
  if (!p.options.tool_version.empty())
    row("Report by", "mrid " + html_escape(p.options.tool_version));
  row("Method", r.thesis ? "thesis mode (the seed's procedure)" : "mrid method");
  const std::vector<RunConditioning> runs = run_conditioning(p);
  // A record without runs has only the record's own value to state.
  const std::optional<std::string> cutoff =
      runs.empty() ? fmt::format("{:.4g}", r.cutoff_hz) : shared_value(runs, &RunConditioning::cutoff_hz, "{:.4g}");
  std::string cond = "2nd-order Butterworth low-pass" +
                     (cutoff ? " at " + *cutoff + " Hz" : ", cut-off " + per_run_range(runs, &RunConditioning::cutoff_hz, "Hz")) +
                     ", " + (r.zero_phase ? "zero-phase (forward-backward)" : "causal (the seed's filter)");
  cond += r.thesis ? "; velocity by backward differences" : "; velocity by central differences";
  row("Conditioning", cond);
  if (!runs.empty()) {
    const std::optional<std::string> rate = shared_value(runs, &RunConditioning::sample_rate_hz, "{:.4g}");
    row("Sample rate", rate ? *rate + " Hz" : per_run_range(runs, &RunConditioning::sample_rate_hz, "Hz"));
  }
  if (r.family)
    row("Model", html_escape(r.family->family->name()) + ": " + html_escape(r.family->family->summary()));
  row("Gauge", r.family ? html_escape(r.family->family->gauge())
               : r.thesis ? "none: all seven parameters free (the seed's procedure); α values are "
                            "not comparable between runs"
                          : html_escape(kGaugeDescription));
  if (r.has_single_stroke()) {
    row("Stroke", stroke_text(r.stroke) + ", peak velocity " +
                      fmt::format("{:.4g}", r.stroke.peak_velocity_mm_s()) + " mm/s");
  } else {
    std::string list;
    for (const Stroke& s : r.strokes) list += (list.empty() ? "" : "; ") + stroke_text(s);
    row("Strokes", std::to_string(r.strokes.size()) + ": " + list +
                       " (tables need <code>mrid tables --stroke F,X</code>)");
  }
  row("Fit time", fmt::format("{:.3f}", r.family ? r.family->seconds : r.summary.seconds) +
                      " s (fit.json written " + fit_json_time(p.fit_json) + ")");
  row("Runs", std::to_string(runs.size()) +
                  (runs.size() < p.campaign.campaign_runs
                       ? " of the campaign's " + std::to_string(p.campaign.campaign_runs) + " (selected by --runs / --exclude)"
                       : ""));
  o << "</table>\n";
}

template <class Runs, class Joint>
void banners_for(std::ostream& o, const Page& p, const Runs& runs, const Joint& joint,
                 const std::string& solver_parameters) {
  bool all = joint.converged;
  for (const auto& r : runs) all = all && r.converged;
  if (!all) {
    o << "<div class=\"warn\"><h2>⚠ Not every fit converged</h2><ul>\n";
    for (std::size_t i = 0; i < runs.size(); ++i)
      if (const auto& r = runs[i]; !r.converged)
        o << "<li><b>" << html_escape(p.campaign.runs[i].file) << "</b> (" << fmt::format("{:.3g}", r.current_a)
          << " A): " << html_escape(r.termination) << "</li>\n";
    if (!joint.converged)
      o << "<li><b>joint model</b>: " << html_escape(joint.termination) << "</li>\n";
    o << "</ul>Parameters of these fits are not reliable.</div>\n";
  }
  std::vector<std::string> poorly;
  for (std::size_t i = 0; i < runs.size(); ++i)
    if (runs[i].identifiability.poor())
      poorly.push_back(p.campaign.runs[i].file + " (" + fmt::format("{:.3g}", runs[i].current_a) +
                       " A): " + join(runs[i].identifiability.problems, "; "));
  if (p.record.family && p.record.family->joint.identifiability.poor())
    poorly.push_back("joint model: " + join(p.record.family->joint.identifiability.problems, "; "));
  if (!poorly.empty()) {
    o << "<div class=\"warn\"><h2>⚠ Poorly identified parameters</h2><ul>\n";
    for (const std::string& line : poorly) o << "<li>" << html_escape(line) << "</li>\n";
    o << "</ul>The data do not pin these down (standard error above 100 % of the value, or "
         "|correlation| &gt; 0.99 in the solver's parameters "
      << html_escape(solver_parameters) << "): read them as one combination, not separately.</div>\n";
  }
  std::vector<std::string> notes = p.campaign.warnings;
  for (const auto& r : runs) notes.insert(notes.end(), r.warnings.begin(), r.warnings.end());
  if (p.record.family)
    for (const FamilyVaryingRun& v : p.record.family->varying) notes.insert(notes.end(), v.warnings.begin(), v.warnings.end());
  if (p.tables) notes.insert(notes.end(), p.tables->warnings.begin(), p.tables->warnings.end());
  if (!p.tables_error.empty()) notes.push_back(p.tables_error);
  if (notes.empty()) return;
  o << "<div class=\"note\"><b>Warnings</b><ul>\n";
  for (const std::string& n : notes) o << "<li>" << html_escape(n) << "</li>\n";
  o << "</ul></div>\n";
}

std::string parameter_names(const Family& f) {
  std::string out;
  for (const ParameterSpec& s : f.parameters()) out += (out.empty() ? "" : ", ") + s.name;
  return out;
}

void banners(std::ostream& o, const Page& p) {
  if (p.record.family)
    return banners_for(o, p, p.record.family->runs, p.record.family->joint,
                       parameter_names(*p.record.family->family));
  banners_for(o, p, p.record.summary.runs, p.record.summary.joint, "A, r = (γ − β)/A, c0, k0, α, f0");
}

bool any_free_n(const FitSummary& s) {
  for (const RunFit& r : s.runs)
    if (r.params.value.n != 2.0 || r.params.std_error.n != 0.0) return true;
  return false;
}

void family_parameter_table(std::ostream& o, const Page& p) {
  const FamilyFitSummary& s = *p.record.family;
  o << "<h2 id=\"parameters\">Per-run parameters (" << html_escape(s.family->name())
    << ")</h2>\n<div class=\"scroll\"><table>\n<tr><th>I [A]</th><th class=\"l\">file</th>";
  for (const ParameterSpec& spec : s.family->parameters())
    o << "<th>" << html_escape(spec.name) << " [" << html_escape(spec.unit) << "]</th>";
  o << "<th>RMSE [N]</th><th>NRMSE [%]</th><th>R²</th><th>iterations</th><th>converged</th></tr>\n";
  for (std::size_t i = 0; i < s.runs.size(); ++i) {
    const FamilyRunFit& r = s.runs[i];
    o << "<tr><td>" << fmt::format("{:.3g}", r.current_a) << "</td><td class=\"l\">" << html_escape(p.campaign.runs[i].file)
      << "</td>";
    for (std::size_t j = 0; j < r.value.size(); ++j) o << "<td>" << value_with_error(r.value[j], r.std_error[j]) << "</td>";
    o << "<td>" << fmt::format("{:.3f}", r.rmse_n) << "</td><td>" << fmt::format("{:.3f}", 100.0 * r.nrmse) << "</td><td>"
      << fmt::format("{:.5f}", r.r2) << "</td><td>" << r.iterations << "</td><td>"
      << (r.converged ? "<span class=\"ok\">yes</span>" : "<span class=\"bad\">NO</span>") << "</td></tr>\n";
  }
  o << "</table></div>\n<p class=\"se\">± values are standard errors (Newey–West corrected "
       "covariance). RMSE is against the unfiltered measured force over the fitted span; "
       "NRMSE = RMSE / peak |measured force|.</p>\n";
}

void parameter_table(std::ostream& o, const Page& p) {
  if (p.record.family) return family_parameter_table(o, p);
  const FitSummary& s = p.record.summary;
  const bool show_n = any_free_n(s);
  const std::string zu = show_n ? "mm⁻ⁿ" : "mm⁻²";
  o << "<h2 id=\"parameters\">Per-run parameters</h2>\n<div class=\"scroll\"><table>\n<tr>"
    << "<th>I [A]</th><th class=\"l\">file</th><th>γ [" << zu << "]</th><th>β [" << zu
    << "]</th><th>A</th>" << (show_n ? "<th>n</th>" : "")
    << "<th>c0 [N·s/mm]</th><th>k0 [N/mm]</th><th>α [" << (p.record.thesis ? "N per unit z" : "N")
    << "]</th><th>f0 [N]</th>"
    << "<th>RMSE [N]</th><th>NRMSE [%]</th><th>R²</th><th>iterations</th><th>converged</th></tr>\n";
  for (std::size_t i = 0; i < s.runs.size(); ++i) {
    const RunFit& r = s.runs[i];
    const BoucWenParams& v = r.params.value;
    const BoucWenParams& e = r.params.std_error;
    o << "<tr><td>" << fmt::format("{:.3g}", r.current_a) << "</td><td class=\"l\">"
      << html_escape(p.campaign.runs[i].file)
      << "</td><td>" << value_with_error(v.gamma, e.gamma) << "</td><td>"
      << value_with_error(v.beta, e.beta) << "</td><td>" << value_with_error(v.A, e.A) << "</td>";
    if (show_n) o << "<td>" << value_with_error(v.n, e.n) << "</td>";
    o << "<td>" << value_with_error(v.c0, e.c0) << "</td><td>" << value_with_error(v.k0, e.k0)
      << "</td><td>" << value_with_error(v.alpha, e.alpha) << "</td><td>"
      << value_with_error(v.f0, e.f0) << "</td><td>" << fmt::format("{:.3f}", r.rmse_n) << "</td><td>"
      << fmt::format("{:.3f}", 100.0 * r.nrmse) << "</td><td>" << fmt::format("{:.5f}", r.r2) << "</td><td>"
      << r.iterations << "</td><td>"
      << (r.converged ? "<span class=\"ok\">yes</span>" : "<span class=\"bad\">NO</span>")
      << "</td></tr>\n";
  }
  o << "</table></div>\n<p class=\"se\">± values are standard errors (Newey–West corrected "
       "covariance). RMSE is against the "
    << (p.record.thesis ? "filtered" : "unfiltered measured") << " force over the fitted span; "
    << "NRMSE = RMSE / peak |measured force|.</p>\n";
}

void window_table(std::ostream& o, const Page& p) {
  const std::vector<RunConditioning> runs = run_conditioning(p);
  const bool segments = std::any_of(runs.begin(), runs.end(), [](const RunConditioning& r) { return r.segment.has_value(); });
  o << "<h2 id=\"windows\">Fitted windows</h2>\n<div class=\"scroll\"><table>\n<tr>"
    << "<th>I [A]</th><th class=\"l\">file</th>" << (segments ? "<th>segment</th>" : "")
    << "<th>stroke</th><th>sample rate [Hz]</th><th>cut-off [Hz]</th><th class=\"l\">window</th>"
    << "<th>t0 [s]</th><th>t1 [s]</th><th>cycles</th><th>offset removed [mm]</th></tr>\n";
  for (const RunConditioning& r : runs) {
    o << "<tr><td>" << r.current << "</td><td class=\"l\">" << html_escape(r.file) << "</td>";
    if (segments) o << "<td>" << (r.segment ? std::to_string(*r.segment) : "—") << "</td>";
    o << "<td>" << r.stroke << "</td><td>" << fmt::format("{:.4g}", r.sample_rate_hz) << "</td><td>"
      << fmt::format("{:.4g}", r.cutoff_hz) << "</td><td class=\"l\">" << html_escape(r.window) << "</td><td>"
      << fmt::format("{:.3f}", r.t0_s) << "</td><td>" << fmt::format("{:.3f}", r.t1_s) << "</td><td>" << r.cycles
      << "</td><td>" << fmt::format("{:.4g}", r.x_offset_mm) << "</td></tr>\n";
  }
  o << "</table></div>\n<p class=\"se\">The window is the run's steady stroke cycles found "
       "in the displacement envelope (lead-in, amplitude ramps and pauses left out), unless "
       "set explicitly; it is shaded in the displacement plots below. The displacement is "
       "centred on its mean over the window before fitting. The low-pass cut-off is the run's "
       "own: unless set, 9 × its stroke frequency.</p>\n";
}

void family_joint_model(std::ostream& o, const Page& p) {
  const FamilyJointFit& j = p.record.family->joint;
  const Family& f = *j.model.family;
  o << "<h3>Joint current-dependent model</h3>\n<table class=\"meta\">\n";
  for (int k = 0; k < f.parameter_count(); ++k) {
    const ParameterSpec& spec = f.parameters()[static_cast<std::size_t>(k)];
    const bool log = j.model.log_link[static_cast<std::size_t>(k)];
    const std::string poly = polynomial_text(Polynomial{j.model.coefficients[static_cast<std::size_t>(k)]});
    o << "<tr><td>" << html_escape(spec.name) << "(I) [" << html_escape(spec.unit) << "]</td><td>"
      << (log ? "exp(" + poly + ")" : poly);
    // With a current channel: the parameter at each level visited, ± 1 standard error.
    std::string at_levels;
    for (const FamilyJointFit::Level& l : j.levels)
      at_levels += (at_levels.empty() ? "" : "; ") + fmt::format("{:.3g}", l.current_a) + " A: " +
                   fmt::format("{:.5g}", l.value[static_cast<std::size_t>(k)]) + " ± " +
                   fmt::format("{:.2g}", l.std_error[static_cast<std::size_t>(k)]);
    if (!at_levels.empty()) o << "<br><span class=\"se\">" << html_escape(at_levels) << "</span>";
    o << "</td></tr>\n";
  }
  o << "<tr><td>fit</td><td>RMSE " << fmt::format("{:.3f}", j.rmse_n) << " N over all runs, " << j.iterations
    << " iterations, "
    << (j.converged ? "<span class=\"ok\">converged</span>" : "<span class=\"bad\">NOT converged</span>")
    << "</td></tr>\n</table>\n";
}

void joint_model(std::ostream& o, const Page& p) {
  if (p.record.family) return family_joint_model(o, p);
  const FitSummary& s = p.record.summary;
  const JointFit& j = s.joint;
  const HysteresisShape& sh = j.model.shape;
  o << "<h3>Joint current-dependent model</h3>\n<table class=\"meta\">\n";
  if (j.model.shape_varies()) {
    o << "<tr><td>shape</td><td>A(I) = exp(" << polynomial_text(j.model.log_A)
      << "), r = (γ − β)/A = " << fmt::format("{:.5g}", (sh.gamma - sh.beta) / sh.A)
      << ", n = " << fmt::format("{:.4g}", sh.n) << " (at 0 A: γ = " << fmt::format("{:.5g}", sh.gamma)
      << ", β = " << fmt::format("{:.5g}", sh.beta) << ", A = " << fmt::format("{:.5g}", sh.A) << ")</td></tr>\n"
      << "<tr><td>c0(I) [N·s/mm], f0</td><td>" << polynomial_text(j.model.c0_poly)
      << "; f0 = " << fmt::format("{:.5g}", j.model.f0) << " N</td></tr>\n";
  } else {
    o << "<tr><td>shape</td><td>γ = " << fmt::format("{:.5g}", sh.gamma) << ", β = " << fmt::format("{:.5g}", sh.beta)
      << ", A = " << fmt::format("{:.5g}", sh.A) << ", n = " << fmt::format("{:.4g}", sh.n) << "</td></tr>\n"
      << "<tr><td>c0, f0</td><td>c0 = " << fmt::format("{:.5g}", j.model.c0)
      << " N·s/mm, f0 = " << fmt::format("{:.5g}", j.model.f0) << " N</td></tr>\n";
  }
  o
    << "<tr><td>α(I) [N]</td><td>" << polynomial_text(j.model.alpha) << "</td></tr>\n"
    << "<tr><td>k0(I) [N/mm]</td><td>" << polynomial_text(j.model.k0) << "</td></tr>\n"
    << "<tr><td>fit</td><td>RMSE " << fmt::format("{:.3f}", j.rmse_n) << " N over all runs, "
    << j.iterations << " iterations, "
    << (j.converged ? "<span class=\"ok\">converged</span>"
                    : "<span class=\"bad\">NOT converged</span>")
    << "</td></tr>\n"
    << "<tr><td>cubic fits to the per-run values</td><td>α(I) = "
    << polynomial_text(s.alpha_poly.poly) << "<br>k0(I) = " << polynomial_text(s.k0_poly.poly)
    << "</td></tr>\n</table>\n";
}

void current_section(std::ostream& o, const Page& p) {
  if (p.record.summary.runs.empty()) return;
  o << "<h2 id=\"current\">Current dependence</h2>\n<div class=\"grid2\">\n"
    << figure(p, kAlphaFigure, "α per run (±1 standard error), its cubic fit and the joint model")
    << figure(p, kK0Figure, "k0 per run (±1 standard error), its cubic fit and the joint model")
    << "</div>\n";
}

template <class Runs>
void run_headings(std::ostream& o, const Page& p, const Runs& runs);

// Runs with a current channel, after the per-run ones in p.campaign.runs:
// the joint model along the current (no per-run fit exists).
void varying_run_headings(std::ostream& o, const Page& p) {
  const FamilyFitSummary& s = *p.record.family;
  if (s.varying.empty()) return;
  const FamilyJointFit& j = s.joint;
  o << "<p>Runs with a current channel are fitted by the joint model only, their parameters "
       "following the coil current u(t), which lags the driver's current i by u̇ = −η(u − i): η = "
    << fmt::format("{:.4g}", j.eta_per_s) << " 1/s (corner " << fmt::format("{:.4g}", j.eta_per_s / (2 * M_PI)) << " Hz), "
    << (j.eta_fixed ? "fixed by the user" : "fitted, standard error " + fmt::format("{:.2g}", j.eta_std_error) + " 1/s")
    << ". Their loops show the joint model along the record.</p>\n";
  for (std::size_t k = 0; k < s.varying.size(); ++k) {
    const FamilyVaryingRun& r = s.varying[k];
    const std::size_t i = s.runs.size() + k;
    o << "<h3>" << html_escape(p.campaign.runs[i].file) << " — current " << fmt::format("{:.3g}", r.current_min_a)
      << " … " << fmt::format("{:.3g}", r.current_max_a) << " A"
      << (r.has_stroke ? "" : ", no periodic stroke") << ", RMSE " << fmt::format("{:.3f}", r.rmse_n) << " N, R² "
      << fmt::format("{:.5f}", r.r2) << "</h3>\n"
      << "<div class=\"grid3\">\n"
      << figure(p, run_figure(i, "fx"), "force–displacement")
      << figure(p, run_figure(i, "fv"), "force–velocity")
      << figure(p, run_figure(i, "res"), "residual over time")
      << figure(p, run_figure(i, "window"), "displacement, fitted window shaded") << "</div>\n";
  }
}

void run_sections(std::ostream& o, const Page& p) {
  o << "<h2 id=\"runs\">Runs</h2>\n<p>Loops: conditioned (filtered) measured force and the "
       "fitted model simulated along the measured displacement, hysteretic state at its periodic "
       "steady state. Residual: fitted − "
    << (p.record.thesis ? "filtered" : "unfiltered measured")
    << " force, the fit's own residuals. Curves are drawn at the figure's resolution: loops "
       "keep every sample that reaches a pixel the curve had not yet passed (steady cycles "
       "retrace one another), time traces the smallest and largest sample per pixel column "
       "(at most "
    << p.options.max_points_per_plot << " points).</p>\n";
  if (p.record.family) {
    run_headings(o, p, p.record.family->runs);
    return varying_run_headings(o, p);
  }
  run_headings(o, p, p.record.summary.runs);
}

template <class Runs>
void run_headings(std::ostream& o, const Page& p, const Runs& runs) {
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const auto& r = runs[i];
    o << "<h3>" << html_escape(p.campaign.runs[i].file) << " — " << fmt::format("{:.3g}", r.current_a) << " A, RMSE "
      << fmt::format("{:.3f}", r.rmse_n) << " N, R² " << fmt::format("{:.5f}", r.r2)
      << (r.converged ? "" : " <span class=\"bad\">NOT converged</span>") << "</h3>\n"
      << "<div class=\"grid3\">\n"
      << figure(p, run_figure(i, "fx"), "force–displacement")
      << figure(p, run_figure(i, "fv"), "force–velocity")
      << figure(p, run_figure(i, "res"), "residual over time")
      << figure(p, run_figure(i, "window"), "displacement, fitted window shaded") << "</div>\n";
  }
}

std::size_t count_saturated(const FlagGrid<std::uint8_t>& g) {
  std::size_t n = 0;
  for (auto v : g.values) n += v != kAchieved;
  return n;
}

void table_section(std::ostream& o, const Page& p) {
  o << "<h2 id=\"tables\">Lookup tables</h2>\n";
  if (!p.tables) {
    o << "<p>" << (p.tables_error.empty() ? std::string("No tables in this folder (no tables.json).")
                                           : html_escape(p.tables_error) + ".")
      << " Build them with <code>mrid tables "
      << html_escape((p.fit_json).string()) << " -o " << html_escape(p.fit_json.parent_path().string())
      << "</code>, then run <code>mrid report</code> again.</p>\n";
    return;
  }
  const TableSet& t = *p.tables;
  o << "<p>From tables.json (source: " << html_escape(t.source) << "). Forward F(I, v): "
    << t.current_a.size() << " currents × " << t.velocity_mm_s.size()
    << " velocities; inverse I(v, F): " << t.velocity_mm_s.size() << " velocities × "
    << t.force_n.size() << " forces. ";
  const double v_lo = t.velocity_mm_s.front(), v_hi = t.velocity_mm_s.back();
  if (-t.peak_velocity_mm_s > v_lo || t.peak_velocity_mm_s < v_hi)
    o << "Dashed lines: ±" << fmt::format("{:.4g}", t.peak_velocity_mm_s)
      << " mm/s, the stroke's peak velocity, beyond which the table holds the value at the "
         "peak. ";
  o << "Inverse cells the damper cannot reach (saturated): accelerating "
    << count_saturated(t.current_accel_saturation) << ", decelerating "
    << count_saturated(t.current_decel_saturation) << " of "
    << t.current_accel_saturation.values.size() << ".</p>\n<div class=\"grid2\">\n"
    << figure(p, kTableFigures[0], "forward table F(I, v), accelerating (a &gt; 0)")
    << figure(p, kTableFigures[1], "forward table F(I, v), decelerating (a ≤ 0)")
    << figure(p, kTableFigures[2], "inverse table I(v, F), accelerating (a &gt; 0)")
    << figure(p, kTableFigures[3], "inverse table I(v, F), decelerating (a ≤ 0)") << "</div>\n";
}

std::string comma_list(const std::vector<std::string>& names) {
  std::string t;
  for (const std::string& n : names) t += (t.empty() ? "" : ", ") + n;
  return t;
}

// In the family's parameter order (as the CLI's summary).
std::string layout_cell(const std::map<std::string, int>& layout, const std::string& family) {
  std::string t;
  for (const auto& [name, degree] : varying_degrees(layout, find_family(family)))
    t += (t.empty() ? "" : ", ") + name + " " + std::to_string(degree);
  return t.empty() ? "all constant" : html_escape(t);
}

void degree_section(std::ostream& o, const DegreeSearch& d, const std::string& family) {
  o << "<p>Degrees in I of " << html_escape(family)
    << "'s polynomials, by the same cross-validation: each round lowers one parameter's degree by one "
       "or to 0 and keeps the lowest mean held-out NRMSE when it is within 1 % of the best so far ("
    << d.trials.size() << " trials, " << fmt::format("{:.2f}", d.seconds) << " s"
    << (d.fixed.empty() ? std::string() : "; set by the user, not searched: " + html_escape(comma_list(d.fixed)))
    << ").</p>\n<div class=\"scroll\"><table>\n<tr><th class=\"l\">step</th><th class=\"l\">degrees (others 0)</th>"
       "<th>joint coefficients</th><th>held-out NRMSE [%] (mean)</th><th>held-out NRMSE [%] (worst)</th></tr>\n";
  auto row = [&](const std::string& step, const std::string& layout, int coefficients, double mean, double worst) {
    o << "<tr><td class=\"l\">" << step << "</td><td class=\"l\">" << layout << "</td><td>" << coefficients
      << "</td><td>" << fmt::format("{:.3f}", 100 * mean) << "</td><td>" << fmt::format("{:.3f}", 100 * worst) << "</td></tr>\n";
  };
  row("start (the family's)", layout_cell(d.start, family), d.start_coefficients, d.start_cv_nrmse,
      d.start_cv_nrmse_worst);
  for (const DegreeTrial& t : d.trials)
    if (t.accepted)
      row("round " + std::to_string(t.round), html_escape(t.parameter) + " → " + std::to_string(t.degree),
          t.coefficients, t.cv_nrmse, t.cv_nrmse_worst);
  row("<b>chosen</b>", layout_cell(d.chosen, family), d.coefficients, d.cv_nrmse, d.cv_nrmse_worst);
  o << "</table></div>\n";
  if (!d.note.empty()) o << "<p class=\"bad\">Not applied: " << html_escape(d.note) << ".</p>\n";
}

void selection_section(std::ostream& o, const Page& p) {
  if (!p.record.selection) return;
  const ModelSelection& m = *p.record.selection;
  o << "<h2 id=\"choice\">Model choice</h2>\n<p>Every family fitted to all runs, then scored by "
    << html_escape(m.method) << " (" << m.folds << " fold" << (m.folds == 1 ? "" : "s")
    << "): the joint model fitted without the held-out data predicts it from the record's first "
       "sample. Chosen: the lowest mean held-out NRMSE; within 1 % of it, the fewest joint "
       "coefficients.</p>\n<div class=\"scroll\"><table>\n<tr><th class=\"l\">family</th><th>parameters</th>"
       "<th>joint coefficients (family defaults)</th><th>fit NRMSE [%] (mean per run)</th><th>joint RMSE [N]</th>"
       "<th>held-out NRMSE [%] (mean)</th><th>held-out NRMSE [%] (worst)</th><th>time [s]</th><th class=\"l\"></th></tr>\n";
  for (const FamilyScore& s : m.scores) {
    o << "<tr><td class=\"l\">" << html_escape(s.family) << "</td>";
    if (!s.error.empty()) {
      o << "<td colspan=\"7\" class=\"l\">not scored: " << html_escape(s.error) << "</td><td></td></tr>\n";
      continue;
    }
    o << "<td>" << s.parameters << "</td><td>" << s.coefficients << "</td><td>" << fmt::format("{:.3f}", 100 * s.fit_nrmse)
      << "</td><td>" << fmt::format("{:.3f}", s.fit_rmse_n) << "</td><td>" << fmt::format("{:.3f}", 100 * s.cv_nrmse) << "</td><td>"
      << fmt::format("{:.3f}", 100 * s.cv_nrmse_worst) << "</td><td>" << fmt::format("{:.2f}", s.seconds) << "</td><td class=\"l\">"
      << (s.family == m.chosen ? "<b>chosen</b>" : "") << (s.converged ? "" : " <span class=\"bad\">not all converged</span>")
      << "</td></tr>\n";
  }
  o << "</table></div>\n";
  if (m.degrees) degree_section(o, *m.degrees, m.chosen);
}

std::string render(const Page& p) {
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
    << "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
    << "<title>mrid fit report — " << html_escape(p.record.campaign_name) << "</title>\n<style>"
    << kPageStyle << "</style>\n</head>\n<body>\n";
  header(o, p);
  banners(o, p);
  selection_section(o, p);
  parameter_table(o, p);
  window_table(o, p);
  joint_model(o, p);
  current_section(o, p);
  run_sections(o, p);
  table_section(o, p);
  o << "</body>\n</html>\n";
  return o.str();
}

FitRecord load_record(const fs::path& fit_json) {
  if (!fs::exists(fit_json))
    throw Error(fit_json.string() + ": no fit record here (run `mrid fit` first)");
  return read_fit_json(fit_json);
}

// Whether tables.json was built from this fit: a refit into the folder
// leaves the earlier fit's tables, which must not be shown as this fit's.
bool tables_from(const nlohmann::json& tables_json, const FitRecord& record) {
  if (!tables_json.contains("provenance") || !tables_json["provenance"].contains("model")) return true;
  return tables_json["provenance"]["model"] == table_model_json(record);
}

// The tables are optional: a folder without them gets a note; a tables.json
// that cannot be read, or was built from another fit, gets a warning instead
// of costing the whole report.
std::optional<TableSet> load_tables(const fs::path& out_dir, const FitRecord& record, std::string& error) {
  const fs::path file = out_dir / "tables.json";
  if (!fs::exists(file)) return std::nullopt;
  try {
    const nlohmann::json j = read_tables_json(file);
    TableSet t = table_set_from_json(j, file.string());
    if (!tables_from(j, record)) {
      error = "tables not shown: " + file.string() +
              " was built from an earlier fit (its model is not this fit.json's); rebuild them with mrid tables";
      return std::nullopt;
    }
    return t;
  } catch (const std::exception& e) {
    error = std::string("tables not shown: ") + e.what();
    return std::nullopt;
  }
}

}  // namespace

void write_report(const fs::path& out_dir, const ReportOptions& options) {
  const fs::path fit_json = options.fit_json.empty() ? out_dir / "fit.json" : options.fit_json;
  std::optional<FitRecord> loaded;
  const FitRecord& record = options.record ? *options.record : loaded.emplace(load_record(fit_json));
  const RebuiltCampaign campaign =
      rebuild_campaign(record, fit_json, options.campaign, options.settings, options.campaign_data);
  std::string tables_error;
  const std::optional<TableSet> tables =
      options.tables ? std::optional<TableSet>(*options.tables) : load_tables(out_dir, record, tables_error);

  std::map<std::string, std::string> svg;
  {
    const ScratchFolder scratch("mrid-report-");
    FigureOptions fo;
    fo.gnuplot = {options.gnuplot, options.gnuplot_timeout_s};
    fo.max_points_per_plot = options.max_points_per_plot;
    svg = draw_figures(record, campaign, tables, scratch.path(), fo);
  }
  const Page page{record, fit_json, campaign, tables, tables_error, svg, options};
  const std::string html = render(page);
  write_text_atomically(out_dir / "report.html", [&html](std::ostream& out) { out << html; });
}

struct ReportGnuplots::Impl {
  report_internal::ScratchFolder folder{"mrid-gnuplots-"};
  report_internal::GnuplotPool pool;
  Impl(int servers, const std::string& gnuplot) : pool(servers, gnuplot, folder.path()) {}
};

ReportGnuplots::ReportGnuplots(int servers, const std::string& gnuplot) {
  try {
    impl_ = std::make_unique<Impl>(servers, gnuplot);
    report_internal::use_gnuplot_pool(&impl_->pool);
  } catch (const Error&) {
    impl_.reset();
  }
}

ReportGnuplots::~ReportGnuplots() {
  if (impl_) report_internal::use_gnuplot_pool(nullptr);
}

}  // namespace mrid
