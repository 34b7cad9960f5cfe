// Steps 1–3 for a whole campaign: per-run fits in parallel, polynomials, and
// the joint current-dependent model.
#include <ceres/ceres.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <memory>
#include <sstream>

#include "core/error.h"
#include "core/parallel.h"
#include "fit/brief_table.h"
#include "fit/fit.h"
#include "fit/numeric_util.h"
#include "fit/residual.h"

namespace mrid {

using namespace fit_internal;

namespace {

double weighted_mean(const std::vector<RunFit>& runs, double BoucWenParams::*field) {
  double sw = 0, s = 0;
  for (const RunFit& r : runs) {
    const double se = r.params.std_error.*field;
    const double w = (std::isfinite(se) && se > 0) ? 1.0 / (se * se) : 1.0;
    sw += w;
    s += w * (r.params.value.*field);
  }
  return s / sw;
}

// Thesis mode keeps the seed's construction: polynomials through the per-run
// values, every other parameter constant (the runs' median), no joint refit.
JointFit thesis_model(const FitSummary& s) {
  JointFit j;
  auto med = [&](double BoucWenParams::*f) {
    std::vector<double> v;
    for (const RunFit& r : s.runs) v.push_back(r.params.value.*f);
    return median(v);
  };
  j.model.shape = {med(&BoucWenParams::gamma), med(&BoucWenParams::beta),
                   med(&BoucWenParams::A), 2.0};
  j.model.c0 = med(&BoucWenParams::c0);
  j.model.f0 = med(&BoucWenParams::f0);
  j.model.alpha = s.alpha_poly.poly;
  j.model.k0 = s.k0_poly.poly;
  j.converged = true;
  j.termination = "thesis mode: no joint fit (per-run medians and polynomials)";
  j.rmse_n = NAN;
  return j;
}

// One run: the joint problem is the run's own fit (constant polynomials).
JointFit single_run_model(const RunFit& r) {
  JointFit j;
  const BoucWenParams& p = r.params.value;
  j.model.shape = shape_of(p);
  j.model.c0 = p.c0;
  j.model.f0 = p.f0;
  j.model.alpha.coefficients = {p.alpha, 0.0, 0.0, 0.0};
  j.model.k0.coefficients = {p.k0, 0.0, 0.0, 0.0};
  j.converged = r.converged;
  j.termination = "one run: the joint model is that run's fit";
  j.rmse_n = r.rmse_n;
  return j;
}

std::vector<double> currents_of(const std::vector<RunFit>& runs) {
  std::vector<double> I;
  for (const RunFit& r : runs) I.push_back(r.current_a);
  return I;
}

// Start coefficients of a per-run parameter's polynomial (weights 1/σ²).
std::vector<double> start_polynomial(const FitSummary& s, int degree,
                                     double (*value)(const RunFit&), double (*error)(const RunFit&)) {
  std::vector<double> I, v, e;
  for (const RunFit& r : s.runs) {
    I.push_back(r.current_a);
    v.push_back(value(r));
    e.push_back(error(r));
  }
  return fit_polynomial(I, v, e, degree).poly.coefficients;
}

JointFit joint_fit(const std::vector<ConditionedRun>& runs, const FitSummary& s,
                   const FitOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const ShapeCoding coding{ShapeGauge::kSaturation, o.free_n};
  std::vector<double> rs, ns;
  for (const RunFit& r : s.runs) {
    rs.push_back((r.params.value.gamma - r.params.value.beta) / r.params.value.A);
    ns.push_back(r.params.value.n);
  }
  // [r(, n)]: the shape block without A, which varies with current.
  std::vector<double> shared_shape{median(rs)};
  if (coding.free_n) shared_shape.push_back(median(ns));
  double f0 = weighted_mean(s.runs, &BoucWenParams::f0);
  // With fewer distinct currents than cubic coefficients the higher ones are
  // not identifiable: fit only as many as there are (reported padded with zeros).
  const std::size_t full = s.alpha_poly.poly.coefficients.size();
  const int degree = static_cast<int>(std::min(full, distinct_current_count(currents_of(s.runs)))) - 1;
  const auto head = [&](std::vector<double> c) {
    c.resize(static_cast<std::size_t>(degree + 1));
    return c;
  };
  std::vector<double> a_poly = head(s.alpha_poly.poly.coefficients);
  std::vector<double> k_poly = head(s.k0_poly.poly.coefficients);
  std::vector<double> log_a = head(start_polynomial(
      s, degree, [](const RunFit& r) { return std::log(r.params.value.A); },
      [](const RunFit& r) { return r.params.std_error.A / r.params.value.A; }));
  std::vector<double> c0_poly = head(start_polynomial(
      s, degree, [](const RunFit& r) { return r.params.value.c0; },
      [](const RunFit& r) { return r.params.std_error.c0; }));

  std::vector<FitData> data;
  int substeps = 1;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    data.push_back(make_fit_data(runs[i], false, std::max(1, s.runs[i].prelude_cycles)));
    substeps = std::max(substeps, s.runs[i].substeps);
  }
  std::vector<std::unique_ptr<Trajectory>> trajectories;
  for (const FitData& d : data) trajectories.push_back(std::make_unique<Trajectory>(d, coding, substeps));
  ceres::Problem problem;
  for (const auto& t : trajectories) {
    const Eigen::Index n = t->data().count;
    for (Eigen::Index b = 0; b < n; b += kChunkSamples)
      problem.AddResidualBlock(
          new JointRunCost(*t, b, std::min<Eigen::Index>(kChunkSamples, n - b), degree), nullptr,
          shared_shape.data(), log_a.data(), c0_poly.data(), &f0, a_poly.data(), k_poly.data());
  }
  // As in the per-run fits (|r| ≤ 1000 only stops runaway iterates; 1 ≤ n ≤ 5).
  problem.SetParameterLowerBound(shared_shape.data(), 0, -1000.0);
  problem.SetParameterUpperBound(shared_shape.data(), 0, 1000.0);
  if (coding.free_n) {
    problem.SetParameterLowerBound(shared_shape.data(), 1, 1.0);
    problem.SetParameterUpperBound(shared_shape.data(), 1, 5.0);
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;  // ≤ 18 parameters, ~20 000 residuals
  so.max_num_iterations = o.max_iterations;
  so.function_tolerance = 1e-12;
  so.gradient_tolerance = 1e-14;
  so.parameter_tolerance = 1e-10;
  so.num_threads = thread_count(o.threads, runs.size());
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);

