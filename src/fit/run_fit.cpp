// Step 1: one run's seven parameters.
#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/error.h"
#include "fit/fit.h"
#include "fit/numeric_util.h"
#include "fit/outliers.h"
#include "fit/residual.h"
#include "fit/start_values.h"

namespace mrid {

using namespace fit_internal;

namespace {

// R² below which more start points are tried: a Bouc-Wen fit in the right
// basin explains over 99 % of the force variance even on real records (the
// UTFSM sine tests: 0.983–0.998); their 2 mm fits are multi-modal and the
// first four starts left two of them at R² 0.954 (16 % error, together with
// an integrator bug on long steps since fixed).
constexpr double kGoodFitR2 = 0.99;
constexpr int kMaxStartPoints = 8;

// The seed's hand-tuned start vector (appendix), used only in thesis mode.

constexpr double kThesisPar0[7] = {2.0005, 0.0992, 30.0404, 2.3690, 5.7678, 66.5138, -31.2081};

struct Solve {
  std::vector<double> shape;
  double lin[4];
  ceres::Solver::Summary summary;
};

BoucWenParams apply_user_start(BoucWenParams p, const std::map<std::string, double>& start) {
  auto set = [&](const char* key, double& field) {
    if (auto it = start.find(key); it != start.end()) field = it->second;
  };
  set("gamma", p.gamma);
  set("beta", p.beta);
  set("A", p.A);
  set("c0", p.c0);
  set("k0", p.k0);
  set("alpha", p.alpha);
  set("f0", p.f0);
  set("n", p.n);
  return p;
}

void apply_bounds(ceres::Problem& problem, double* shape, double* lin, const ShapeCoding& coding,
                  const FitOptions& o) {
  if (coding.gauge == ShapeGauge::kSaturation) {
    // A = β + γ > 0 keeps z bounded; |r| ≤ 50 only stops runaway iterates.
    problem.SetParameterLowerBound(shape, 0, 1e-6);
    problem.SetParameterLowerBound(shape, 1, -1000.0);
    problem.SetParameterUpperBound(shape, 1, 1000.0);
  }
  const int n_index = coding.size() - 1;
  if (coding.free_n) {
    problem.SetParameterLowerBound(shape, n_index, 1.0);
    problem.SetParameterUpperBound(shape, n_index, 5.0);
  }
  const char* lin_names[4] = {"c0", "k0", "alpha", "f0"};
  if (!o.thesis) {
    // A damper dissipates: negative viscosity or hysteretic amplitude is
    // never physical, and allowing it lets k0·x and α·z cancel each other
    // where z barely saturates (seen on a 2 mm stroke: k0 = 4157, α = −11469).
    problem.SetParameterLowerBound(lin, 0, 0.0);
    problem.SetParameterLowerBound(lin, 2, 0.0);
  }
  for (int i = 0; i < 4; ++i) {
    if (auto it = o.lower.find(lin_names[i]); it != o.lower.end())
      problem.SetParameterLowerBound(lin, i, it->second);
    if (auto it = o.upper.find(lin_names[i]); it != o.upper.end())
      problem.SetParameterUpperBound(lin, i, it->second);
  }
  if (coding.gauge == ShapeGauge::kNone) {
    const char* shape_names[3] = {"gamma", "beta", "A"};
    for (int i = 0; i < 3; ++i) {
      if (auto it = o.lower.find(shape_names[i]); it != o.lower.end())
        problem.SetParameterLowerBound(shape, i, it->second);
      if (auto it = o.upper.find(shape_names[i]); it != o.upper.end())
        problem.SetParameterUpperBound(shape, i, it->second);
    }
  }
  if (coding.free_n) {
    if (auto it = o.lower.find("n"); it != o.lower.end())
      problem.SetParameterLowerBound(shape, n_index, it->second);
    if (auto it = o.upper.find("n"); it != o.upper.end())
      problem.SetParameterUpperBound(shape, n_index, it->second);
  }
}

ceres::Solver::Options solver_options(const FitOptions& o) {
  ceres::Solver::Options s;
  // Normal equations: 6–7 parameters, well scaled; QR of the 1600×7
  // Jacobian costs several times more for no accuracy that matters here.
  s.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  s.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  s.max_num_iterations = o.max_iterations;
  s.function_tolerance = 1e-12;
  s.gradient_tolerance = 1e-14;
  s.parameter_tolerance = 1e-10;
  s.num_threads = 1;  // runs are fitted in parallel instead
  s.logging_type = ceres::SILENT;
  return s;
}

Solve solve_from(const FitData& d, const ShapeCoding& coding, const BoucWenParams& start,
                 int substeps, const FitOptions& o) {
  Solve s;
  s.shape = encode_shape(coding, shape_of(start));
  s.lin[0] = start.c0;
  s.lin[1] = start.k0;
  s.lin[2] = start.alpha;
  s.lin[3] = start.f0;
  const Trajectory trajectory(d, coding, substeps);
  ceres::Problem problem;
  for (Eigen::Index b = 0; b < d.x().size(); b += kChunkSamples)
    problem.AddResidualBlock(
        new RunCost(trajectory, b, std::min<Eigen::Index>(kChunkSamples, d.x().size() - b)), nullptr,
        s.shape.data(), s.lin);
  apply_bounds(problem, s.shape.data(), s.lin, coding, o);
  // A start from the linear least-squares head fit may lie outside the
  // physical bounds (Ceres refuses infeasible starts): move it onto them.
  for (int i = 0; i < 4; ++i)
    s.lin[i] = std::clamp(s.lin[i], problem.GetParameterLowerBound(s.lin, i),
                          problem.GetParameterUpperBound(s.lin, i));
  ceres::Solve(solver_options(o), &problem, &s.summary);
  return s;
}

BoucWenParams params_of(const ShapeCoding& coding, const Solve& s) {
  const HysteresisShape sh = decode_shape(coding, s.shape.data());
  return {sh.gamma, sh.beta, sh.A, s.lin[0], s.lin[1], s.lin[2], s.lin[3], sh.n};
}

// The solver's parameter names, in the order of [shape block | c0, k0, α, f0].
std::vector<std::string> coded_names(const ShapeCoding& coding) {
  std::vector<std::string> names = coding.gauge == ShapeGauge::kSaturation
                                       ? std::vector<std::string>{"A", "r"}
                                       : std::vector<std::string>{"gamma", "beta", "A"};
  if (coding.free_n) names.push_back("n");
  for (const char* lin : {"c0", "k0", "alpha", "f0"}) names.push_back(lin);
  return names;
}

// Standard errors above |value| (for the parameters whose size matters: an
// offset f0 or an asymmetry r may well be zero) and correlations beyond ±0.99.
Identifiability identifiability(const ShapeCoding& coding, const Solve& s, const Eigen::MatrixXd& C) {
  Identifiability id;
  id.names = coded_names(coding);
  const auto p = static_cast<Eigen::Index>(id.names.size());
  Eigen::VectorXd value(p);
  for (int i = 0; i < coding.size(); ++i) value[i] = s.shape[static_cast<std::size_t>(i)];
  for (int i = 0; i < 4; ++i) value[coding.size() + i] = s.lin[i];
  const Eigen::VectorXd sd = C.diagonal().cwiseMax(0.0).cwiseSqrt();
  id.correlation = C.array() / (sd * sd.transpose()).array();
  for (Eigen::Index i = 0; i < p; ++i) {
    const std::string& name = id.names[static_cast<std::size_t>(i)];
    if (name != "r" && name != "f0" && sd[i] > kMaxRelativeStdError * std::abs(value[i]))
      id.problems.push_back(std_error_problem(name, sd[i] / std::abs(value[i])));
    for (Eigen::Index j = i + 1; j < p; ++j)
      if (std::abs(id.correlation(i, j)) > kMaxAbsCorrelation)
        id.problems.push_back(correlation_problem(name, id.names[static_cast<std::size_t>(j)], id.correlation(i, j)));
  }
  return id;
}

// Standard errors: (JᵀJ)⁻¹ as the bread of a Newey–West sandwich, then the
// delta method from the solver's coding to (γ, β, A, …).
// `r`: the residuals (model − measured) at the solution.
BoucWenParams standard_errors(const FitData& d, const ShapeCoding& coding, const Solve& s,
                              int substeps, Identifiability& id, Eigen::VectorXd& r) {
  const int ks = coding.size(), p = ks + 4;
  Eigen::MatrixXd J = run_jacobian(d, coding, s.shape.data(), s.lin, substeps, r);
  BoucWenParams se;
  se.gamma = se.beta = se.A = se.c0 = se.k0 = se.alpha = se.f0 = se.n = NAN;
  id.names = coded_names(coding);
  id.correlation = Eigen::MatrixXd::Constant(p, p, NAN);
  if (!J.allFinite() || !r.allFinite()) {
    id.problems.push_back("the Jacobian is not finite at the solution");
    return se;
  }
  const Eigen::MatrixXd bread = normal_pseudo_inverse(J);
  const Eigen::MatrixXd C = hac_covariance(bread, std::move(J), r);
  id = identifiability(coding, s, C);

  // Rows: γ, β, A, n, c0, k0, α, f0 as functions of the coded parameters.
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(8, p);
  if (coding.gauge == ShapeGauge::kSaturation) {
    const double A = s.shape[0], rr = s.shape[1];
    G(0, 0) = 0.5 * (1 + rr), G(0, 1) = 0.5 * A;
    G(1, 0) = 0.5 * (1 - rr), G(1, 1) = -0.5 * A;
    G(2, 0) = 1.0;
  } else {
    G(0, 0) = G(1, 1) = G(2, 2) = 1.0;
  }
  if (coding.free_n) G(3, ks - 1) = 1.0;
  for (int i = 0; i < 4; ++i) G(4 + i, ks + i) = 1.0;
  const Eigen::VectorXd var = (G * C * G.transpose()).diagonal();
  auto sd = [&](int i) { return std::sqrt(std::max(0.0, var[i])); };
  se = {sd(0), sd(1), sd(2), sd(4), sd(5), sd(6), sd(7), coding.free_n ? sd(3) : 0.0};
  return se;
}

std::vector<BoucWenParams> start_candidates(const FitData& d, const ConditionedRun& run,
                                            const FitOptions& o) {
  if (o.thesis) {
    BoucWenParams p{kThesisPar0[0], kThesisPar0[1], kThesisPar0[2], kThesisPar0[3],
                    kThesisPar0[4], kThesisPar0[5], kThesisPar0[6], 2.0};
    return {apply_user_start(p, o.start)};
  }
  const bool user_shape = o.start.count("gamma") || o.start.count("beta") || o.start.count("A");
  if (user_shape) {
    BoucWenParams p = apply_user_start(BoucWenParams{}, o.start);
    p = to_saturation_gauge(p);
    const StartPoint lin = linear_head_fit(d, shape_of(p), rk4_substeps(shape_of(p), d.dx_max));
    if (!o.start.count("c0")) p.c0 = lin.c0;
    if (!o.start.count("k0")) p.k0 = lin.k0;
    if (!o.start.count("alpha")) p.alpha = lin.alpha;
    if (!o.start.count("f0")) p.f0 = lin.f0;
    return {p};
  }
  const double samples_per_cycle = run.sample_rate_hz / run.stroke_frequency_hz;
  std::vector<BoucWenParams> out;
  for (const StartPoint& sp :
       grid_start_points(d, run.stroke_amplitude_mm, samples_per_cycle,
                         std::max(o.multistart, kMaxStartPoints))) {
    BoucWenParams p{sp.shape.gamma, sp.shape.beta, sp.shape.A, sp.c0, sp.k0, sp.alpha, sp.f0, 2.0};
    out.push_back(apply_user_start(p, o.start));  // user values for c0, k0, … still win
  }
  return out;
}

// Prelude long enough for z to forget its zero start: loading decays the
// deviation from saturation like exp(−2A·travel) in mrid's gauge.
int prelude_cycles_for(const BoucWenParams& start, double amplitude) {
  const HysteresisShape s = shape_of(to_saturation_gauge(start));
  const double decay_per_cycle = 2.0 * std::max(s.A, 1e-6) * 2.0 * amplitude;
  return static_cast<int>(std::clamp(std::ceil(30.0 / decay_per_cycle), 1.0, 20.0));
}

}  // namespace

RunFit fit_run(const ConditionedRun& run, const FitOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const ShapeCoding coding{o.thesis ? ShapeGauge::kNone : ShapeGauge::kSaturation, o.free_n};
  // Start values need only one prelude cycle; the real data follow from them.
  const std::vector<BoucWenParams> starts =
      start_candidates(make_fit_data(run, o.thesis, 1), run, o);
  const int prelude_cycles = prelude_cycles_for(starts.front(), run.stroke_amplitude_mm);
  const FitData d = make_fit_data(run, o.thesis, prelude_cycles);

  Solve best;
  int best_substeps = 0;
  bool have_best = false;
  const double sst = (d.f().array() - d.f().mean()).square().sum();
  for (std::size_t i = 0; i < starts.size(); ++i) {
    const BoucWenParams& start = starts[i];
    int substeps = rk4_substeps(shape_of(start), d.dx_max);
    Solve s = solve_from(d, coding, start, substeps, o);
    // With RK4 (n ≠ 2) the step count follows the shape; if the solution
    // needs finer steps than its start did, polish it once with them.
    const int needed = rk4_substeps(shape_of(params_of(coding, s)), d.dx_max);
    if (o.free_n && needed > substeps) {
      substeps = needed;
      s = solve_from(d, coding, params_of(coding, s), substeps, o);
    }
    if (!have_best || s.summary.final_cost < best.summary.final_cost) {
      best = s;
      best_substeps = substeps;
      have_best = true;
    }
    // Further start points only when this one did not give a good, converged fit.
    const double r2 = 1.0 - 2.0 * best.summary.final_cost / sst;
    if (i + 1 >= static_cast<std::size_t>(std::max(1, o.multistart)) &&
        best.summary.termination_type == ceres::CONVERGENCE && r2 > kGoodFitR2)
      break;
  }

  RunFit fit;
  fit.current_a = run.current_a;
  fit.file = run.file;
  fit.params.value = params_of(coding, best);
  Eigen::VectorXd residual;
  fit.params.std_error = standard_errors(d, coding, best, best_substeps, fit.identifiability, residual);
  fit.substeps = best_substeps;
  fit.prelude_cycles = o.thesis ? 0 : prelude_cycles;
  fit.span_first = static_cast<long>(run.span.first);
  fit.span_count = static_cast<long>(run.span.count);
  fit.span_source = to_string(run.span_source);
  fit.span_cycles = run.span.cycles;
  fit.sample_rate_hz = run.sample_rate_hz;
  fit.cutoff_hz = run.cutoff_hz;
  fit.x_offset_mm = run.x_offset_mm;
  fit.segment = run.segment;
  fit.stroke = {run.stroke_frequency_hz, run.stroke_amplitude_mm};
  fit.warnings = run.warnings;
  if (const auto w = run.pseudo_observations ? std::nullopt : outlier_warning(run_name(run),
                                     find_outliers(residual, d.f(), fit.span_first, fit.sample_rate_hz,
                                                   run.stroke_frequency_hz)))
    fit.warnings.push_back(*w);
  fit.residual_n = std::move(residual);
  const double ssr = 2.0 * best.summary.final_cost;
  const Eigen::Index n = d.f().size();
  fit.rmse_n = std::sqrt(ssr / n);
  fit.nrmse = fit.rmse_n / d.f().cwiseAbs().maxCoeff();
  fit.r2 = 1.0 - ssr / (d.f().array() - d.f().mean()).square().sum();
  fit.converged = best.summary.IsSolutionUsable() &&
                  best.summary.termination_type == ceres::CONVERGENCE;
  fit.termination = best.summary.message;
  fit.iterations = static_cast<int>(best.summary.iterations.size()) - 1;
  fit.seconds = seconds_since(t0);
  return fit;
}

}  // namespace mrid
