// Per-run and joint fits of a model family through its interface.
#include "fit/family_fit.h"

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <map>
#include <optional>
#include <sstream>

#include "core/error.h"
#include "core/parallel.h"
#include "core/statistics.h"
#include "fit/bounded_solve.h"
#include "fit/brief_table.h"
#include "fit/head_prefit.h"
#include "fit/noise_level_stop.h"
#include "fit/outliers.h"
#include "fit/numeric_util.h"
#include "fit/residual.h"
#include "model/boucwen/family.h"
#include "model/family/varying.h"

namespace mrid {

using namespace fit_internal;

namespace {

// As the thesis model's fitter (run_fit.cpp): a family in the right basin
// explains over 99 % of the force variance.
constexpr double kGoodFitR2 = 0.99;

ceres::Solver::Options solver_options(int max_iterations, int threads, double function_tolerance) {
  ceres::Solver::Options s;
  s.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;  // ≤ 30 parameters
  s.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  s.max_num_iterations = max_iterations;
  // A relative cost change of 1e-10 moves the RMSE by 5e-11 of itself and the
  // parameters far inside their standard errors; the last iterations to
  // 1e-12 cost Spencer's stiff integration seconds and change nothing.
  s.function_tolerance = function_tolerance;
  s.gradient_tolerance = 1e-14;
  s.parameter_tolerance = 1e-8;
  s.num_threads = std::max(1, threads);
  s.logging_type = ceres::SILENT;
  s.max_num_line_search_step_size_iterations = 0;
  return s;
}

// The solver evaluates a trial point without its Jacobian and, once it
// accepts the step, the same point again with it. For a family whose
// Jacobian is cheap next to its force (Family::cheap_jacobian) the trial
// computes both and the second call reuses them. The parameters are compared
// bit for bit, so what is reused is what a fresh evaluation would give.
class TrialCache {
 public:
  // The residuals (simulated − measured) at `parameters`, and the Jacobian
  // (jacobian()) when `with_jacobian`; simulate(force, jacobian or nullptr)
  // runs the model only when the kept values are not these.
  template <class Simulate>
  const Eigen::VectorXd& residuals(double const* const* parameters, const std::vector<int32_t>& sizes,
                                   bool with_jacobian, bool cheap_jacobian, const Eigen::VectorXd& measured,
                                   Eigen::Index columns, Simulate&& simulate) {
    if (with_jacobian && kept(parameters, sizes)) return r_;
    const bool keep = with_jacobian || cheap_jacobian;
    r_.resize(measured.size());
    if (keep) jac_.resize(measured.size(), columns);
    simulate(r_.data(), keep ? jac_.data() : nullptr);
    r_ -= measured;
    valid_ = keep;
    values_.clear();
    if (keep)
      for (std::size_t b = 0; b < sizes.size(); ++b) values_.insert(values_.end(), parameters[b], parameters[b] + sizes[b]);
    return r_;
  }
  const Eigen::MatrixXd& jacobian() const { return jac_; }

 private:
  bool kept(double const* const* parameters, const std::vector<int32_t>& sizes) const {
    if (!valid_) return false;
    std::size_t k = 0;
    for (std::size_t b = 0; b < sizes.size(); ++b)
      for (int32_t i = 0; i < sizes[b]; ++i, ++k)
        if (values_[k] != parameters[b][i]) return false;
    return true;
  }

  Eigen::VectorXd r_;
  Eigen::MatrixXd jac_;
  std::vector<double> values_;
  bool valid_ = false;
};

using RowMajorMap = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;

// Residuals model − measured over a run's span, one block θ.
class FamilyRunCost final : public ceres::CostFunction {
 public:
  FamilyRunCost(const Family& family, const RunPath& path) : family_(family), path_(path) {
    set_num_residuals(static_cast<int>(path.force_n.size()));
    mutable_parameter_block_sizes()->push_back(family.parameter_count());
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const Eigen::Index n = path_.force_n.size();
    const int p = family_.parameter_count();
    const bool jac = jacobians && jacobians[0];
    const Eigen::VectorXd& r =
        trial_.residuals(parameters, parameter_block_sizes(), jac, family_.cheap_jacobian(), path_.force_n, p,
                         [&](double* force, double* J) { family_.simulate(parameters[0], path_.view(), force, J); });
    Eigen::Map<Eigen::VectorXd>(residuals, n) = r;
    if (!r.allFinite()) return false;
    if (jac) RowMajorMap(jacobians[0], n, p) = trial_.jacobian();
    return true;
  }

