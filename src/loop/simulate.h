// One closed-loop run: the seat (plant.h) on a base motion (excitation.h),
// its damper's current set by a controller (controllers.h) sampled at the
// controller rate with a zero-order hold.
//
// Integration: a fixed step h = 1/(rate·substeps) (default 0.2 ms). Each
// step predicts the seat's (x, ẋ) from its acceleration, advances the
// damper once to the predicted stroke with Damper::step (its internal
// states, and the coil's lag, integrated along that path), and corrects
// (x, ẋ) with the trapezoidal rule on the accelerations at both ends: a
// second-order predictor-corrector that needs one damper step per step, as
// the Damper advances its state only forward. Error O(h²): at the default
// step the seat's period (0.5 s) and the 5 Hz excitation span 2500 and
// 1000 steps (tests/test_loop.cpp checks it against the closed form).
#pragma once
#include <string>
#include <vector>

#include "loop/controllers.h"
#include "loop/excitation.h"
#include "loop/plant.h"

namespace mrid {

struct LoopOptions {
  Seat seat;
  double controller_rate_hz = 1000.0;
  int substeps = 5;  // integration steps per controller sample: 5 kHz
  CurrentRange current;
};

// The run at the controller's sample times t_k = k/rate (SI for the
// weighted acceleration as ISO 2631 states it, mm elsewhere).
struct LoopSeries {
  std::vector<double> t_s, y_mm, x_mm, v_mm_s, a_mm_s2, aw_m_s2;
  std::vector<double> demanded_n, delivered_n, current_a;
  std::size_t size() const { return t_s.size(); }
};

// The base motion must be on the grid 1/(rate·substeps). The seat starts at
// rest at its static stroke under the first commanded current, with the
// damper at its rest state; the W_k filter (weighting.h) runs on every
// integration step. delivered_n[k] is the damper's force at t_k, so
// m·a + k·s + F = 0 holds in every row; demanded_n[k] is the force
// commanded at t_k (held until t_{k+1}).
LoopSeries simulate_loop(PlantDamper& damper, const ControllerSpec& controller, const TableSet& tables,
                         const BaseMotion& base, const LoopOptions& options);

}  // namespace mrid
