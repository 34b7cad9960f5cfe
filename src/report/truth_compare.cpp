#include "report/truth_compare.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.h"
#include "model/synth.h"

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

std::vector<TruthRun> read_truth_json(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw Error(file.string() + ": cannot open truth file");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw Error(file.string() + ": not valid JSON (" + e.what() + ")");
  }
  if (!j.contains("runs") || !j["runs"].is_array())
    throw Error(file.string() + ": missing array 'runs'");
  std::vector<TruthRun> out;
  for (const auto& r : j["runs"]) {
    try {
      out.push_back({r.at("current_a").get<double>(),
                     {r.at("gamma").get<double>(), r.at("beta").get<double>(),
                      r.at("A").get<double>(), r.at("c0").get<double>(), r.at("k0").get<double>(),
                      r.at("alpha").get<double>(), r.at("f0").get<double>(),
                      r.at("n").get<double>()}});
    } catch (const nlohmann::json::exception& e) {
      throw Error(file.string() + ": run entry incomplete (" + e.what() + ")");
    }
  }
  return out;
}

double loop_error_fraction(const BoucWenParams& truth, const BoucWenParams& model,
                           const Stroke& stroke) {
  const SteadyLoop a = steady_state_loop(truth, stroke, 4000);
  const SteadyLoop b = steady_state_loop(model, stroke, 4000);
  const double rms = std::sqrt((a.force_n - b.force_n).squaredNorm() / a.force_n.size());
  return rms / a.force_n.cwiseAbs().maxCoeff();
}

Fidelity compare_with_truth(const FitRecord& fit, const std::vector<TruthRun>& truth) {
  Fidelity f;
  const CurrentModel& m = fit.summary.joint.model;
  for (const RunFit& r : fit.summary.runs) {
    const TruthRun* t = nullptr;
    for (const TruthRun& c : truth)
      if (std::abs(c.current_a - r.current_a) < 1e-6) t = &c;
    if (!t) throw Error("no truth for current " + std::to_string(r.current_a) + " A");
    RunFidelity rf;
    rf.current_a = r.current_a;
    rf.run_loop_error = loop_error_fraction(t->params, r.params.value, fit.stroke);
    const BoucWenParams joint = m.at(r.current_a);
    rf.joint_loop_error = loop_error_fraction(t->params, joint, fit.stroke);
    rf.k0_error = joint.k0 - t->params.k0;
    rf.amplitude_error =
        hysteretic_force_amplitude(joint) / hysteretic_force_amplitude(t->params) - 1.0;
    f.worst_run_loop_error = std::max(f.worst_run_loop_error, rf.run_loop_error);
    f.worst_joint_loop_error = std::max(f.worst_joint_loop_error, rf.joint_loop_error);
    f.worst_abs_k0_error = std::max(f.worst_abs_k0_error, std::abs(rf.k0_error));
    f.worst_abs_amplitude_error =
        std::max(f.worst_abs_amplitude_error, std::abs(rf.amplitude_error));
    f.runs.push_back(rf);
  }
  return f;
}

std::string Fidelity::Report() const {
  std::ostringstream o;
  char line[256];
  std::snprintf(line, sizeof line, "%7s %14s %14s %14s %14s\n", "I [A]", "run loop err%",
                "joint loop %", "k0 err N/mm", "ampl. err %");
  o << line;
  for (const RunFidelity& r : runs) {
    std::snprintf(line, sizeof line, "%7.3f %14.4f %14.4f %14.4f %14.4f\n", r.current_a,
                  100 * r.run_loop_error, 100 * r.joint_loop_error, r.k0_error,
                  100 * r.amplitude_error);
    o << line;
  }
  std::snprintf(line, sizeof line, "%7s %14.4f %14.4f %14.4f %14.4f\n", "worst",
                100 * worst_run_loop_error, 100 * worst_joint_loop_error, worst_abs_k0_error,
                100 * worst_abs_amplitude_error);
  o << line;
  return o.str();
}

}  // namespace mrid