 private:
  const Family& family_;
  const RunPath& path_;
  mutable TrialCache trial_;
};

struct Solved {
  std::vector<double> theta;
  ceres::Solver::Summary summary;
  int iterations = 0;
};

// The parameter's bounds: the family's, or the user's where given.
std::pair<double, double> bounds_of(const ParameterSpec& spec, const FamilyFitOptions& o) {
  double lo = spec.lower, hi = spec.upper;
  if (auto it = o.lower.find(spec.name); it != o.lower.end()) lo = it->second;
  if (auto it = o.upper.find(spec.name); it != o.upper.end()) hi = it->second;
  return {lo, hi};
}

// Sets entry `index` of `block`'s bounds (clamping the start into them:
// Ceres refuses infeasible starts) and lists it when it has any.
void bound_entry(ceres::Problem& problem, double* block, int size, int index, std::pair<double, double> b,
                 std::vector<BoundedEntry>& bounded) {
  const auto [lo, hi] = b;
  block[index] = std::clamp(block[index], lo, hi);
  if (std::isfinite(lo)) problem.SetParameterLowerBound(block, index, lo);
  if (std::isfinite(hi)) problem.SetParameterUpperBound(block, index, hi);
  if (std::isfinite(lo) || std::isfinite(hi)) bounded.push_back({block, size, index, lo, hi});
}

// solve_holding_bounds with NoiseLevelStop: a solve it ends has converged.
// `samples`: the measured samples the cost sums (a compressed joint cost
// hands Ceres fewer residuals than that).
BoundedSolve solve_to_noise_level(ceres::Problem& problem, ceres::Solver::Options options,
                                  const std::vector<BoundedEntry>& bounded, int samples) {
  NoiseLevelStop stop(samples, problem.NumParameters());
  options.callbacks.push_back(&stop);
  BoundedSolve solved = solve_holding_bounds(problem, options, bounded);
  if (stop.stopped() && solved.summary.termination_type == ceres::USER_SUCCESS) {
    solved.summary.termination_type = ceres::CONVERGENCE;
    static_assert(NoiseLevelStop::kFraction == 0.005, "the message below quotes it");
    solved.summary.message =
        "Noise level reached: two steps each lowered the cost by under 0.005 of the residual variance "
        "(moved the parameters by under a tenth of a standard error).";
  }
  return solved;
}

Solved solve_run(const Family& family, const RunPath& path, std::vector<double> start,
                 const FamilyFitOptions& o) {
  Solved s{std::move(start), {}};
  ceres::Problem problem;
  problem.AddResidualBlock(new FamilyRunCost(family, path), nullptr, s.theta.data());
  const auto& specs = family.parameters();
  std::vector<BoundedEntry> bounded;
  for (std::size_t i = 0; i < specs.size(); ++i)
    bound_entry(problem, s.theta.data(), family.parameter_count(), static_cast<int>(i), bounds_of(specs[i], o), bounded);
  BoundedSolve solved = solve_to_noise_level(problem, solver_options(o.max_iterations, 1, o.function_tolerance), bounded,
                                             static_cast<int>(path.force_n.size()));
  s.summary = std::move(solved.summary);
  s.iterations = solved.iterations;
  return s;
}

// Correlations and standard errors from the HAC covariance, with the warnings
// the report and stderr show (thresholds as the thesis model's: fit.h).
Identifiability family_identifiability(const Family& family, const std::vector<double>& value,
                                       const Eigen::MatrixXd& C) {
  Identifiability id;
  const auto& specs = family.parameters();
  for (const auto& s : specs) id.names.push_back(s.name);
  const auto p = static_cast<Eigen::Index>(specs.size());
  const Eigen::VectorXd sd = C.diagonal().cwiseMax(0.0).cwiseSqrt();
  id.correlation = C.array() / (sd * sd.transpose()).array();
  for (Eigen::Index i = 0; i < p; ++i) {
    const auto& spec = specs[static_cast<std::size_t>(i)];
    const double v = value[static_cast<std::size_t>(i)];
    // A term at its bound (c2 = 0: the data do not need it) is switched off,
    // not poorly identified.
    const bool at_bound = v == spec.lower || v == spec.upper;
    if (spec.size_matters && !at_bound && sd[i] > kMaxRelativeStdError * std::abs(v))
      id.problems.push_back(std_error_problem(spec.name, sd[i] / std::abs(v)));
    for (Eigen::Index j = i + 1; j < p; ++j)
      if (std::abs(id.correlation(i, j)) > kMaxAbsCorrelation)
        id.problems.push_back(correlation_problem(spec.name, specs[static_cast<std::size_t>(j)].name, id.correlation(i, j)));
  }
  return id;
}

std::vector<double> user_start(const Family& family, std::vector<double> theta,
                               const std::map<std::string, double>& start) {
  for (const auto& [name, v] : start)
    if (const int i = family.index_of(name); i >= 0) theta[static_cast<std::size_t>(i)] = v;
  return theta;
}

}  // namespace

RunPath make_run_path(const ConditionedRun& run, int prelude_cycles) {
  RunPath p;
  p.dt_s = 1.0 / run.sample_rate_hz;
  const Eigen::Index first = run.span.first, count = run.span.count;
  const bool varying = has_varying_current(run);
  p.force_n = run.force_raw_n.segment(first, count);
  if (!run.has_stroke) {
    // No periodic state to settle into: the model starts at rest at the
    // record's first sample and runs through everything before the span.
    p.prelude = first;
    p.x_mm = run.x_mm.head(first + count);
    p.v_mm_s = run.v_mm_s.head(first + count);
    if (varying) p.current_a = run.current_series_a.head(first + count);
    return p;
  }
  const auto period = std::max<Eigen::Index>(
      1, static_cast<Eigen::Index>(std::lround(run.sample_rate_hz / run.stroke_frequency_hz)));
  // The prelude then the span of one channel.
  const auto assemble = [&](const Eigen::VectorXd& y) {
    Eigen::VectorXd out;
    if (first >= period) {
      const Eigen::Index len = std::min<Eigen::Index>(first, prelude_cycles * period);
      out = y.segment(first - len, len + count);
      return out;
    }
    // The span holds whole cycles: its last one ends where the span begins.
    const Eigen::Index len = std::min(period, count);
    out.resize(len * prelude_cycles + count);
    for (int c = 0; c < prelude_cycles; ++c) out.segment(c * len, len) = y.segment(first + count - len, len);
    out.tail(count) = y.segment(first, count);
    return out;
  };
  p.x_mm = assemble(run.x_mm);
  p.v_mm_s = assemble(run.v_mm_s);
  if (varying) p.current_a = assemble(run.current_series_a);
  p.prelude = p.x_mm.size() - count;
  return p;
}

bool has_varying_current(const ConditionedRun& run) { return run.current_series_a.size() > 0; }

namespace {

// The channel's noise: the median absolute difference of consecutive samples
// (switches are rare), as a standard deviation.
double current_noise_sigma(const Eigen::VectorXd& current_a) {
  const Eigen::Index n = current_a.size();
  if (n < 2) return 0.0;
  std::vector<double> steps(static_cast<std::size_t>(n - 1));
  for (Eigen::Index k = 1; k < n; ++k) steps[static_cast<std::size_t>(k - 1)] = std::abs(current_a[k] - current_a[k - 1]);
  return median(std::move(steps)) / 0.6745 / std::sqrt(2.0);
}

double bin_width_for_noise(double sigma) { return std::max(0.01, 6.0 * sigma); }

struct LevelCell {
  long count = 0;
  double sum = 0.0, sum_sq = 0.0;
  double mean() const { return sum / static_cast<double>(count); }
  double sd() const { return std::sqrt(std::max(0.0, sum_sq / static_cast<double>(count) - mean() * mean())); }
};

}  // namespace

double level_bin_width(const Eigen::VectorXd& current_a) {
  return bin_width_for_noise(current_noise_sigma(current_a));
}

std::vector<double> current_levels(const std::vector<ConditionedRun>& runs) {
  std::vector<double> levels;
  for (const auto& r : runs) {
    if (!has_varying_current(r)) {
      levels.push_back(r.current_a);
      continue;
    }
    // Bins the current dwells in for at least 0.5 % of the record: a current
    // switching between two settings visits two (its lag's transitions pass
    // through the others briefly), a slow ramp many. A setting whose noise
    // straddles a bin edge fills two neighbouring bins whose samples scatter
    // as its noise does (≤ 2σ): those are one level. Each level is the mean
    // of its samples.
    const double sigma = current_noise_sigma(r.current_series_a), width = bin_width_for_noise(sigma);
    std::map<long, LevelCell> bins;
    for (double i : r.current_series_a) {
      LevelCell& c = bins[std::lround(i / width)];
      ++c.count, c.sum += i, c.sum_sq += i * i;
    }
    const double least = 0.005 * static_cast<double>(r.current_series_a.size());
    std::optional<std::pair<long, LevelCell>> open;  // the last bin and its level so far
    for (const auto& [bin, cell] : bins) {
      if (static_cast<double>(cell.count) < least) continue;
      if (open && open->first == bin - 1) {
        LevelCell merged = open->second;
        merged.count += cell.count, merged.sum += cell.sum, merged.sum_sq += cell.sum_sq;
        if (merged.sd() <= 2.0 * sigma) {
          open = std::pair{bin, merged};
          continue;
        }
      }
      if (open) levels.push_back(open->second.mean());
      open = std::pair{bin, cell};
    }
    if (open) levels.push_back(open->second.mean());
  }
  return levels;
}

Eigen::VectorXd simulate_run_model(const FamilyModel& m, double eta, const RunPath& path, double current_a) {
  Eigen::VectorXd f(path.force_n.size());
  if (path.current_a.size())
    m.family->simulate_model(m, eta, path.view(), f.data(), nullptr);
  else
    m.family->simulate(m.at(current_a).data(), path.view(), f.data(), nullptr);
  return f;
}

FamilyFitOptions nested_options(const FamilyFitOptions& o) {
  FamilyFitOptions n = o;
  n.start.clear();
  n.lower.clear();
  n.upper.clear();
  n.degrees.clear();
  return n;
}

FamilyRunFit fit_family_run(const Family& family, const ConditionedRun& run,
                            const FamilyFitOptions& o, const FamilyRunFit* nested_fit) {
  const auto t0 = std::chrono::steady_clock::now();
  const RunPath path = make_run_path(run, o.prelude_cycles);
  const Eigen::Index n = path.force_n.size();
  std::vector<std::vector<double>> starts;
  if (o.start.size() >= static_cast<std::size_t>(family.parameter_count())) {
    starts.push_back(user_start(family, std::vector<double>(family.parameter_count(), 0.0), o.start));
  } else {
    // Start grids look at the span's first cycle only (with its prelude);
    // without a stroke, at its first second.
    const auto cycle = static_cast<Eigen::Index>(
        std::ceil(run.sample_rate_hz / (run.has_stroke ? run.stroke_frequency_hz : 1.0)));
    const SamplePath head = head_of(path.view(), std::min(n, cycle));
    if (const Family* inner = family.nested()) {
      const FamilyRunFit own = nested_fit ? FamilyRunFit{} : fit_family_run(*inner, run, nested_options(o));
      starts.push_back(user_start(family, family.embed((nested_fit ? *nested_fit : own).value), o.start));
    }
    for (auto& s : family.start_candidates(head, path.force_n.data(), run.stroke_amplitude_mm))
      starts.push_back(user_start(family, std::move(s), o.start));
  }
  if (starts.empty()) throw Error(run.file + ": no usable start values for the " + family.name() + " model");

  const double sst = (path.force_n.array() - path.force_n.mean()).square().sum();
  // The starts are taken in order until one fits well. A constant fit of a
  // varying current (only a start for the joint model) seldom does, so all
  // its starts are solved; it is made alone, so side by side on the cores.
  // A start that fails is reported only where the loop would have reached it.
  std::vector<std::optional<Solved>> side_by_side(starts.size());
  std::vector<std::exception_ptr> failed(starts.size());
  if (has_varying_current(run))
    parallel_for(starts.size(), thread_count(o.threads, starts.size()), [&](std::size_t i) {
      try {
        side_by_side[i] = solve_run(family, path, starts[i], o);
      } catch (...) {
        failed[i] = std::current_exception();
      }
    });
  Solved best;
  bool have = false;
  for (std::size_t i = 0; i < starts.size(); ++i) {
    if (failed[i]) std::rethrow_exception(failed[i]);
    Solved s = side_by_side[i] ? std::move(*side_by_side[i]) : solve_run(family, path, starts[i], o);
    if (!s.summary.IsSolutionUsable()) continue;
    if (!have || s.summary.final_cost < best.summary.final_cost) {
      best = std::move(s);
      have = true;
    }
    if (best.summary.termination_type == ceres::CONVERGENCE && 1.0 - 2.0 * best.summary.final_cost / sst > kGoodFitR2)
      break;
  }
  if (!have) throw Error(run.file + ": the " + family.name() + " fit failed from every start value");

  FamilyRunFit fit;
  fit.current_a = run.current_a;
  fit.file = run.file;
  fit.segment = run.segment;
  fit.value = best.theta;
  const int p = family.parameter_count();
  Eigen::VectorXd r(n);
  Eigen::MatrixXd J(n, p);
  family.simulate(best.theta.data(), path.view(), r.data(), J.data());
  r -= path.force_n;
  fit.std_error.assign(static_cast<std::size_t>(p), NAN);
  if (J.allFinite() && r.allFinite()) {
    const Eigen::MatrixXd bread = normal_pseudo_inverse(J);  // before J is moved from
    const Eigen::MatrixXd C = hac_covariance(bread, std::move(J), r);
    for (int i = 0; i < p; ++i) fit.std_error[static_cast<std::size_t>(i)] = std::sqrt(std::max(0.0, C(i, i)));
    fit.identifiability = family_identifiability(family, fit.value, C);
  } else {
    fit.identifiability.problems.push_back("the Jacobian is not finite at the solution");
  }
  const double ssr = 2.0 * best.summary.final_cost;
  fit.rmse_n = std::sqrt(ssr / static_cast<double>(n));
  fit.nrmse = fit.rmse_n / path.force_n.cwiseAbs().maxCoeff();
  fit.r2 = 1.0 - ssr / sst;
  fit.converged = best.summary.termination_type == ceres::CONVERGENCE;
  fit.termination = best.summary.message;
  fit.iterations = best.iterations;
  fit.prelude_cycles = o.prelude_cycles;
  fit.span_first = static_cast<long>(run.span.first);
  fit.span_count = static_cast<long>(run.span.count);
  fit.span_source = to_string(run.span_source);
  fit.span_cycles = run.span.cycles;
  fit.sample_rate_hz = run.sample_rate_hz;
  fit.cutoff_hz = run.cutoff_hz;
  fit.x_offset_mm = run.x_offset_mm;
  fit.stroke = {run.stroke_frequency_hz, run.stroke_amplitude_mm};
  fit.warnings = run.warnings;
  if (const auto w = run.pseudo_observations ? std::nullopt : outlier_warning(run_name(run), find_outliers(r, path.force_n, fit.span_first, fit.sample_rate_hz,
                                                                        run.stroke_frequency_hz)))
    fit.warnings.push_back(*w);
  fit.residual_n = std::move(r);
  fit.seconds = seconds_since(t0);
  return fit;
}

std::vector<double> currents_of(const std::vector<ConditionedRun>& runs) {
  std::vector<double> I;
  for (const auto& r : runs) I.push_back(r.current_a);
  return I;
}

std::vector<int> joint_degrees(const Family& family, const FamilyFitOptions& o,
                               const std::vector<double>& currents) {
  const int most = static_cast<int>(distinct_current_count(currents)) - 1;
  std::vector<int> d;
  for (const auto& s : family.parameters()) {
    int deg = s.current_degree;
    if (auto it = o.degrees.find(s.name); it != o.degrees.end()) deg = it->second;
    d.push_back(std::clamp(deg, 0, std::max(0, most)));
  }
  return d;
}

FamilyModel start_model(const Family& family, const std::vector<FamilyRunFit>& runs,
                        const std::vector<int>& degrees) {
  FamilyModel m;
  m.family = &family;
  std::vector<double> I;
  for (const auto& r : runs) I.push_back(r.current_a);
  for (int j = 0; j < family.parameter_count(); ++j) {
    const auto& spec = family.parameters()[static_cast<std::size_t>(j)];
    std::vector<double> v, e;
    for (const auto& r : runs) {
      const double x = r.value[static_cast<std::size_t>(j)], se = r.std_error[static_cast<std::size_t>(j)];
      v.push_back(spec.log_link ? std::log(std::max(x, 1e-300)) : x);
      e.push_back(spec.log_link ? se / std::max(x, 1e-300) : se);
    }
    m.coefficients.push_back(fit_polynomial(I, v, e, degrees[static_cast<std::size_t>(j)]).poly.coefficients);
    m.log_link.push_back(spec.log_link);
  }
  return m;
}

namespace {

// Σ residual² of a model over the runs (no Jacobian): ranks joint starts.
double model_ssr(const FamilyModel& m, double eta, const std::vector<RunPath>& paths,
                 const std::vector<double>& currents) {
  double ssr = 0.0;
  for (std::size_t i = 0; i < paths.size(); ++i)
    ssr += (simulate_run_model(m, eta, paths[i], currents[i]) - paths[i].force_n).squaredNorm();
  return std::isfinite(ssr) ? ssr : INFINITY;
}

// The nested family's joint model mapped into `family`: its parameters at
// each current embedded, and polynomials of the family's degrees through them.
FamilyModel embed_model(const Family& family, const FamilyModel& nested, const std::vector<double>& currents,
                        const std::vector<int>& degrees) {
  std::vector<FamilyRunFit> points(currents.size());
  for (std::size_t i = 0; i < currents.size(); ++i) {
    points[i].current_a = currents[i];
    points[i].value = family.embed(nested.at(currents[i]));
    points[i].std_error.assign(points[i].value.size(), 1.0);  // unweighted
  }
  return start_model(family, points, degrees);
}

// Coefficients up to `degrees` (zeros added): a start through fewer
// currents than the joint model's degrees allow.
FamilyModel pad_degrees(FamilyModel m, const std::vector<int>& degrees) {
  for (std::size_t j = 0; j < m.coefficients.size(); ++j)
    m.coefficients[j].resize(static_cast<std::size_t>(degrees[j] + 1), 0.0);
  return m;
}

std::vector<ConditionedRun> select_runs(const std::vector<ConditionedRun>& runs, bool varying) {
  std::vector<ConditionedRun> out;
  for (const auto& r : runs)
    if (has_varying_current(r) == varying) out.push_back(r);
  return out;
}

}  // namespace

FamilyModel joint_start(const Family& family, const std::vector<ConditionedRun>& runs,
                        const std::vector<FamilyRunFit>& fits, const FamilyFitOptions& o,
                        const FamilyModel* nested_joint) {
  const std::vector<double> I = currents_of(runs);
  const std::vector<int> degrees = joint_degrees(family, o, I);
  FamilyModel start = start_model(family, fits, degrees);
  if (!nested_joint || !family.nested()) return start;
  std::vector<RunPath> paths;
  for (const auto& r : runs) paths.push_back(make_run_path(r, o.prelude_cycles));
  FamilyModel embedded = embed_model(family, *nested_joint, I, degrees);
  const double inf = INFINITY;
  return model_ssr(embedded, inf, paths, I) < model_ssr(start, inf, paths, I) ? embedded : start;
}

namespace {

// One run's residuals under the joint model: θ_j = link⁻¹(Σ_k c_jk I^k) at the
// run's current, so ∂r/∂c_jk = ∂r/∂θ_j · (θ_j or 1) · I^k.
//
// Compressed (when the solve needs no per-sample residuals: no HAC
// covariance), the run's n residuals are handed to Ceres as p + 1: with
// J_θ = QR at the point where the Jacobian was last evaluated, c = [Qᵀr;
// ‖(I − QQᵀ)r‖] and ∂c/∂θ = [R; 0]. ‖c‖ = ‖r‖ at every point (Q is
// orthogonal), and at the Jacobian's point cᵀ∂c = rᵀJ and ∂cᵀ∂c = JᵀJ
// (the last row's gradient, Jᵀ(I − QQᵀ)r/‖·‖, is zero there): Levenberg-
// Marquardt sees the same costs, gradient, normal equations and column
// scales, so it takes the same steps. Ceres then works on (p + 1) rows per
// run instead of thousands (fixtures/real, 45 000 samples and 24 columns
// per fold: its dense Jacobian, JᵀJ and validity checks were a quarter of
// `--model auto`'s time).
class FamilyJointCost final : public ceres::CostFunction {
 public:
  FamilyJointCost(const FamilyModel& layout, const RunPath& path, double current_a, bool compress)
      : layout_(layout),
        path_(path),
        current_(current_a),
        compress_(compress && path.force_n.size() > 2 * (layout.family->parameter_count() + 1)) {
    const int p = layout.family->parameter_count();
    set_num_residuals(compress_ ? p + 1 : static_cast<int>(path.force_n.size()));
    for (const auto& c : layout.coefficients) mutable_parameter_block_sizes()->push_back(static_cast<int>(c.size()));
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const Family& family = *layout_.family;
    const int p = family.parameter_count();
    std::vector<double> theta(static_cast<std::size_t>(p)), dlink(static_cast<std::size_t>(p));
    for (int j = 0; j < p; ++j) {
      const int deg = static_cast<int>(layout_.coefficients[static_cast<std::size_t>(j)].size());
      double y = 0.0;
      for (int k = deg - 1; k >= 0; --k) y = y * current_ + parameters[j][k];
      theta[static_cast<std::size_t>(j)] = layout_.log_link[static_cast<std::size_t>(j)] ? std::exp(y) : y;
      dlink[static_cast<std::size_t>(j)] = layout_.log_link[static_cast<std::size_t>(j)] ? theta[static_cast<std::size_t>(j)] : 1.0;
    }
    const Eigen::Index n = path_.force_n.size();
    const bool any = jacobians != nullptr;
    const Eigen::VectorXd& r =
        trial_.residuals(parameters, parameter_block_sizes(), any, family.cheap_jacobian(), path_.force_n, p,
                         [&](double* force, double* J) { family.simulate(theta.data(), path_.view(), force, J); });
    if (!r.allFinite()) return false;
    if (any && compress_) {
      qr_.compute(trial_.jacobian());
      has_qr_ = true;
    }
    if (compress_) {
      compressed_residuals(r, p, residuals);
    } else {
      Eigen::Map<Eigen::VectorXd>(residuals, n) = r;
    }
    if (!any) return true;
    const Eigen::MatrixXd& jac = trial_.jacobian();
    Eigen::MatrixXd R;
    if (compress_) R = qr_.matrixQR().topRows(p).template triangularView<Eigen::Upper>();
    for (int j = 0; j < p; ++j) {
      if (!jacobians[j]) continue;
      const int deg = static_cast<int>(layout_.coefficients[static_cast<std::size_t>(j)].size());
      double power = dlink[static_cast<std::size_t>(j)];
      if (compress_) {
        RowMajorMap out(jacobians[j], p + 1, deg);
        out.setZero();
        for (int k = 0; k < deg; ++k, power *= current_) out.col(k).head(p) = power * R.col(j);
      } else {
        RowMajorMap out(jacobians[j], n, deg);
        for (int k = 0; k < deg; ++k, power *= current_) out.col(k) = power * jac.col(j);
      }
    }
    return true;
  }

