// The seat the tables are checked in: a sprung mass m on a spring k to the
// base, with the damper between them (the seed's half-seat, eq. 4.1):
//   m·ẍ + k·(x − y) + F_d(s, ṡ, I) = 0,   s = x − y.
// x is the seat's and y the base's displacement [mm]; F_d is the damper's
// force in the bench's sign (positive when it resists a positive stroke
// velocity ṡ), so the force on the seat is −F_d.
#pragma once
#include <memory>

namespace mrid {

class Damper;

struct Seat {
  double mass_kg = 80.0;         // the seed's half seat with its occupant
  double stiffness_n_mm = 13.0;  // its spring
};

// The seat's acceleration [mm/s²] for stroke s, base y and damper force F:
// ẍ = −(k·s + F)/m, with N/kg = m/s² = 1000 mm/s².
inline double seat_acceleration(const Seat& seat, double s_mm, double force_n) {
  return -1000.0 * (seat.stiffness_n_mm * s_mm + force_n) / seat.mass_kg;
}

// The damper as the plant drives it: one call per integration step.
class PlantDamper {
 public:
  virtual ~PlantDamper() = default;
  // The next step() is the first of a new run, from the damper's rest state.
  virtual void reset() = 0;
  // The force [N] at stroke s and stroke velocity v with the driver's current
  // i, after dt_s since the previous call (ignored on the first after reset).
  virtual double step(double s_mm, double v_mm_s, double current_a, double dt_s) = 0;
};

// The identified damper (any family, with the coil's fitted lag).
class IdentifiedDamper final : public PlantDamper {
 public:
  explicit IdentifiedDamper(Damper& damper) : damper_(damper) {}
  void reset() override;
  double step(double s_mm, double v_mm_s, double current_a, double dt_s) override;

 private:
  Damper& damper_;
};

// A passive linear damper F = c·ṡ + k_d·s + f0 (whatever the current): the
// stand-in with closed-form answers the tests check the loop against.
class LinearDamper final : public PlantDamper {
 public:
  LinearDamper(double c_n_s_mm, double k_n_mm = 0.0, double f0_n = 0.0) : c_(c_n_s_mm), k_(k_n_mm), f0_(f0_n) {}
  void reset() override {}
  double step(double s_mm, double v_mm_s, double, double) override { return c_ * v_mm_s + k_ * s_mm + f0_; }

 private:
  double c_, k_, f0_;
};

struct TableSet;

// The forward table as the damper: F = table(ṡ, I, branch), the branch from
// the sign of ṡ's change since the previous step, no internal state. This
// is the plant of the seed's own simulations (its appendix interpolates the
// forward table for the damper force), for comparison with the identified
// dynamic model: it has none of the model's pre-yield stiffness.
class TableDamper final : public PlantDamper {
 public:
  explicit TableDamper(const TableSet& tables) : tables_(tables) {}
  void reset() override { started_ = false; }
  double step(double s_mm, double v_mm_s, double current_a, double dt_s) override;

 private:
  const TableSet& tables_;
  bool started_ = false, accelerating_ = false;
  double v_prev_ = 0.0;
};

// The stroke at which the seat rests on the damper's rest state at current
// i: k·s + F_d(s, 0, i) = 0 (the damper's offset force f0 and stiffness k0
// shift it off zero; the seed's 2 mm). Leaves `damper` reset.
double static_stroke(const Seat& seat, PlantDamper& damper, double current_a);

}  // namespace mrid
