#include "loop/plant.h"

#include <cmath>

#include "core/error.h"
#include "damper/damper.h"
#include "tables/lookup.h"

namespace mrid {

void IdentifiedDamper::reset() { damper_.reset(); }

double IdentifiedDamper::step(double s_mm, double v_mm_s, double current_a, double dt_s) {
  return damper_.step(s_mm, v_mm_s, current_a, dt_s);
}

double TableDamper::step(double, double v_mm_s, double current_a, double) {
  if (started_ && v_mm_s != v_prev_) accelerating_ = v_mm_s > v_prev_;
  started_ = true;
  v_prev_ = v_mm_s;
  return tables_.force(v_mm_s, current_a, accelerating_);
}

namespace {

// k·s + F at rest, from the rest state.
double rest_residual(const Seat& seat, PlantDamper& damper, double s_mm, double current_a) {
  damper.reset();
  return seat.stiffness_n_mm * s_mm + damper.step(s_mm, 0.0, current_a, 0.0);
}

}  // namespace

double static_stroke(const Seat& seat, PlantDamper& damper, double current_a) {
  // The residual grows with s at least as fast as the spring (the damper's
  // rest force is a stiffness plus an offset for every family), so widen a
  // bracket around 0 until it changes sign, then bisect to 1e-9 mm.
  double lo = -1.0, hi = 1.0;
  for (int k = 0; k < 40 && rest_residual(seat, damper, lo, current_a) > 0.0; ++k) lo *= 2.0;
  for (int k = 0; k < 40 && rest_residual(seat, damper, hi, current_a) < 0.0; ++k) hi *= 2.0;
  if (rest_residual(seat, damper, lo, current_a) > 0.0 || rest_residual(seat, damper, hi, current_a) < 0.0)
    throw Error("closed loop: the seat has no static equilibrium on the damper at " + std::to_string(current_a) +
                " A (the spring and the damper's rest force never balance)");
  while (hi - lo > 1e-9) {
    const double mid = 0.5 * (lo + hi);
    (rest_residual(seat, damper, mid, current_a) > 0.0 ? hi : lo) = mid;
  }
  damper.reset();
  return 0.5 * (lo + hi);
}

}  // namespace mrid
