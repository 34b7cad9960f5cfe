// --robust: Huber M-estimation of each run's fit by modified residuals
// (Huber, Robust Statistics, 1981, §7.8). A least-squares fit lets a few
// spikes pull every parameter; the Huber loss counts a residual beyond
// c = 1.345 robust SDs linearly instead of squared. Each constant-current
// run's fitted force is replaced by pseudo-observations f* = m − ψ(m − f),
// ψ the residual clipped to ±c, from its own fit m, until the clipping
// settles. The least-squares fit of f* is then the Huber fit of f (both
// solve Σ ∂m/∂θ · ψ(m − f) = 0), and every later stage (the joint model,
// the polynomials, the model choice) fits the same pseudo-observations.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "fit/outliers.h"
#include "signal/condition.h"

namespace mrid {

// Huber's tuning constant: 95 % efficiency at Gaussian noise.
inline constexpr double kHuberC = 1.345;

// A run's fit, as a residual over its span (model − the run's fitted force).
using RunResidual = std::function<Eigen::VectorXd(const ConditionedRun&)>;

struct RobustOutcome {
  std::size_t clipped = 0;  // samples whose residual the last pass clipped
  double clip_n = 0.0;      // c × the robust SD [N]
  int passes = 0;
  Outliers outliers;        // of the least-squares fit, the first pass
};

// Replaces `run`'s fitted force over its span by the pseudo-observations
// (the raw force, or the filtered one when `thesis_force`) and returns what
// was clipped. Runs without a span of their own fit (varying current) are
// the caller's to skip.
RobustOutcome make_robust(ConditionedRun& run, bool thesis_force, const RunResidual& fit);


}  // namespace mrid
