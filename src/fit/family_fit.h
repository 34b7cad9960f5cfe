// Fits of any registered model family (model/family/family.h): per-run
// constant-current fits, start polynomials through their values, and the
// joint current-dependent model (FamilyFitOptions in, FamilyFitSummary out).
// The thesis model keeps its own fitter (fit.h); this one serves every family
// through the interface, the thesis model included (model choice compares them).
#pragma once
#include <Eigen/Core>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "fit/fit.h"
#include "model/family/family.h"
#include "signal/condition.h"

namespace mrid {

struct FamilyFitOptions {
  int max_iterations = 200;
  int threads = 0;  // 0 = all cores
  // Polynomial degree in the current per parameter (joint model); unset = the
  // family's default (ParameterSpec::current_degree).
  std::map<std::string, int> degrees;
  // Start values and bounds by parameter name (the family's parameters).
  std::map<std::string, double> start, lower, upper;
  int prelude_cycles = 5;  // stroke cycles simulated before the span
  // The solver stops when an iteration lowers the cost by less than this
  // fraction (see solver_options in family_fit.cpp).
  double function_tolerance = 1e-10;
  // Runs with a current channel: the coil's lag behind the driver as a corner
  // frequency η/2π ([model] current_lag_hz); unset = fitted.
  std::optional<double> current_lag_hz;
  // Joint fits of constant-current runs hand Ceres each run's residuals
  // compressed to p + 1 by a QR of its Jacobian (FamilyJointCost in
  // family_fit.cpp: the same steps, far less linear algebra). Off: the
  // per-sample residuals, as the tests compare.
  bool compress_joint_residuals = true;
};

// A run's path as the family fits see it: prelude then span (displacement
// and velocity), the force over the span.
struct RunPath {
  Eigen::VectorXd x_mm, v_mm_s;  // prelude + span
  Eigen::Index prelude = 0;
  double dt_s = 0.0;
  Eigen::VectorXd force_n;       // measured (unfiltered) force over the span
  Eigen::VectorXd current_a;     // the driver's current, prelude + span, when it varies
  SamplePath view() const {
    SamplePath p{x_mm.data(), v_mm_s.data(), x_mm.size(), prelude, dt_s};
    if (current_a.size()) p.current_a = current_a.data();
    return p;
  }
};

// The record before the span (up to `prelude_cycles` stroke periods), or the
// span's last cycle repeated when the record has no cycle before it. A
// record without a stroke is simulated from its first sample (at rest there).
RunPath make_run_path(const ConditionedRun& run, int prelude_cycles);

struct FamilyRunFit {
  double current_a = 0.0;
  std::string file;
  std::optional<int> segment;
  std::vector<double> value, std_error;  // in the family's parameter order
  double rmse_n = 0.0, nrmse = 0.0, r2 = 0.0;
  bool converged = false;
  std::string termination;
  int iterations = 0;
  double seconds = 0.0;
  int prelude_cycles = 0;
  long span_first = 0, span_count = 0;
  std::string span_source;
  int span_cycles = 0;
  double sample_rate_hz = 0.0, cutoff_hz = 0.0, x_offset_mm = 0.0;
  Stroke stroke;
  Identifiability identifiability;
  std::vector<std::string> warnings;
  Eigen::VectorXd residual_n;  // model − fitted force over the span (not in fit.json)
};

// A run with a varying current (a current channel): fitted by the joint
// model only, as one residual block; what fit.json says about it.
struct FamilyVaryingRun {
  std::string file;
  std::optional<int> segment;
  double current_min_a = 0.0, current_max_a = 0.0;  // the driver's
  double current_a = 0.0;                           // its mean (the run's label)
  bool has_stroke = false;
  Stroke stroke;  // zero without a stroke
  long span_first = 0, span_count = 0;
  std::string span_source;
  double sample_rate_hz = 0.0, cutoff_hz = 0.0, x_offset_mm = 0.0;
  double rmse_n = 0.0, nrmse = 0.0, r2 = 0.0;  // under the joint model
  std::vector<std::string> warnings;
};

struct FamilyJointFit {
  FamilyModel model;
  // The coil current's lag u̇ = −η(u − i) behind the driver (runs with a
  // current channel only; ∞ otherwise), its standard error, and whether the
  // user fixed it.
  double eta_per_s = std::numeric_limits<double>::infinity();
  double eta_std_error = std::numeric_limits<double>::quiet_NaN();
  bool eta_fixed = false;
  // With runs that have a current channel (no per-run fit gives standard
  // errors there), from the joint fit's HAC covariance: each coefficient's
  // standard error (shaped as model.coefficients), the coefficients'
  // correlations with problems between different parameters' coefficients,
  // and each parameter at the current levels the runs visit, with its
  // standard error. Empty otherwise.
  std::vector<std::vector<double>> std_errors;
  Identifiability identifiability;
  struct Level {
    double current_a = 0.0;
    std::vector<double> value, std_error;  // in the family's parameter order
  };
  std::vector<Level> levels;
  bool converged = false;
  std::string termination;
  int iterations = 0;
  double seconds = 0.0;
  double rmse_n = 0.0;  // over all runs' spans
  // The residuals the solver was handed: the samples, or p + 1 per
  // compressed run (FamilyFitOptions::compress_joint_residuals).
  long solver_residuals = 0;
};

struct FamilyFitSummary {
  const Family* family = nullptr;
  std::vector<FamilyRunFit> runs;           // constant-current runs, fitted one by one
  std::vector<FamilyVaryingRun> varying;    // runs with a varying current (joint model only)
  FamilyJointFit joint;
  double seconds = 0.0;
  bool all_converged() const;
  std::string BriefReport() const;
};

// `nested_fit`: the run's fit of family.nested(), when already made (its
// embedding is a start candidate; without it the nested family is fitted here).
FamilyRunFit fit_family_run(const Family& family, const ConditionedRun& run,
                            const FamilyFitOptions& options, const FamilyRunFit* nested_fit = nullptr);

std::vector<double> currents_of(const std::vector<ConditionedRun>& runs);

// The current levels the runs visit: each constant run's current, and the
// levels a varying current dwells at (held for ≥ 0.5 % of its record, in
// bins of level_bin_width) — what bounds the polynomial degrees.
std::vector<double> current_levels(const std::vector<ConditionedRun>& runs);

// 10 mA, or six standard deviations of the channel's own noise where that is
// wider: a DAQ's command channel with 3 mV of noise around 0 V would spread
// one setting over three 10 mA bins. The noise is read from the median
// absolute difference of consecutive samples (switches are rare).
double level_bin_width(const Eigen::VectorXd& current_a);

bool has_varying_current(const ConditionedRun& run);

// The force of the joint model along a run's path: at its constant current,
// or following its current channel through the lag η.
Eigen::VectorXd simulate_run_model(const FamilyModel& model, double eta_per_s, const RunPath& path,
                                   double current_a);

// The joint model's polynomial degrees: the options' or the family's, lowered
// to (distinct currents − 1).
std::vector<int> joint_degrees(const Family& family, const FamilyFitOptions& options,
                               const std::vector<double>& currents);

// Start model from per-run fits: weighted polynomial fits of each parameter
// (of ln θ for log-link parameters) of the given degrees.
FamilyModel start_model(const Family& family, const std::vector<FamilyRunFit>& runs,
                        const std::vector<int>& degrees);

// The joint fit's start: the polynomials through the per-run fits or, for a
// family with a nested one, the nested family's joint model embedded (when
// given), whichever simulates the runs with the smaller residual. Per-run
// fits of a family like Spencer's scatter along its degenerate directions
// (c1 at its bound in one run, small in the next), and polynomials through
// them can start the joint fit far from the nested model it contains.
FamilyModel joint_start(const Family& family, const std::vector<ConditionedRun>& runs,
                        const std::vector<FamilyRunFit>& fits, const FamilyFitOptions& options,
                        const FamilyModel* nested_joint = nullptr);

// The joint model fitted to every run's span from `start` (runs with a
// current channel also fit η, from `start_eta` or a scan when it is not
// finite, unless options.current_lag_hz fixes it).
FamilyJointFit fit_family_joint(const std::vector<ConditionedRun>& runs, const FamilyModel& start,
                                const FamilyFitOptions& options,
                                double start_eta = std::numeric_limits<double>::infinity());

// The joint stage of fit_family_campaign, after the per-run fits `fits`:
// joint_start, then fit_family_joint (one run: that run's fit).
// Runs with a current channel take no per-run fits (`fits` covers the
// constant-current runs, in order); the nested model's η starts theirs.
FamilyJointFit fit_family_joint_stage(const Family& family, const std::vector<ConditionedRun>& runs,
                                      const std::vector<FamilyRunFit>& fits, const FamilyFitOptions& options,
                                      const FamilyModel* nested_joint = nullptr,
                                      double nested_eta = std::numeric_limits<double>::infinity());

// The thesis model's current-dependent model as the boucwen family's (its
// saturation gauge: a thesis-mode model, fitted without a gauge, is rescaled).
FamilyModel boucwen_family_model(const CurrentModel& model);

// A thesis-model fit (mrid's gauge, n = 2) seen as the boucwen family's:
// per-run (A, r, c0, k0, α, f0) and the joint model, so model choice and
// comparisons treat every family alike. r's standard error is not recorded
// by the thesis fitter (NaN).
FamilyFitSummary as_family_summary(const FitSummary& summary);

// All steps for a campaign. A family with a nested one starts from the
// nested family's campaign fit: `nested` when already made, else fitted here.
FamilyFitSummary fit_family_campaign(const Family& family, const std::vector<ConditionedRun>& runs,
                                     const FamilyFitOptions& options,
                                     const FamilyFitSummary* nested = nullptr);

// Options for fitting family.nested() on the way: the user's start values
// and bounds name the outer family's parameters, so they are dropped.
FamilyFitOptions nested_options(const FamilyFitOptions& options);

}  // namespace mrid
