// When a least-squares fit has converged as far as its data can tell.
//
// Ceres's function tolerance is relative to the cost, and the cost of a long
// noisy record is about N·σ²/2: at 1e-10 on 37 000 samples a step had to
// lower it by under 2·10⁻⁶·σ², which moves the parameters by 0.002 of their
// standard errors. Near such an optimum the fixed-step model's cost is not
// smooth (Spencer's sub-step count follows A: on the published-1997
// white-noise case one interval's count switches between 1 and 2 from
// A = 80.036 to 80.043 /mm, a jump of 0.25·σ²), and the solver spent 30 of
// its 71 iterations there on trials a hundredth of a standard error long.
//
// So a solve also stops once two accepted steps in a row (rejected trials
// between them aside) each lowered the cost by under kFraction·σ̂², with
// σ̂² = 2·cost/(N − p) the residual variance, and each achieved at least a
// quarter of the decrease its linear model predicted: a step that achieved
// less is not a Gauss-Newton step near an optimum (a crawl along a bound,
// which solve_holding_bounds's own callback ends and answers by holding the
// bound), so it neither counts nor resets the count. With cost = ½‖r‖² and the
// parameters' covariance σ²(JᵀJ)⁻¹, a step of m standard errors (its
// Mahalanobis length) lowers the cost by ½·σ²·m², so 0.005·σ² is a tenth of
// a standard error; with the linear convergence of such a tail (successive
// decreases halving or faster) what is left to go is about as much again.
#pragma once
#include <ceres/iteration_callback.h>

#include <algorithm>

namespace mrid::fit_internal {

class NoiseLevelStop final : public ceres::IterationCallback {
 public:
  static constexpr double kFraction = 0.005;
  static constexpr int kSmallSteps = 2;
  static constexpr double kTrustedRatio = 0.25;  // achieved / predicted decrease

  NoiseLevelStop(int residuals, int parameters) : dof_(std::max(1, residuals - parameters)) {}

  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (s.iteration == 0) {  // a new solve (solve_holding_bounds may solve again)
      small_ = 0;
      stopped_ = false;
      return ceres::SOLVER_CONTINUE;
    }
    if (!s.step_is_successful || s.relative_decrease < kTrustedRatio) return ceres::SOLVER_CONTINUE;
    const double variance = 2.0 * s.cost / dof_;
    small_ = s.cost_change < kFraction * variance ? small_ + 1 : 0;
    if (small_ < kSmallSteps) return ceres::SOLVER_CONTINUE;
    stopped_ = true;
    return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
  }
  // Whether the last solve ended here.
  bool stopped() const { return stopped_; }

 private:
  int dof_;
  int small_ = 0;
  bool stopped_ = false;
};

}  // namespace mrid::fit_internal
