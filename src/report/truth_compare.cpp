#include "report/truth_compare.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/format.h"
#include "core/error.h"
#include "fit/json_reader.h"
#include "report/html.h"
#include "model/synth.h"
#include "tables/tables.h"

namespace mrid {

CurrentModel truth_current_model(const SynthTruth& truth) {
  CurrentModel m;
  m.shape = truth.shape();
  m.c0 = truth.c0;
  m.f0 = truth.f0;
  m.alpha.coefficients = truth.alpha_poly;
  m.k0.coefficients = truth.k0_poly;
  return m;
}

namespace {

nlohmann::json parse_json_file(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw Error(file.string() + ": cannot open truth file");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw Error(file.string() + ": not valid JSON (" + e.what() + ")");
  }
}

// A truth is exact: every value it holds is a finite number.
TruthRun thesis_truth_run(const JsonReader& rd, const nlohmann::json& r, const std::string& w) {
  const auto v = [&](const char* key) { return rd.num(r, key, w); };
  return {v("current_a"), {v("gamma"), v("beta"), v("A"), v("c0"), v("k0"), v("alpha"), v("f0"), v("n")}, nullptr, {}};
}

TruthRun family_truth_run(const JsonReader& rd, const Family& family, const nlohmann::json& r, const std::string& w) {
  TruthRun t;
  t.current_a = rd.num(r, "current_a", w);
  t.family = &family;
  const nlohmann::json& params = rd.at(r, "params", w);
  for (const ParameterSpec& p : family.parameters()) t.theta.push_back(rd.num(params, p.name, w + "params."));
  return t;
}

constexpr int kLoopSamples = 4000;  // per cycle, both loops at the same phases

}  // namespace

std::vector<TruthRun> read_truth_json(const std::filesystem::path& file) {
  const nlohmann::json j = parse_json_file(file);
  if (!j.contains("runs") || !j["runs"].is_array())
    throw Error(file.string() + ": missing array 'runs'");
  const Family* family = nullptr;
  if (j.contains("model_family")) {
    const std::string name = j["model_family"].is_string() ? j["model_family"].get<std::string>() : "";
    family = find_family(name);
    if (!family) throw Error(file.string() + ": model_family '" + name + "' is not one of " + family_names());
  }
  const JsonReader rd{file.string()};
  std::vector<TruthRun> out;
  for (std::size_t i = 0; i < j["runs"].size(); ++i) {
    const std::string w = "runs[" + std::to_string(i) + "].";
    out.push_back(family ? family_truth_run(rd, *family, j["runs"][i], w) : thesis_truth_run(rd, j["runs"][i], w));
  }
  return out;
}

namespace {

double rms_fraction(const Eigen::VectorXd& truth, const Eigen::VectorXd& model) {
  return std::sqrt((truth - model).squaredNorm() / static_cast<double>(truth.size())) / truth.cwiseAbs().maxCoeff();
}

Eigen::VectorXd thesis_loop(const BoucWenParams& p, const Stroke& stroke) {
  return steady_state_loop(p, stroke, kLoopSamples).force_n;
}

Eigen::VectorXd truth_loop(const TruthRun& t, const Stroke& stroke) {
  return t.family ? family_steady_loop(*t.family, t.theta, stroke, kLoopSamples) : thesis_loop(t.params, stroke);
}

}  // namespace

double loop_error_fraction(const BoucWenParams& truth, const BoucWenParams& model,
                           const Stroke& stroke) {
  return rms_fraction(thesis_loop(truth, stroke), thesis_loop(model, stroke));
}

