#include "loop/simulate.h"

#include <cmath>

#include "core/error.h"
#include "loop/weighting.h"

namespace mrid {

namespace {

struct SeatState {
  double x = 0.0, v = 0.0, a = 0.0, force = 0.0;
};

Sensors sensors_at(double t, const SeatState& q, const BaseMotion& base, std::size_t k) {
  Sensors s;
  s.t_s = t;
  s.x_mm = q.x;
  s.v_mm_s = q.v;
  s.a_mm_s2 = q.a;
  s.y_mm = base.y_mm[k];
  s.yd_mm_s = base.v_mm_s[k];
  s.s_mm = q.x - base.y_mm[k];
  s.sd_mm_s = q.v - base.v_mm_s[k];
  s.sdd_mm_s2 = q.a - base.a_mm_s2[k];
  return s;
}

// One predictor-corrector step to grid point k + 1 under the held current.
void advance(SeatState& q, PlantDamper& damper, const Seat& seat, const BaseMotion& base, std::size_t k,
             double current_a) {
  const double h = base.dt_s;
  const double x_pred = q.x + h * q.v + 0.5 * h * h * q.a, v_pred = q.v + h * q.a;
  const double s_pred = x_pred - base.y_mm[k + 1];
  const double force = damper.step(s_pred, v_pred - base.v_mm_s[k + 1], current_a, h);
  const double a_pred = seat_acceleration(seat, s_pred, force);
  // Acceleration linear across the step: exact for x and ẋ then.
  const double x = q.x + h * q.v + h * h * (2.0 * q.a + a_pred) / 6.0;
  q.v += 0.5 * h * (q.a + a_pred);
  q.x = x;
  q.force = force;
  q.a = seat_acceleration(seat, q.x - base.y_mm[k + 1], force);
}

void check(const BaseMotion& base, const LoopOptions& o) {
  if (!(o.controller_rate_hz > 0.0) || o.substeps < 1)
    throw Error("closed loop: the controller rate must be positive and the substeps at least 1");
  const double h = 1.0 / (o.controller_rate_hz * o.substeps);
  if (std::abs(base.dt_s - h) > 1e-12 * h)
    throw Error("closed loop: the base motion's time step does not match the controller rate and substeps");
  if (base.size() < 2) throw Error("closed loop: the base motion needs at least two samples");
  if (!(o.seat.mass_kg > 0.0) || !(o.seat.stiffness_n_mm > 0.0))
    throw Error("closed loop: the seat's mass and stiffness must be positive");
  if (!(o.current.max_a >= o.current.min_a)) throw Error("closed loop: the current range is empty");
}

void record(LoopSeries& out, double t, const SeatState& q, const BaseMotion& base, std::size_t k, double aw_mm_s2,
            const Command& c) {
  out.t_s.push_back(t);
  out.y_mm.push_back(base.y_mm[k]);
  out.x_mm.push_back(q.x);
  out.v_mm_s.push_back(q.v);
  out.a_mm_s2.push_back(q.a);
  out.aw_m_s2.push_back(1e-3 * aw_mm_s2);
  out.demanded_n.push_back(c.demanded_force_n);
  out.delivered_n.push_back(q.force);
  out.current_a.push_back(c.current_a);
}

// The seat at rest on its static stroke under `current_a`, the damper
// evaluated there from its rest state.
SeatState at_rest(PlantDamper& damper, const Seat& seat, const BaseMotion& base, double current_a) {
  SeatState q;
  q.x = base.y_mm[0] + static_stroke(seat, damper, current_a);
  q.force = damper.step(q.x - base.y_mm[0], 0.0 - base.v_mm_s[0], current_a, 0.0);
  q.a = seat_acceleration(seat, q.x - base.y_mm[0], q.force);
  return q;
}

}  // namespace

LoopSeries simulate_loop(PlantDamper& damper, const ControllerSpec& spec, const TableSet& tables,
                         const BaseMotion& base, const LoopOptions& o) {
  check(base, o);
  const double x0 = base.y_mm[0] + static_stroke(o.seat, damper, o.current.min_a);
  const std::unique_ptr<Controller> controller = make_controller(spec, tables, o.current, o.seat, x0);
  // The first command from the seat at rest under the lowest current, then
  // the start again under the commanded one.
  SeatState q = at_rest(damper, o.seat, base, o.current.min_a);
  Command command = controller->decide(sensors_at(0.0, q, base, 0));
  q = at_rest(damper, o.seat, base, command.current_a);
  WkFilter wk(o.controller_rate_hz * o.substeps);
  double aw = wk(q.a);
  LoopSeries out;
  const std::size_t n = base.size();
  const std::size_t samples = n / static_cast<std::size_t>(o.substeps) + 1;
  for (auto* v : {&out.t_s, &out.y_mm, &out.x_mm, &out.v_mm_s, &out.a_mm_s2, &out.aw_m_s2, &out.demanded_n, &out.delivered_n,
                  &out.current_a})
    v->reserve(samples);
  for (std::size_t k = 0;; ++k) {
    if (k % static_cast<std::size_t>(o.substeps) == 0) {
      const double t = static_cast<double>(k) * base.dt_s;
      if (k > 0) command = controller->decide(sensors_at(t, q, base, k));
      record(out, t, q, base, k, aw, command);
    }
    if (k + 1 >= n) break;
    advance(q, damper, o.seat, base, k, command.current_a);
    aw = wk(q.a);
  }
  return out;
}

}  // namespace mrid