 private:
  // [Qᵀr; ‖rest‖] with the last Jacobian's Q; before any, all of ‖r‖ in
  // the last entry (the cost is what a trial point needs).
  void compressed_residuals(const Eigen::VectorXd& r, int p, double* out) const {
    Eigen::Map<Eigen::VectorXd> c(out, p + 1);
    if (!has_qr_) {
      c.setZero();
      c[p] = r.norm();
      return;
    }
    const Eigen::VectorXd qtr = qr_.householderQ().adjoint() * r;
    c.head(p) = qtr.head(p);
    c[p] = qtr.tail(qtr.size() - p).norm();
  }

  const FamilyModel& layout_;
  const RunPath& path_;
  double current_;
  bool compress_;
  mutable TrialCache trial_;
  mutable Eigen::HouseholderQR<Eigen::MatrixXd> qr_;
  mutable bool has_qr_ = false;
};

// A run with a current channel: the same coefficient blocks, then η.
class FamilyVaryingCost final : public ceres::CostFunction {
 public:
  FamilyVaryingCost(const FamilyModel& layout, const RunPath& path, int threads)
      : layout_(layout), path_(path), threads_(threads) {
    set_num_residuals(static_cast<int>(path.force_n.size()));
    for (const auto& c : layout.coefficients) mutable_parameter_block_sizes()->push_back(static_cast<int>(c.size()));
    mutable_parameter_block_sizes()->push_back(1);
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    FamilyModel m = layout_;
    const auto p = m.coefficients.size();
    for (std::size_t j = 0; j < p; ++j)
      std::copy_n(parameters[j], m.coefficients[j].size(), m.coefficients[j].begin());
    const Eigen::Index n = path_.force_n.size();
    const int columns = m.coefficient_count() + 1;
    const bool any = jacobians != nullptr;
    SamplePath view = path_.view();
    view.threads = threads_;
    const Eigen::VectorXd& r = trial_.residuals(
        parameters, parameter_block_sizes(), any, m.family->cheap_model_jacobian(), path_.force_n, columns,
        [&](double* force, double* J) { m.family->simulate_model(m, parameters[p][0], view, force, J); });
    Eigen::Map<Eigen::VectorXd>(residuals, n) = r;
    if (!r.allFinite()) return false;
    if (!any) return true;
    int first = 0;
    for (std::size_t j = 0; j <= p; ++j) {
      const int size = j < p ? static_cast<int>(m.coefficients[j].size()) : 1;
      if (jacobians[j]) RowMajorMap(jacobians[j], n, size) = trial_.jacobian().middleCols(first, size);
      first += size;
    }
    return true;
  }