namespace {

// The run's stroke, else the campaign's; a loop needs one.
Stroke loop_stroke(const Stroke& run, const Stroke& campaign, double current_a) {
  const Stroke s = run.frequency_hz > 0 ? run : campaign;
  if (!(s.frequency_hz > 0) || !(s.amplitude_mm > 0))
    throw Error("the run at " + std::to_string(current_a) +
                " A has no stroke to compare steady loops under (a record without a stroke)");
  return s;
}

const TruthRun& truth_at(const std::vector<TruthRun>& truth, double current_a) {
  const TruthRun* t = nullptr;
  for (const TruthRun& c : truth)
    if (std::abs(c.current_a - current_a) < 1e-6) t = &c;
  if (!t) throw Error("no truth for current " + std::to_string(current_a) + " A");
  return *t;
}

// The larger, a NaN (an undefined error) counting as the worst.
double worse(double a, double b) { return std::isnan(a) || std::isnan(b) ? NAN : std::max(a, b); }

void add(Fidelity& f, RunFidelity rf) {
  f.worst_run_loop_error = worse(f.worst_run_loop_error, rf.run_loop_error);
  f.worst_joint_loop_error = worse(f.worst_joint_loop_error, rf.joint_loop_error);
  if (std::isfinite(rf.k0_error)) f.worst_abs_k0_error = std::max(f.worst_abs_k0_error, std::abs(rf.k0_error));
  if (std::isfinite(rf.amplitude_error))
    f.worst_abs_amplitude_error = std::max(f.worst_abs_amplitude_error, std::abs(rf.amplitude_error));
  f.runs.push_back(rf);
}

Fidelity compare_family_fit(const FamilyFitSummary& fit, const Stroke& campaign_stroke,
                            const std::vector<TruthRun>& truth) {
  Fidelity f;
  const Family& family = *fit.family;
  for (const FamilyRunFit& r : fit.runs) {
    const TruthRun& t = truth_at(truth, r.current_a);
    const Stroke stroke = loop_stroke(r.stroke, campaign_stroke, r.current_a);
    const Eigen::VectorXd loop = truth_loop(t, stroke);
    RunFidelity rf{r.current_a, rms_fraction(loop, family_steady_loop(family, r.value, stroke, kLoopSamples)),
                   rms_fraction(loop, family_steady_loop(family, fit.joint.model.at(r.current_a), stroke,
                                                         kLoopSamples)),
                   NAN, NAN};
    add(f, rf);
  }
  return f;
}

}  // namespace

Fidelity compare_with_truth(const FitRecord& fit, const std::vector<TruthRun>& truth) {
  if (fit.family) return compare_family_fit(*fit.family, fit.stroke, truth);
  Fidelity f;
  const CurrentModel& m = fit.summary.joint.model;
  for (const RunFit& r : fit.summary.runs) {
    const TruthRun& t = truth_at(truth, r.current_a);
    const BoucWenParams joint = m.at(r.current_a);
    const Stroke stroke = loop_stroke(r.stroke, fit.stroke, r.current_a);
    const Eigen::VectorXd loop = truth_loop(t, stroke);
    RunFidelity rf{r.current_a, rms_fraction(loop, thesis_loop(r.params.value, stroke)),
                   rms_fraction(loop, thesis_loop(joint, stroke)), NAN, NAN};
    if (!t.family) {
      rf.k0_error = joint.k0 - t.params.k0;
      rf.amplitude_error = hysteretic_force_amplitude(joint) / hysteretic_force_amplitude(t.params) - 1.0;
    }
    add(f, rf);
  }
  return f;
}

std::optional<WhiteNoiseTruth> read_white_noise_truth(const std::filesystem::path& file) {
  const nlohmann::json j = parse_json_file(file);
  if (!j.contains("current_lag") || !j.contains("truth")) return std::nullopt;
  const JsonReader rd{file.string()};
  WhiteNoiseTruth t;
  const std::string name = rd.text(j, "model_family", "");
  t.model.family = find_family(name);
  if (!t.model.family) throw Error(file.string() + ": model_family '" + name + "' is not one of " + family_names());
  const nlohmann::json& truth = rd.at(j, "truth", "");
  for (const ParameterSpec& p : t.model.family->parameters()) {
    const std::string w = "truth." + p.name + ".";
    const nlohmann::json& poly = rd.at(truth, p.name, "truth.");
    t.model.coefficients.push_back(rd.nums(poly, "coefficients", w));
    t.model.log_link.push_back(rd.text_or(poly, "link", w, "identity") == "log");
  }
  const nlohmann::json& levels = rd.at(j, "levels", "");
  rd.require_array(levels, "levels");
  for (std::size_t i = 0; i < levels.size(); ++i)
    t.levels_a.push_back(rd.num(levels[i], "current_a", "levels[" + std::to_string(i) + "]."));
  t.eta_per_s = rd.num(rd.at(j, "current_lag", ""), "eta_per_s", "current_lag.");
  if (t.levels_a.empty()) throw Error(file.string() + ": white-noise truth lists no current levels");
  return t;
}

