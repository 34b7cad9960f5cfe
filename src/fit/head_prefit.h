// Whether a pre-fit on the first seconds of a long record is closing a gap
// (family_fit.cpp: fitted_on_heads). A start already near its optimum gains
// nothing from it (the published-1997 Spencer case: the cost fell 1.5 % in
// 23 iterations of a sharp, slow z, and the whole record then took as many
// as without it): a pre-fit that has not lowered the cost by a tenth after
// 8 iterations (the first few are often rejected steps, from Ceres's wide
// initial trust region) is stopped and marked abandoned, and the caller
// fits the whole record from the start instead, as without a pre-fit.
#pragma once
#include <ceres/iteration_callback.h>

namespace mrid::fit_internal {

class ClosingAGap final : public ceres::IterationCallback {
 public:
  static constexpr int kTrialIterations = 8;
  static constexpr double kMinimumDecrease = 0.1;

  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    // A rejected step reports its trial's cost: only accepted points count.
    // Iterations are counted over every solve (solve_holding_bounds may
    // solve again, from iteration 0).
    if (s.iteration == 0 || s.step_is_successful) cost_ = s.cost;
    if (calls_++ == 0) start_cost_ = s.cost;
    if (calls_ != kTrialIterations + 1 || cost_ <= (1.0 - kMinimumDecrease) * start_cost_)
      return ceres::SOLVER_CONTINUE;
    abandoned_ = true;
    return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
  }
  bool abandoned() const { return abandoned_; }

 private:
  int calls_ = 0;
  double start_cost_ = 0.0, cost_ = 0.0;
  bool abandoned_ = false;
};

}  // namespace mrid::fit_internal