 private:
  const FamilyModel& layout_;
  const RunPath& path_;
  int threads_;
  mutable TrialCache trial_;
};

constexpr double kMinEta = 1.0, kMaxEta = 1e6;  // 1/s: a lag from 0.16 Hz to 160 kHz

// η's start: the best of a coarse scan at the start model (the lag of MR
// current drivers is tens of Hz: Spencer et al. 1997 fitted η = 190 1/s).
double scan_eta(const FamilyModel& m, const std::vector<RunPath>& paths, const std::vector<double>& currents) {
  double best = 190.0, best_ssr = INFINITY;
  for (double eta : {10.0, 30.0, 100.0, 300.0, 1000.0, 3000.0, 10000.0}) {
    const double ssr = model_ssr(m, eta, paths, currents);
    if (ssr < best_ssr) best = eta, best_ssr = ssr;
  }
  return best;
}

// The HAC covariance (as the per-run fits') of the parameter blocks at the
// solution, in their order; empty when the Jacobian is not finite there.
Eigen::MatrixXd joint_covariance(ceres::Problem& problem, std::vector<double*> blocks) {
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = blocks;
  double cost = 0.0;
  std::vector<double> residuals;
  ceres::CRSMatrix crs;
  if (!problem.Evaluate(eo, &cost, &residuals, nullptr, &crs)) return {};
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int row = 0; row < crs.num_rows; ++row)
    for (int k = crs.rows[static_cast<std::size_t>(row)]; k < crs.rows[static_cast<std::size_t>(row) + 1]; ++k)
      J(row, crs.cols[static_cast<std::size_t>(k)]) = crs.values[static_cast<std::size_t>(k)];
  const Eigen::VectorXd r = Eigen::Map<const Eigen::VectorXd>(residuals.data(), static_cast<Eigen::Index>(residuals.size()));
  if (!J.allFinite() || !r.allFinite()) return {};
  const Eigen::MatrixXd bread = normal_pseudo_inverse(J);
  return hac_covariance(bread, std::move(J), r);
}

std::string coefficient_name(const std::string& parameter, std::size_t power) {
  return parameter + "·I^" + std::to_string(power);
}

// Standard errors, correlations and the parameters at `levels` from C, the
// covariance of the coefficients (model.flat() order), then of η when it was
// fitted (one more row and column). Correlations
// within one parameter's polynomial are those of the powers of I over the
// levels visited (1, I, I², I³ are nearly collinear on 0…1 A), not a lack of
// information, so only those between different parameters are problems.
void describe_joint_uncertainty(FamilyJointFit& j, const Eigen::MatrixXd& C, const std::vector<double>& levels) {
  const Family& f = *j.model.family;
  const Eigen::Index n = j.model.coefficient_count();
  if (C.rows() != n && C.rows() != n + 1) return;
  if (C.rows() == n + 1) j.eta_std_error = std::sqrt(std::max(0.0, C(n, n)));
  const Eigen::VectorXd sd = C.diagonal().head(n).cwiseMax(0.0).cwiseSqrt();
  std::vector<int> owner;  // the parameter of each flat coefficient
  Eigen::Index k = 0;
  for (std::size_t p = 0; p < j.model.coefficients.size(); ++p) {
    j.std_errors.emplace_back();
    for (std::size_t c = 0; c < j.model.coefficients[p].size(); ++c, ++k) {
      j.std_errors.back().push_back(sd[k]);
      j.identifiability.names.push_back(coefficient_name(f.parameters()[p].name, c));
      owner.push_back(static_cast<int>(p));
    }
  }
  j.identifiability.correlation = C.topLeftCorner(n, n).array() / (sd * sd.transpose()).array();
  for (Eigen::Index a = 0; a < n; ++a)
    for (Eigen::Index b = a + 1; b < n; ++b)
      if (owner[static_cast<std::size_t>(a)] != owner[static_cast<std::size_t>(b)] &&
          std::abs(j.identifiability.correlation(a, b)) > kMaxAbsCorrelation)
        j.identifiability.problems.push_back(correlation_problem(j.identifiability.names[static_cast<std::size_t>(a)],
                                                                 j.identifiability.names[static_cast<std::size_t>(b)],
                                                                 j.identifiability.correlation(a, b)));
  // θ_p(I) = poly(I) or exp(poly(I)): its gradient in the coefficients is
  // I^c, times θ_p for a log link (the delta method).
  for (double I : levels) {
    FamilyJointFit::Level level;
    level.current_a = I;
    level.value = j.model.at(I);
    Eigen::Index first = 0;
    for (std::size_t p = 0; p < j.model.coefficients.size(); ++p) {
      const auto m = static_cast<Eigen::Index>(j.model.coefficients[p].size());
      Eigen::VectorXd g(m);
      for (Eigen::Index c = 0; c < m; ++c)
        g[c] = std::pow(I, static_cast<double>(c)) * (j.model.log_link[p] ? level.value[p] : 1.0);
      const double var = g.dot(C.block(first, first, m, m) * g);
      level.std_error.push_back(std::sqrt(std::max(0.0, var)));
      first += m;
    }
    j.levels.push_back(std::move(level));
  }
}

// What a pre-fit changes in the joint fit beyond FamilyFitOptions.
struct JointSolve {
  ceres::IterationCallback* callback = nullptr;
  bool uncertainty = true;  // the covariance, standard errors and correlations
};

FamilyJointFit fit_joint(const std::vector<ConditionedRun>& runs, const FamilyModel& start,
                         const FamilyFitOptions& o, double start_eta, const JointSolve& solve) {
  const auto t0 = std::chrono::steady_clock::now();
  const Family& family = *start.family;
  std::vector<RunPath> paths;
  paths.reserve(runs.size());
  for (const auto& r : runs) paths.push_back(make_run_path(r, o.prelude_cycles));
  const std::vector<double> I = currents_of(runs);
  const bool varying = std::any_of(runs.begin(), runs.end(), has_varying_current);
  FamilyJointFit j;
  j.model = start;
  j.eta_fixed = varying && o.current_lag_hz.has_value();
  double eta = INFINITY;
  if (j.eta_fixed)
    eta = 2.0 * M_PI * *o.current_lag_hz;
  else if (varying)
    eta = std::isfinite(start_eta) ? std::clamp(start_eta, kMinEta, kMaxEta) : scan_eta(start, paths, I);
  // Ceres evaluates the runs in parallel; cores it leaves idle go to the
  // Jacobian columns of each long varying-current run.
  const int threads = thread_count(o.threads, runs.size());
  const int inner_threads = std::max(1, thread_count(o.threads, 1024) / threads);
  ceres::Problem problem;
  std::vector<double*> blocks;
  for (auto& c : j.model.coefficients) blocks.push_back(c.data());
  std::vector<double*> with_eta = blocks;
  with_eta.push_back(&eta);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (paths[i].current_a.size())
      problem.AddResidualBlock(new FamilyVaryingCost(j.model, paths[i], inner_threads), nullptr, with_eta);
    else
      problem.AddResidualBlock(new FamilyJointCost(j.model, paths[i], I[i], o.compress_joint_residuals && !varying), nullptr, blocks);
  }
  // Shared identity-link parameters keep their physical bounds.
  std::vector<BoundedEntry> bounded;
  for (int p = 0; p < family.parameter_count(); ++p) {
    const auto& spec = family.parameters()[static_cast<std::size_t>(p)];
    auto& c = j.model.coefficients[static_cast<std::size_t>(p)];
    if (c.size() == 1 && !spec.log_link) bound_entry(problem, c.data(), 1, 0, bounds_of(spec, o), bounded);
  }
  if (varying) {
    if (j.eta_fixed) {
      problem.SetParameterBlockConstant(&eta);
    } else {
      bound_entry(problem, &eta, 1, 0, {kMinEta, kMaxEta}, bounded);
    }
  }
  ceres::Solver::Options so = solver_options(o.max_iterations, threads, o.function_tolerance);
  if (solve.callback) so.callbacks.push_back(solve.callback);
  std::size_t total = 0;
  for (const auto& p : paths) total += static_cast<std::size_t>(p.force_n.size());
  j.solver_residuals = problem.NumResiduals();
  BoundedSolve solved = solve_to_noise_level(problem, so, bounded, static_cast<int>(total));
  const ceres::Solver::Summary& summary = solved.summary;
  j.converged = summary.IsSolutionUsable() && summary.termination_type == ceres::CONVERGENCE;
  j.termination = summary.message;
  j.iterations = solved.iterations;
  j.eta_per_s = eta;
  if (varying && solve.uncertainty) {
    // η held fixed has no variance: its column is left out of the covariance.
    // Each level once, ascending, however many runs visit it.
    // HAC needs every sample's residual: no run may have been compressed.
    if (j.solver_residuals != static_cast<long>(total))
      throw Error("internal: the joint covariance needs per-sample residuals, the solver has " +
                  std::to_string(j.solver_residuals) + " for " + std::to_string(total) + " samples");
    describe_joint_uncertainty(j, joint_covariance(problem, j.eta_fixed ? blocks : with_eta),
                               distinct_currents(current_levels(runs)));
  }
  j.rmse_n = std::sqrt(2.0 * summary.final_cost / static_cast<double>(total));
  j.seconds = seconds_since(t0);
  return j;
}

}  // namespace