  JointFit j;
  const auto padded = [&](std::vector<double> c) {
    c.resize(full, 0.0);
    return c;
  };
  j.model.log_A.coefficients = padded(log_a);
  j.model.c0_poly.coefficients = padded(c0_poly);
  const double A0 = std::exp(log_a[0]), r = shared_shape[0];
  j.model.shape = saturation_shape(A0, r, coding.free_n ? shared_shape[1] : 2.0);
  j.model.c0 = c0_poly[0];
  j.model.f0 = f0;
  j.model.alpha.coefficients = padded(a_poly);
  j.model.k0.coefficients = padded(k_poly);
  j.converged = summary.IsSolutionUsable() && summary.termination_type == ceres::CONVERGENCE;
  j.termination = summary.message;
  j.iterations = static_cast<int>(summary.iterations.size()) - 1;
  std::size_t total = 0;
  for (const FitData& d : data) total += d.f().size();
  j.rmse_n = std::sqrt(2.0 * summary.final_cost / static_cast<double>(total));
  j.seconds = seconds_since(t0);
  return j;
}

}  // namespace

FitSummary fit_campaign(const std::vector<ConditionedRun>& runs, const FitOptions& o) {
  if (runs.empty()) throw Error("fit_campaign: the campaign has no runs");
  const auto t0 = std::chrono::steady_clock::now();
  FitSummary s;
  s.runs.resize(runs.size());
  parallel_for(runs.size(), thread_count(o.threads, runs.size()),
               [&](std::size_t i) { s.runs[i] = fit_run(runs[i], o); });

  std::vector<double> I, alpha, alpha_se, k0, k0_se;
  for (const RunFit& r : s.runs) {
    I.push_back(r.current_a);
    alpha.push_back(r.params.value.alpha);
    alpha_se.push_back(r.params.std_error.alpha);
    k0.push_back(r.params.value.k0);
    k0_se.push_back(r.params.std_error.k0);
  }
  s.alpha_poly = fit_polynomial(I, alpha, alpha_se);
  s.k0_poly = fit_polynomial(I, k0, k0_se);
  if (o.thesis)
    s.joint = thesis_model(s);
  else if (runs.size() == 1)
    s.joint = single_run_model(s.runs.front());
  else
    s.joint = joint_fit(runs, s, o);
  s.seconds = seconds_since(t0);
  return s;
}

bool FitSummary::all_converged() const {
  for (const RunFit& r : runs)
    if (!r.converged) return false;
  return joint.converged;
}

std::string FitSummary::BriefReport() const {
  std::ostringstream o;
  char line[512];
  const int width = brief_name_width(runs, 14);
  std::snprintf(line, sizeof line, "%7s %-*s %9s %9s %9s %7s %8s %9s %9s %7s %7s %8s %4s %4s\n",
                "I [A]", width, "file", "gamma", "beta", "A", "c0", "k0", "alpha", "f0", "rmse N",
                "nrmse%", "R2", "it", "ok");
  o << line;
  for (const RunFit& r : runs) {
    const BoucWenParams& p = r.params.value;
    const std::string name = brief_run_name(r.file, r.segment);
    std::snprintf(line, sizeof line,
                  "%7.3f %-*s %9.4f %9.4f %9.4f %7.4f %8.4f %9.3f %9.3f %7.3f %7.3f %8.5f %4d %4s\n",
                  r.current_a, width, name.c_str(), p.gamma,
                  p.beta, p.A, p.c0, p.k0, p.alpha, p.f0, r.rmse_n, 100 * r.nrmse, r.r2,
                  r.iterations, r.converged ? "yes" : "NO");
    o << line;
  }
  const CurrentModel& m = joint.model;
  std::snprintf(line, sizeof line,
                "joint model (shape, c0 at 0 A): gamma %.5g  beta %.5g  A %.5g  n %.3g  c0 %.5g  f0 %.5g  rmse %.3f N  "
                "(%s, %d iterations)\n",
                m.shape.gamma, m.shape.beta, m.shape.A, m.shape.n, m.c0, m.f0, joint.rmse_n,
                joint.converged ? "converged" : "NOT converged", joint.iterations);
  o << line;
  auto poly = [&](const char* name, const Polynomial& p) {
    o << "  " << name << "(I) =";
    for (std::size_t j = 0; j < p.coefficients.size(); ++j) {
      std::snprintf(line, sizeof line, " %+.5g I^%zu", p.coefficients[j], j);
      o << line;
    }
    o << "\n";
  };
  poly("alpha", m.alpha);
  poly("k0", m.k0);
  if (m.shape_varies()) {
    poly("ln A", m.log_A);
    poly("c0", m.c0_poly);
  }
  std::snprintf(line, sizeof line, "total %.1f ms\n", 1e3 * seconds);
  o << line;
  return o.str();
}

}  // namespace mrid
