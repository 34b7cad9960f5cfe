// A sample interval of a path, as a state-space family's step sees it.
#pragma once
#include <algorithm>

namespace mrid {

// One sample interval: the displacement and velocity at its ends, linear between.
struct Interval {
  double dt_s, x0_mm, x1_mm, v0_mm_s, v1_mm_s;
};

// The time into an interval at which a velocity linear in time, v0 at its
// start and v1 at its end (of opposite signs), passes through zero.
inline double turn_time(double dt_s, double v0_mm_s, double v1_mm_s) {
  return v0_mm_s / (v0_mm_s - v1_mm_s) * dt_s;
}

// Where the displacement turns inside an interval whose velocity changes
// sign (false otherwise): the velocity taken linear in time, the turn at
// its zero, the travel to it from x0 and back to x1 averaged (against
// CVODE at 13 samples per cycle: 0.18 % of peak, 0.41 % from the x0 side
// alone), and never short of either end. A straight line from x0 to x1
// misses the extreme (at 13 samples per cycle, a 2 mm stroke by 0.055 mm),
// and a rate-independent hysteresis (Bouc-Wen's z) reverses from the wrong
// point: near reversal its stiffness is α·A, over 10⁴ N/mm at 1 A.
inline bool turning_point(const Interval& iv, double& x_turn) {
  if (!(iv.v0_mm_s * iv.v1_mm_s < 0.0)) return false;
  const double tau = turn_time(iv.dt_s, iv.v0_mm_s, iv.v1_mm_s);
  x_turn = 0.5 * ((iv.x0_mm + 0.5 * iv.v0_mm_s * tau) + (iv.x1_mm - 0.5 * iv.v1_mm_s * (iv.dt_s - tau)));
  x_turn = iv.v0_mm_s > 0 ? std::max({x_turn, iv.x0_mm, iv.x1_mm}) : std::min({x_turn, iv.x0_mm, iv.x1_mm});
  return true;
}

}  // namespace mrid