WhiteNoiseFidelity compare_with_white_noise_truth(const FitRecord& fit, const WhiteNoiseTruth& truth,
                                                  const std::optional<Stroke>& stroke) {
  const Family& family = *truth.model.family;
  if (!fit.family)
    throw Error("the truth is a white-noise test of the '" + family.name() +
                "' family; the fit is the thesis model's of sine runs (fit the white-noise record to compare)");
  if (fit.family->family != &family)
    throw Error("the truth is a white-noise test of the '" + family.name() + "' family; the fit is of '" +
                fit.family->family->name() + "'");
  if (fit.family->varying.empty())
    throw Error("the truth is a white-noise test; the fit has no run with a current channel");
  WhiteNoiseFidelity f;
  f.family = &family;
  f.eta_per_s = fit.family->joint.eta_per_s;
  f.eta_truth_per_s = truth.eta_per_s;
  f.stroke = stroke;
  f.worst_loop_error = stroke ? 0.0 : NAN;
  for (double current : truth.levels_a) {
    WhiteNoiseFidelity::Level l;
    l.current_a = current;
    l.value = fit.family->joint.model.at(current);
    l.truth = truth.model.at(current);
    for (std::size_t k = 0; k < l.value.size(); ++k)
      l.error.push_back(l.truth[k] != 0.0 ? l.value[k] / l.truth[k] - 1.0 : l.value[k] - l.truth[k]);
    if (stroke) {
      l.loop_error = rms_fraction(family_steady_loop(family, l.truth, *stroke, kLoopSamples),
                                  family_steady_loop(family, l.value, *stroke, kLoopSamples));
      f.worst_loop_error = worse(f.worst_loop_error, l.loop_error);
    }
    f.levels.push_back(std::move(l));
  }
  return f;
}

std::string WhiteNoiseFidelity::Report() const {
  fmt::memory_buffer o;
  const auto out = std::back_inserter(o);
  fmt::format_to(out, "white-noise truth ({}): eta {:.4g} 1/s, truth {:.4g} ({:+.2f} %)\n", family->name(), eta_per_s,
                 eta_truth_per_s, 100 * (eta_per_s / eta_truth_per_s - 1));
  fmt::format_to(out, "parameter errors in % of the truth (absolute where the truth is 0), joint model at each level:\n");
  fmt::format_to(out, "{:>7}", "I [A]");
  for (const ParameterSpec& p : family->parameters()) fmt::format_to(out, " {:>9}", p.name);
  fmt::format_to(out, "{}\n", stroke ? "   loop err%" : "");
  for (const Level& l : levels) {
    fmt::format_to(out, "{:7.3f}", l.current_a);
    for (std::size_t k = 0; k < l.error.size(); ++k)
      fmt::format_to(out, " {:+9.3f}", l.truth[k] != 0.0 ? 100 * l.error[k] : l.error[k]);
    if (stroke) fmt::format_to(out, " {:11.4f}", 100 * l.loop_error);
    fmt::format_to(out, "\n");
  }
  if (stroke)
    fmt::format_to(out, "worst steady-loop error {:.4f} % of peak at the stroke {:.4g} Hz, {:.4g} mm\n",
                   100 * worst_loop_error, stroke->frequency_hz, stroke->amplitude_mm);
  else
    fmt::format_to(out, "(steady loops need a stroke: white noise has none; pass --stroke F,X)\n");
  return fmt::to_string(o);
}

std::string Fidelity::Report() const {
  fmt::memory_buffer o;
  const auto out = std::back_inserter(o);
  fmt::format_to(out, "{:>7} {:>14} {:>14} {:>14} {:>14}\n", "I [A]", "run loop err%", "joint loop %", "k0 err N/mm",
                 "ampl. err %");
  const bool thesis = !runs.empty() && std::isfinite(runs.front().k0_error);
  auto cell = [](double v) { return std::isfinite(v) ? fmt::format("{:14.4f}", v) : fmt::format("{:>14}", "-"); };
  for (const RunFidelity& r : runs)
    fmt::format_to(out, "{:7.3f} {:14.4f} {:14.4f} {} {}\n", r.current_a, 100 * r.run_loop_error,
                   100 * r.joint_loop_error, cell(r.k0_error), cell(100 * r.amplitude_error));
  fmt::format_to(out, "{:>7} {:14.4f} {:14.4f} {} {}\n", "worst", 100 * worst_run_loop_error,
                 100 * worst_joint_loop_error, cell(thesis ? worst_abs_k0_error : NAN),
                 cell(thesis ? 100 * worst_abs_amplitude_error : NAN));
  if (runs.empty()) fmt::format_to(out, "(no runs to compare)\n");
  return fmt::to_string(o);
}

}  // namespace mrid