FamilyJointFit fit_family_joint(const std::vector<ConditionedRun>& runs, const FamilyModel& start,
                                const FamilyFitOptions& o, double start_eta) {
  return fit_joint(runs, start, o, start_eta, {});
}

namespace {

FamilyVaryingRun describe_varying_run(const ConditionedRun& run, const FamilyJointFit& joint, int prelude_cycles) {
  FamilyVaryingRun v;
  v.file = run.file;
  v.segment = run.segment;
  v.current_min_a = run.current_series_a.minCoeff();
  v.current_max_a = run.current_series_a.maxCoeff();
  v.current_a = run.current_series_a.mean();
  v.has_stroke = run.has_stroke;
  if (run.has_stroke) v.stroke = {run.stroke_frequency_hz, run.stroke_amplitude_mm};
  v.span_first = static_cast<long>(run.span.first);
  v.span_count = static_cast<long>(run.span.count);
  v.span_source = to_string(run.span_source);
  v.sample_rate_hz = run.sample_rate_hz;
  v.cutoff_hz = run.cutoff_hz;
  v.x_offset_mm = run.x_offset_mm;
  const RunPath path = make_run_path(run, prelude_cycles);
  const Eigen::VectorXd r = simulate_run_model(joint.model, joint.eta_per_s, path, run.current_a) - path.force_n;
  const double ssr = r.squaredNorm(), sst = (path.force_n.array() - path.force_n.mean()).square().sum();
  v.rmse_n = std::sqrt(ssr / static_cast<double>(r.size()));
  v.nrmse = v.rmse_n / path.force_n.cwiseAbs().maxCoeff();
  v.r2 = 1.0 - ssr / sst;
  v.warnings = run.warnings;
  return v;
}

}  // namespace

