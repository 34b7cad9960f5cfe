// The identified damper as a component: a fit.json's joint current-dependent
// model (any family), driven sample by sample (Damper::step, for a
// controller's or a vehicle model's loop) or along whole signals
// (Damper::simulate). Units mm, mm/s, A, s, N. The C interface over it is
// damper/mrid_damper.h; docs/damper-api.md shows both.
//
// The model is what `mrid validate` predicts with: the thesis model (fit.json
// without --model) integrated as validate integrates it, any other family
// through its step state (model/family/family.h), a varying current through
// the coil's fitted lag u̇ = −η(u − i) (model/family/varying.h). Driven with
// the same displacement, velocity and current from rest, step() gives
// validate's forces (tests/test_damper.cpp).
#pragma once
#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace mrid {

struct FitRecord;

class Damper {
 public:
  // Reads a fit.json written by `mrid fit` (throws mrid::Error naming the file).
  static Damper load(const std::filesystem::path& fit_json);
  explicit Damper(const FitRecord& record);
  Damper(Damper&&) noexcept;
  Damper& operator=(Damper&&) noexcept;
  ~Damper();

  // "boucwen" (the thesis model), "boucwen-tanh", "boucwen-power", "tanh", "spencer".
  const std::string& family() const { return family_; }

  // The model's parameters, their units, and their values at a coil current
  // (the joint model's polynomials evaluated there). The thesis model lists
  // its own (γ, β, A, n, c0, k0, α, f0); every other family its fit.json names.
  int parameter_count() const { return static_cast<int>(parameter_names_.size()); }
  const std::vector<std::string>& parameter_names() const { return parameter_names_; }
  const std::vector<std::string>& parameter_units() const { return parameter_units_; }
  void parameters(double current_a, double* values) const;  // parameter_count() values
  std::vector<double> parameters(double current_a) const;

  // The currents the fit saw: its constant runs' currents and its varying
  // runs' ranges. Beyond them the model extrapolates its polynomials.
  double current_min_a() const { return current_min_a_; }
  double current_max_a() const { return current_max_a_; }
  // η of the coil's lag behind the driver's current [1/s]; +∞ when the fit
  // had no current channel (the current acts at once).
  double current_lag_per_s() const { return eta_per_s_; }

  // The model's internal states ("z"; Spencer: "u_mm" = x − y, "z"; none for tanh).
  int state_count() const { return static_cast<int>(state_names_.size()); }
  const std::vector<std::string>& state_names() const { return state_names_; }

  // The next step() is the first sample of a new signal: the state there is
  // the rest state (what `mrid validate` starts every record from), or
  // `state` (state_count() values), and the coil current is the driver's
  // (settled). step() then only evaluates the force there.
  void reset();
  void reset(const double* state);

  // Advances the model over dt_s from the previous sample to this one (x, v
  // and the driver's current linear in between) and returns the force here.
  // No allocation, no system call: safe in a real-time loop. Throws
  // mrid::Error for a non-finite input or dt_s ≤ 0 (dt_s is ignored on the
  // first sample after reset()).
  double step(double x_mm, double v_mm_s, double current_a, double dt_s);

  // The state after the last step(), and the current reaching the coil.
  void state(double* out) const;  // state_count() values
  double coil_current_a() const { return coil_a_; }

  // Thesis model with n ≠ 2 only (its z has no exact step): RK4 substeps per
  // sample interval; 0 (default) chooses per interval from its travel, as
  // rk4_substeps does. `mrid validate` uses one count for a whole record,
  // from its largest step (set that count here to reproduce it).
  void set_rk4_substeps(int substeps) { rk4_substeps_ = substeps; }
  // The count `mrid validate` uses for a displacement record.
  int validate_rk4_substeps(const Eigen::VectorXd& x_mm) const;

  // The whole signal from reset(): forces, the coil current and the states
  // (samples × state_count()) at every sample. t_s strictly increasing; all
  // of the same length. Without v_mm_s the velocity is signal_velocity(t, x).
  struct Simulation {
    Eigen::VectorXd force_n, coil_current_a;
    Eigen::MatrixXd states;
  };
  Simulation simulate(const Eigen::VectorXd& t_s, const Eigen::VectorXd& x_mm, const Eigen::VectorXd& v_mm_s,
                      const Eigen::VectorXd& current_a);
  Simulation simulate(const Eigen::VectorXd& t_s, const Eigen::VectorXd& x_mm, const Eigen::VectorXd& current_a);

  struct Kernel;  // the family's stepping (damper.cpp)

 private:
  std::string family_;
  std::vector<std::string> parameter_names_, parameter_units_, state_names_;
  double current_min_a_ = 0.0, current_max_a_ = 0.0;
  double eta_per_s_ = std::numeric_limits<double>::infinity();
  std::unique_ptr<Kernel> kernel_;
  int rk4_substeps_ = 0;
  // The parameters at the last current they were evaluated at: a current
  // that holds from sample to sample (most signals, most of the time) costs
  // one evaluation of the polynomials, not two per step.
  std::array<double, 16> theta_{};
  double theta_current_a_ = std::numeric_limits<double>::quiet_NaN();
  const double* theta_at(double current_a);
  // The step state (Family::kMaxStepState doubles) and the previous sample.
  std::array<double, 4> state_{};
  bool started_ = false, state_given_ = false;
  double x_prev_ = 0.0, v_prev_ = 0.0, i_prev_ = 0.0, coil_a_ = 0.0;
};

// Velocity of a sampled displacement: the second-order three-point
// derivative on the sample times (central inside, one-sided at both ends;
// for uniform sampling the derivative `mrid fit` conditions with). One
// sample: 0; two: their slope.
Eigen::VectorXd signal_velocity(const Eigen::VectorXd& t_s, const Eigen::VectorXd& x_mm);

}  // namespace mrid
