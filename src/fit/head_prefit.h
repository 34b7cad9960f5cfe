// Whether a pre-fit on the first seconds of a long record is closing a gap
// (family_fit.cpp: fitted_on_heads). A start already near its optimum gains
// nothing from it (the published-1997 Spencer case: the cost fell 1.5 % in
// 23 iterations of a sharp, slow z, and the whole record then took as many
// as without it): a pre-fit that has not lowered the cost by a tenth after
// 8 iterations (the first few are often rejected steps, from Ceres's wide
// initial trust region) is stopped and marked abandoned, and the caller
// fits the whole record from the start instead, as without a pre-fit. A
// pre-fit that ends within 8 iterations is not judged here.
#pragma once
#include <ceres/iteration_callback.h>

namespace mrid::fit_internal {

class ClosingAGap final : public ceres::IterationCallback {
 public:
  static constexpr int kTrialIterations = 8;
  static constexpr double kMinimumDecrease = 0.1;

  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    // Once abandoned, every later solve (solve_holding_bounds may solve
    // again after a stop) stops at once.
    if (abandoned_) return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    // A rejected step reports its trial's cost: only accepted points count.
    if (s.iteration == 0 || s.step_is_successful) cost_ = s.cost;
    if (!started_) {
      started_ = true;
      start_cost_ = s.cost;
    }
    // Iterations are counted over every solve, each solve's iteration 0 (its
    // starting point, no step) left out.
    if (s.iteration == 0 || ++iterations_ != kTrialIterations ||
        cost_ <= (1.0 - kMinimumDecrease) * start_cost_)
      return ceres::SOLVER_CONTINUE;
    abandoned_ = true;
    return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
  }
  bool abandoned() const { return abandoned_; }

 private:
  int iterations_ = 0;
  double start_cost_ = 0.0, cost_ = 0.0;
  bool started_ = false, abandoned_ = false;
};

}  // namespace mrid::fit_internal