FamilyFitSummary fit_family_campaign(const Family& family, const std::vector<ConditionedRun>& runs,
                                     const FamilyFitOptions& o, const FamilyFitSummary* nested) {
  if (runs.empty()) throw Error("fit_family_campaign: the campaign has no runs");
  const auto t0 = std::chrono::steady_clock::now();
  std::optional<FamilyFitSummary> own_nested;
  if (family.nested() && !nested) nested = &own_nested.emplace(fit_family_campaign(*family.nested(), runs, nested_options(o)));
  FamilyFitSummary s;
  s.family = &family;
  // Constant-current runs are fitted one by one; runs with a current channel
  // only by the joint model (a constant fit of a switching current means
  // nothing), which needs no per-run stage.
  const std::vector<ConditionedRun> constant = select_runs(runs, false);
  s.runs.resize(constant.size());
  parallel_for(constant.size(), thread_count(o.threads, constant.size()), [&](std::size_t i) {
    s.runs[i] = fit_family_run(family, constant[i], o, nested ? &nested->runs[i] : nullptr);
  });
  s.joint = fit_family_joint_stage(family, runs, s.runs, o, nested ? &nested->joint.model : nullptr,
                                   nested ? nested->joint.eta_per_s : INFINITY);
  for (const auto& r : runs)
    if (has_varying_current(r)) s.varying.push_back(describe_varying_run(r, s.joint, o.prelude_cycles));
  s.seconds = seconds_since(t0);
  return s;
}

