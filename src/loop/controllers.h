// The semi-active seat controllers (seed chapter 5). Each reads the
// sensors at the controller's sample times and commands a coil current,
// held until the next sample; those that think in forces turn the force
// they want into a current through mrid's inverse table (TableSet::current,
// the lookup controllers link) and say which force they asked for, so the
// loop can measure how well the tables deliver it.
//
// Signs: ṡ = ẋ − ẏ, and a force F is the damper's in the bench's sign
// (positive when it resists ṡ > 0; the seat feels −F). The tables' branch
// is the sign of s̈ ("accelerating" s̈ > 0).
#pragma once
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "loop/plant.h"

namespace mrid {

struct TableSet;

struct Sensors {
  double t_s = 0.0;
  double x_mm = 0.0, v_mm_s = 0.0, a_mm_s2 = 0.0;  // seat
  double y_mm = 0.0, yd_mm_s = 0.0;                // base
  double s_mm = 0.0, sd_mm_s = 0.0, sdd_mm_s2 = 0.0;  // stroke x − y
};

struct Command {
  double current_a = 0.0;
  // The force the controller counts on at this current: the clipped demand
  // for force controllers, the forward table's force at the chosen current
  // for the others (what the table says the damper will do).
  double demanded_force_n = 0.0;
};

enum class ControllerKind { constant, skyhook_onoff, skyhook, groundhook, clipped_optimal, fuzzy };

struct ControllerSpec {
  std::string name;
  ControllerKind kind = ControllerKind::constant;
  // constant: the current; "min" / "max" (NaN here) take the current range's ends.
  double current_a = 0.0;
  bool current_is_min = false, current_is_max = false;
  // skyhook (the seed's eq. 5.1, "skyhook linear approximation"):
  // F = sat(α·F_max(ṡ) + (1 − α)·F_max(ẋ)) when ẋ·ṡ > 0, else F_min(ṡ).
  double skyhook_alpha = 0.9;  // the seed's appendix value
  // clipped-optimal: LQR on the seat with an ideal actuator, states
  // (x [m], ẋ [m/s]) and force [N] as in the seed (SI units, so its Q and R
  // keep their meaning).
  Eigen::Matrix2d lqr_q = (Eigen::Matrix2d() << 100.0, 0.0, 0.0, 1.0).finished();
  double lqr_r = 0.1;
  // fuzzy: triangular memberships of ṡ and ẋ on ±velocity scale, singleton
  // currents Zero … Large from 0 to fuzzy_max_current_a (the seed's 0.2 A).
  double fuzzy_velocity_scale_mm_s = 50.0;
  double fuzzy_max_current_a = 0.2;
};

// "min", "max", "constant=0.3", "skyhook-onoff", "skyhook", "skyhook:alpha=0.8",
// "groundhook", "clipped-optimal", "clipped-optimal:q=100;1,r=0.1", "fuzzy",
// "fuzzy:scale=40,max=0.2".
ControllerSpec parse_controller(const std::string& text);

// min, max, skyhook-onoff, skyhook, groundhook, clipped-optimal, fuzzy.
std::vector<ControllerSpec> default_controllers();

// The current range a controller may command (the fitted runs' currents,
// or narrower); currents are clipped to it.
struct CurrentRange {
  double min_a = 0.0, max_a = 1.0;
};

class Controller {
 public:
  virtual ~Controller() = default;
  virtual Command decide(const Sensors& s) = 0;
};

// x0_mm: the seat's starting position, which the LQR regulates to.
std::unique_ptr<Controller> make_controller(const ControllerSpec& spec, const TableSet& tables,
                                            const CurrentRange& range, const Seat& seat, double x0_mm);

// The LQR gain K (u = −K·X) for ẋ = A·X + B·u with cost ∫ XᵀQX + uᵀRu:
// K = R⁻¹BᵀP with P the stabilising solution of the algebraic Riccati
// equation AᵀP + PA − PBR⁻¹BᵀP + Q = 0, from the stable invariant subspace
// of the Hamiltonian matrix. Throws mrid::Error when there is none.
Eigen::RowVector2d lqr_gain(const Eigen::Matrix2d& A, const Eigen::Vector2d& B, const Eigen::Matrix2d& Q, double R,
                            Eigen::Matrix2d* P = nullptr);

// The seat's LQR model as the seed writes it (eq. 5.2): X = (x [m], ẋ [m/s]),
// A = [0 1; −k/m 0], B = [0; 1/m].
Eigen::Matrix2d seat_lqr_a(const Seat& seat);
Eigen::Vector2d seat_lqr_b(const Seat& seat);

// The fuzzy skyhook's current at stroke velocity ṡ and seat velocity ẋ
// (the seed's Table 5.1: zero when they differ in sign, else the rule
// table below), weighted-average defuzzification of singletons.
double fuzzy_skyhook_current(double sd_mm_s, double v_mm_s, double scale_mm_s, double max_current_a);

}  // namespace mrid
