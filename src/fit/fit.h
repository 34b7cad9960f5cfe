// Bouc-Wen identification: per-run fits, the α(I) and k0(I) polynomials, and
// the joint current-dependent model (Options in, Summary out).
//
// Gauge. (A, α, β, γ) have a scale symmetry: z → s·z with A → s·A,
// β → β/s^(n−1), γ → γ/s^(n−1), α → α/s leaves the force unchanged, so one
// of them must be fixed before per-run values can be compared. mrid fixes the
// saturation value of z to 1, i.e. A = β + γ: then α is the hysteretic force
// amplitude in newtons, the same physical quantity for every run. Internally
// the shape is parameterised as (A, r) with γ = A(1+r)/2, β = A(1−r)/2, which
// keeps β + γ = A > 0 (a bounded z) a simple box constraint.
#pragma once
#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "model/boucwen/boucwen.h"
#include "signal/condition.h"

namespace mrid {

inline constexpr const char* kGaugeDescription =
    "z saturation fixed to 1 (A = beta + gamma): alpha is the hysteretic force amplitude in N";

struct FitOptions {
  bool free_n = false;        // fit n as well (default: n = 2, as in the seed)
  int max_iterations = 200;   // Levenberg–Marquardt iterations per solve
  int multistart = 1;         // LM solves from the best start-grid points, best kept; more
                              // (up to 8) are tried while the fit is unconverged or R² < 0.99
  bool thesis = false;        // the seed's procedure: z(0) = 0 at the span start, all seven
                              // parameters free (no gauge), the seed's start vector par0,
                              // fit to the causally filtered force
  int threads = 0;            // 0 = all cores
  // User start values and bounds by parameter name (gamma, beta, A, c0, k0,
  // alpha, f0, n), in any gauge: start values are rescaled to mrid's gauge.
  std::map<std::string, double> start, lower, upper;
};

struct ParameterSet {
  BoucWenParams value;
  BoucWenParams std_error;  // Ceres covariance with a Newey–West (HAC) correction
};

// How well the data pin a fit's parameters down, from the HAC covariance in
// the parameterisation the solver uses (A, r = (γ − β)/A, c0, k0, α, f0, n):
// (γ, β) are both functions of (A, r), so their own correlation is near ±1
// whenever A is well determined and says nothing about the data.
struct Identifiability {
  std::vector<std::string> names;
  Eigen::MatrixXd correlation;        // names.size() square; NaN when not computable
  std::vector<std::string> problems;  // "k0: standard error 140 % of the value", …
  bool poor() const { return !problems.empty(); }
};

// Thresholds of Identifiability::problems.
inline constexpr double kMaxRelativeStdError = 1.0;  // standard error > 100 % of |value|
inline constexpr double kMaxAbsCorrelation = 0.99;

// Identifiability::problems' wording: "k0: standard error 140 % of the value"
// (`relative` = standard error / |value|), "k0 and k1: correlation -0.9997".
std::string std_error_problem(const std::string& name, double relative);
std::string correlation_problem(const std::string& a, const std::string& b, double correlation);

struct RunFit {
  double current_a = 0.0;
  std::string file;
  ParameterSet params;
  double rmse_n = 0.0;        // RMS residual against the measured (unfiltered) force
  double nrmse = 0.0;         // rmse / peak |measured force|
  double r2 = 0.0;
  bool converged = false;
  std::string termination;    // Ceres's message
  int iterations = 0;
  double seconds = 0.0;
  int substeps = 0;           // RK4 substeps per sample interval used
  int prelude_cycles = 0;     // stroke cycles simulated before the span (periodic steady state)
  long span_first = 0;        // the fitted samples: 0-based first …
  long span_count = 0;        // … and how many (0 = not recorded)
  std::string span_source;    // how the span was chosen (signal/condition.h SpanSource)
  int span_cycles = 0;        // whole stroke cycles in the span (0 = explicit range)
  double sample_rate_hz = 0.0;
  double cutoff_hz = 0.0;     // low-pass cut-off used for this run
  double x_offset_mm = 0.0;   // displacement offset removed before fitting
  std::optional<int> segment; // acquisition within the file, when it holds several
  Stroke stroke;              // this run's stroke (frequency, amplitude) as measured
  Identifiability identifiability;
  std::vector<std::string> warnings;
  Eigen::VectorXd residual_n;  // model − fitted force over the span (not in fit.json)
};

// Cubic (by default) in current, ascending powers: p(I) = c[0] + c[1] I + …
struct Polynomial {
  std::vector<double> coefficients;
  double operator()(double current_a) const;
};

struct PolynomialFit {
  Polynomial poly;
  std::vector<double> residuals;  // per-run value − poly(current)
};

// Currents that differ by more than 1e-9 A (several strokes at one current
// add runs, not currents), ascending; their count bounds a polynomial's degree.
std::vector<double> distinct_currents(std::vector<double> currents);
std::size_t distinct_current_count(std::vector<double> currents);

// Weighted least squares (weights 1/σ²) of degree `degree`, lowered to
// distinct_current_count − 1 when there are fewer currents.
PolynomialFit fit_polynomial(const std::vector<double>& currents, const std::vector<double>& values,
                             const std::vector<double>& std_errors, int degree = 3);

// The current-dependent model: α(I), k0(I) polynomials; shape and c0 either
// shared (the thesis's construction: `log_A` and `c0_poly` empty) or, as mrid
// fits it, A(I) = exp(log_A(I)) and c0(I) polynomials too, with the asymmetry
// r = (γ − β)/A and n of `shape` and f0 shared.
struct CurrentModel {
  HysteresisShape shape;     // the shape at 0 A when A varies
  double c0 = 0.0, f0 = 0.0; // c0 at 0 A when it varies
  Polynomial alpha, k0;
  Polynomial log_A, c0_poly;
  bool shape_varies() const { return !log_A.coefficients.empty(); }
  HysteresisShape shape_at(double current_a) const;
  double c0_at(double current_a) const;
  BoucWenParams at(double current_a) const;
};

struct JointFit {
  CurrentModel model;
  bool converged = false;
  std::string termination;
  int iterations = 0;
  double seconds = 0.0;
  double rmse_n = 0.0;  // over all runs
};

struct FitSummary {
  std::vector<RunFit> runs;
  PolynomialFit alpha_poly, k0_poly;
  JointFit joint;
  double seconds = 0.0;
  bool all_converged() const;
  std::string BriefReport() const;  // the table printed by `mrid fit`
};

// One run (uses run.span; the record before the span, when there is one cycle
// of it, brings z to its periodic steady state).
RunFit fit_run(const ConditionedRun& run, const FitOptions& options);

// All three steps for a campaign, runs in parallel.
FitSummary fit_campaign(const std::vector<ConditionedRun>& runs, const FitOptions& options);

}  // namespace mrid