namespace {

// The family's own start candidates for a varying current (Spencer: its
// equation error, on the first 3 s of the longest varying run, the current
// lagged by the nested model's η), ranked with `start` by the simulated
// residual there: the nested model's joint fit can sit far from
// the family's basin (a sharp z transition the thesis model cannot follow).
FamilyModel best_varying_start(const std::vector<ConditionedRun>& runs, const FamilyModel& start,
                               const FamilyFitOptions& o, double eta) {
  std::size_t longest = 0;
  for (std::size_t i = 0; i < runs.size(); ++i)
    if (has_varying_current(runs[i]) &&
        (!has_varying_current(runs[longest]) || runs[i].span.count > runs[longest].span.count))
      longest = i;
  const RunPath p = make_run_path(runs[longest], o.prelude_cycles);
  const LaggedCurrent coil = lag_current(p.current_a.data(), p.current_a.size(), p.dt_s, eta);
  SamplePath head = head_of(p.view(), static_cast<Eigen::Index>(3.0 * runs[longest].sample_rate_hz));
  head.current_a = coil.u.data();
  // Ranked on that head too (the simulations dominate the cost otherwise).
  const auto head_ssr = [&](const FamilyModel& m) {
    SamplePath view = head;
    view.current_a = p.current_a.data();
    Eigen::VectorXd f(view.outputs());
    m.family->simulate_model(m, eta, view, f.data(), nullptr);
    const double ssr = (f - p.force_n.head(view.outputs())).squaredNorm();
    return std::isfinite(ssr) ? ssr : INFINITY;
  };
  head.threads = o.threads;
  std::vector<FamilyModel> candidates = {start};
  for (FamilyModel& m :
       start.family->model_start_candidates(start, head, p.force_n.data(), runs[longest].stroke_amplitude_mm))
    candidates.push_back(std::move(m));
  std::vector<double> ssr(candidates.size());
  parallel_for(candidates.size(), thread_count(o.threads, candidates.size()),
               [&](std::size_t i) { ssr[i] = head_ssr(candidates[i]); });
  // The first of the smallest: the start unless a candidate does better.
  const std::size_t best = static_cast<std::size_t>(std::min_element(ssr.begin(), ssr.end()) - ssr.begin());
  return candidates[best];
}

// The joint fit's start on a long varying-current record can be rough
// (Spencer on 12.3 s of white noise: a cost 80 times the optimum's), and
// most iterations then go to closing that gap, each a simulation of the whole
// record. They are made on the varying runs' first seconds instead (constant
// runs stay whole), to a looser tolerance, and the whole record takes the
// last few from there (23 iterations → 24 on 3 s and 4 on 12.3 s). A head
// fit that is not closing a gap is abandoned (ClosingAGap), and one whose
// model fits the whole record worse than the start (a head that misses
// current levels the record visits) is not used: the record is then fitted
// from the start, as without a head.
constexpr double kHeadSeconds = 3.0, kHeadFunctionTolerance = 1e-6;

struct JointStart {
  FamilyModel model;
  double eta;
  int head_iterations = 0;  // spent on the head, reported with the joint fit's
  double head_seconds = 0.0;
};

JointStart fitted_on_heads(const std::vector<ConditionedRun>& runs, JointStart start, const FamilyFitOptions& o) {
  std::vector<ConditionedRun> heads = runs;
  bool shortened = false;
  for (ConditionedRun& r : heads) {
    const auto head = static_cast<Eigen::Index>(kHeadSeconds * r.sample_rate_hz);
    if (!has_varying_current(r) || r.span.count < 2 * head) continue;
    r.span.count = head;
    shortened = true;
  }
  if (!shortened) return start;
  FamilyFitOptions ho = o;
  ho.function_tolerance = std::max(o.function_tolerance, kHeadFunctionTolerance);
  ClosingAGap progress;
  const FamilyJointFit fit = fit_joint(heads, start.model, ho, start.eta, {&progress, false});
  start.head_iterations = fit.iterations;
  start.head_seconds = fit.seconds;
  if (progress.abandoned() || !std::isfinite(fit.rmse_n)) return start;
  std::vector<RunPath> paths;
  for (const auto& r : runs) paths.push_back(make_run_path(r, o.prelude_cycles));
  const std::vector<double> I = currents_of(runs);
  const double start_eta = o.current_lag_hz ? 2.0 * M_PI * *o.current_lag_hz : start.eta;
  double ssr[2];
  parallel_for(2, thread_count(o.threads, 2), [&](std::size_t k) {
    ssr[k] = k == 0 ? model_ssr(start.model, start_eta, paths, I) : model_ssr(fit.model, fit.eta_per_s, paths, I);
  });
  if (!(ssr[1] < ssr[0])) return start;
  start.model = fit.model;
  start.eta = fit.eta_per_s;
  return start;
}

}  // namespace

FamilyJointFit fit_family_joint_stage(const Family& family, const std::vector<ConditionedRun>& runs,
                                      const std::vector<FamilyRunFit>& fits, const FamilyFitOptions& o,
                                      const FamilyModel* nested_joint, double nested_eta) {
  const std::vector<ConditionedRun> constant = select_runs(runs, false);
  if (constant.size() == runs.size()) {
    const FamilyModel start = joint_start(family, runs, fits, o, nested_joint);
    if (runs.size() != 1) return fit_family_joint(runs, start, o);
    FamilyJointFit joint;
    joint.model = start;
    joint.converged = fits[0].converged;
    joint.termination = "one run: the joint model is that run's fit";
    joint.rmse_n = fits[0].rmse_n;
    return joint;
  }
  // Runs with a current channel: the degrees follow the levels the current
  // visits. The start is the nested family's joint model when there is one;
  // otherwise polynomials through constant fits of every run (a varying run
  // at its mean current: a rough start the joint fit moves from).
  const std::vector<double> levels = current_levels(runs);
  const std::vector<int> degrees = joint_degrees(family, o, levels);
  if (nested_joint && family.nested()) {
    const FamilyModel embedded = embed_model(family, *nested_joint, levels, degrees);
    const JointStart start = fitted_on_heads(runs, {best_varying_start(runs, embedded, o, nested_eta), nested_eta}, o);
    FamilyJointFit joint = fit_family_joint(runs, start.model, o, start.eta);
    joint.iterations += start.head_iterations;
    joint.seconds += start.head_seconds;
    return joint;
  }
  std::vector<FamilyRunFit> start_fits = fits;
  const std::vector<ConditionedRun> varying = select_runs(runs, true);
  for (const auto& r : varying) start_fits.push_back(fit_family_run(family, r, o));
  std::vector<ConditionedRun> ordered = constant;
  ordered.insert(ordered.end(), varying.begin(), varying.end());
  std::vector<int> start_degrees = joint_degrees(family, o, currents_of(ordered));
  return fit_family_joint(runs, pad_degrees(start_model(family, start_fits, start_degrees), degrees), o);
}

FamilyModel boucwen_family_model(const CurrentModel& m) {
  if (m.shape.n != 2.0) throw Error("the boucwen family has n = 2; this model has n = " + std::to_string(m.shape.n));
  FamilyModel f;
  f.family = &boucwen_family();
  double zs = 1.0;  // z's saturation value in the model's own gauge
  std::vector<double> log_a;
  HysteresisShape shape = m.shape;
  if (m.shape_varies()) {
    log_a = m.log_A.coefficients;
  } else {
    zs = z_saturation(shape);
    log_a = {std::log(shape.A / zs)};
    shape = {shape.gamma * zs, shape.beta * zs, shape.A / zs, shape.n};  // n = 2: β, γ scale by z_sat
  }
  std::vector<double> alpha = m.alpha.coefficients;
  for (double& c : alpha) c *= zs;
  f.coefficients = {log_a, {(shape.gamma - shape.beta) / shape.A},
                    m.c0_poly.coefficients.empty() ? std::vector<double>{m.c0} : m.c0_poly.coefficients,
                    m.k0.coefficients, alpha, {m.f0}};
  f.log_link = {true, false, false, false, false, false};
  return f;
}

FamilyFitSummary as_family_summary(const FitSummary& fit) {
  FamilyFitSummary s;
  s.family = &boucwen_family();
  for (const RunFit& r : fit.runs) {
    FamilyRunFit f;
    f.current_a = r.current_a;
    f.file = r.file;
    f.segment = r.segment;
    const BoucWenParams& p = r.params.value;
    const BoucWenParams& e = r.params.std_error;
    f.value = {p.A, (p.gamma - p.beta) / p.A, p.c0, p.k0, p.alpha, p.f0};
    f.std_error = {e.A, NAN, e.c0, e.k0, e.alpha, e.f0};
    f.rmse_n = r.rmse_n;
    f.nrmse = r.nrmse;
    f.r2 = r.r2;
    f.converged = r.converged;
    f.termination = r.termination;
    f.iterations = r.iterations;
    f.seconds = r.seconds;
    f.prelude_cycles = r.prelude_cycles;
    f.span_first = r.span_first;
    f.span_count = r.span_count;
    f.span_source = r.span_source;
    f.span_cycles = r.span_cycles;
    f.sample_rate_hz = r.sample_rate_hz;
    f.cutoff_hz = r.cutoff_hz;
    f.x_offset_mm = r.x_offset_mm;
    f.stroke = r.stroke;
    f.identifiability = r.identifiability;
    f.warnings = r.warnings;
    s.runs.push_back(std::move(f));
  }
  s.joint.model = boucwen_family_model(fit.joint.model);
  s.joint.converged = fit.joint.converged;
  s.joint.termination = fit.joint.termination;
  s.joint.iterations = fit.joint.iterations;
  s.joint.seconds = fit.joint.seconds;
  s.joint.rmse_n = fit.joint.rmse_n;
  s.seconds = fit.seconds;
  return s;
}

bool FamilyFitSummary::all_converged() const {
  for (const auto& r : runs)
    if (!r.converged) return false;
  return joint.converged;
}

std::string FamilyFitSummary::BriefReport() const {
  std::ostringstream o;
  char cell[320];
  o << "model " << family->name() << ": " << family->summary() << "\n";
  const int width = std::min(brief_name_width(runs, 14), 200);
  std::snprintf(cell, sizeof cell, "%7s %-*s", "I [A]", width, "file");
  o << cell;
  for (const auto& p : family->parameters()) {
    std::snprintf(cell, sizeof cell, " %10s", p.name.c_str());
    o << cell;
  }
  o << "  rmse N  nrmse%       R2   it  ok\n";
  for (const auto& r : runs) {
    const std::string name = brief_run_name(r.file, r.segment);
    std::snprintf(cell, sizeof cell, "%7.3f %-*s", r.current_a, width, name.c_str());
    o << cell;
    for (double v : r.value) {
      std::snprintf(cell, sizeof cell, " %10.5g", v);
      o << cell;
    }
    std::snprintf(cell, sizeof cell, " %7.3f %7.3f %8.5f %4d %3s\n", r.rmse_n, 100 * r.nrmse, r.r2,
                  r.iterations, r.converged ? "yes" : "NO");
    o << cell;
  }
  for (const auto& v : varying) {
    std::string name = v.file.substr(v.file.find_last_of('/') + 1);
    if (v.segment) name.append(1, '#').append(std::to_string(*v.segment));
    char line[512];
    std::snprintf(line, sizeof line, "%s: current %.3g … %.3g A, joint model only: rmse %.3f N, R2 %.5f\n",
                  name.c_str(), v.current_min_a, v.current_max_a, v.rmse_n, v.r2);
    o << line;
  }
  std::snprintf(cell, sizeof cell, "joint model: rmse %.3f N (%s, %d iterations)\n", joint.rmse_n,
                joint.converged ? "converged" : "NOT converged", joint.iterations);
  o << cell;
  if (std::isfinite(joint.eta_per_s)) {
    char line[128];
    std::snprintf(line, sizeof line, "  current lag: eta %.4g 1/s (corner %.4g Hz) %s\n", joint.eta_per_s,
                  joint.eta_per_s / (2 * M_PI), joint.eta_fixed ? "fixed" : "fitted");
    o << line;
  }
  for (int j = 0; j < family->parameter_count(); ++j) {
    const auto& spec = family->parameters()[static_cast<std::size_t>(j)];
    o << "  " << (spec.log_link ? "ln " : "") << spec.name << "(I) =";
    const auto& c = joint.model.coefficients[static_cast<std::size_t>(j)];
    for (std::size_t k = 0; k < c.size(); ++k) {
      std::snprintf(cell, sizeof cell, " %+.5g I^%zu", c[k], k);
      o << cell;
    }
    o << "\n";
  }
  std::snprintf(cell, sizeof cell, "total %.1f ms\n", 1e3 * seconds);
  o << cell;
  return o.str();
}

}  // namespace mrid
