// Model families: the interface every MR-damper model implements, so that the
// fit, table and report stages are written once against it. A family is one
// folder under src/model/ (its equations, parameters and start values) and one
// line in model/family/registry.cpp.
//
// A family's parameters are the solver's: already in the family's gauge (e.g.
// the Bouc-Wen shapes use A and r = (γ − β)/A with z saturating at 1), each
// with a unit and physical bounds. The force is simulated along a sampled
// path (displacement and velocity at a fixed rate, linear between samples)
// from the family's rest state, with the Jacobian ∂F/∂θ when asked.
#pragma once
#include <Eigen/Core>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "model/family/interval.h"
#include "model/family/stroke.h"

namespace mrid {

struct ParameterSpec {
  std::string name;  // as fit.json and the manifest spell it
  std::string unit;
  double lower = -std::numeric_limits<double>::infinity();  // solver box (physical limits)
  double upper = std::numeric_limits<double>::infinity();
  // Joint current-dependent model: degree of the parameter's polynomial in I
  // (0 = shared by all currents) and whether the polynomial is in ln θ (for
  // positive quantities whose size changes several-fold with current).
  int current_degree = 0;
  bool log_link = false;
  // Identifiability warns when the standard error exceeds |value| — not for
  // quantities that may well be zero (offsets, asymmetries).
  bool size_matters = true;
  std::string description;
};

// A displacement path sampled every dt seconds, with its velocity. The first
// `prelude` samples only bring the model's state to where the data begin
// (a periodic steady state); forces are returned for the rest.
struct SamplePath {
  const double* x_mm = nullptr;
  const double* v_mm_s = nullptr;
  Eigen::Index size = 0;
  Eigen::Index prelude = 0;
  double dt_s = 0.0;
  const double* t_s = nullptr;  // sample times when they are not k·dt_s (tables' cycles)
  // The driver's current at every sample, for runs with a current channel
  // (Family::simulate_model); nullptr for a constant current.
  const double* current_a = nullptr;
  // Threads simulate_model may split its Jacobian's columns over (a long
  // record in a single run's fit: the cores would idle otherwise), and
  // model_start_candidates its trials.
  int threads = 1;
  Eigen::Index outputs() const { return size - prelude; }
  double step_s(Eigen::Index k) const { return t_s ? t_s[k] - t_s[k - 1] : dt_s; }  // into sample k
};

// The first `samples` outputs of `path` (with its prelude): start grids are
// searched on one stroke cycle, which is cheap and enough to find the basin.
SamplePath head_of(const SamplePath& path, Eigen::Index samples);

struct FamilyModel;

class Family {
 public:
  virtual ~Family() = default;
  virtual const std::string& name() const = 0;
  virtual const std::string& summary() const = 0;  // the force law, one line
  virtual const std::vector<ParameterSpec>& parameters() const = 0;
  int parameter_count() const { return static_cast<int>(parameters().size()); }
  int index_of(const std::string& parameter) const;  // −1 when not a parameter

  // Force at samples prelude … size−1 (outputs() values) from the rest state
  // at sample 0; with `jacobian` also ∂F/∂θ (outputs() × parameter_count(),
  // column-major, leading dimension outputs()).
  virtual void simulate(const double* theta, const SamplePath& path, double* force,
                        double* jacobian) const = 0;

  // The current-dependent model along a path whose current varies
  // (path.current_a, lagged by η: model/family/varying.h): θ at each sample
  // is model.at(u). With `jacobian` also ∂F/∂(coefficients in
  // model.flat() order, then η): outputs() × (coefficient_count() + 1),
  // column-major.
  virtual void simulate_model(const FamilyModel& model, double eta_per_s, const SamplePath& path,
                              double* force, double* jacobian) const = 0;

  // Start values for a fit to `force` (outputs() samples) along `path`: a
  // few candidates, best first. `amplitude_mm` is the stroke's half range.
  virtual std::vector<std::vector<double>> start_candidates(const SamplePath& path,
                                                            const double* force,
                                                            double amplitude_mm) const = 0;

  // Start values for a joint model with a varying current: candidates of
  // `layout`'s degrees for `path`, whose current_a is here the current the
  // parameters follow (already lagged). Families without a method of their
  // own return none (their start is the nested family's, or constant fits).
  virtual std::vector<FamilyModel> model_start_candidates(const FamilyModel& /*layout*/,
                                                          const SamplePath& /*path*/,
                                                          const double* /*force*/,
                                                          double /*amplitude_mm*/) const {
    return {};
  }

  // A simpler family this one contains as a limit (Spencer's c1 → ∞ is the
  // thesis model): its fit, mapped by embed(), is tried as a start point —
  // so the family fits at least as well as the one it extends.
  virtual const Family* nested() const { return nullptr; }
  virtual std::vector<double> embed(const std::vector<double>& /*nested_theta*/) const { return {}; }

  // True when the Jacobian costs little more than the force it comes with
  // (Spencer's: the state's Newton solves are shared): the fitters then
  // compute it with every trial point, which the solver evaluates first
  // without it and, once accepted, again with it.
  virtual bool cheap_jacobian() const { return false; }
  // The same for simulate_model's Jacobian (a varying current's).
  virtual bool cheap_model_jacobian() const { return cheap_jacobian(); }

  // The periodic steady loop under the ideal stroke where it passes through
  // each of `velocities` (clamped to the stroke's peak) on the accelerating
  // branch (x < 0) and on the decelerating one, for each parameter vector:
  // forces accel[i·nv + j] and decel[i·nv + j] for thetas[i], velocities[j].
  // Families that know the loop in closed form fill them and return true:
  // those without a state, and Bouc-Wen's z (rate-independent, its step
  // exact, its periodic state a fixed point found directly). For the others
  // the table builder simulates cycles until the loop repeats.
  virtual bool exact_steady_branches(const std::vector<std::vector<double>>& /*thetas*/,
                                     const Stroke& /*stroke*/, const std::vector<double>& /*velocities*/,
                                     std::vector<double>& /*accel*/, std::vector<double>& /*decel*/) const {
    return false;
  }

  // How the family's gauge and identifiability are handled (README, report).
  virtual const std::string& gauge() const = 0;

  // The same simulation one sample interval at a time, for a model driven
  // sample by sample (damper/damper.h: a controller's loop). The step state
  // is step_state_size() doubles (≤ kMaxStepState, so a caller keeps it in
  // place and never allocates); its first state_names().size() entries are
  // the model's internal states, the rest the integrator's own memory (a
  // Newton guess). Driven along a path — rest_state at sample 0, step_state
  // into each later sample with θ over the interval, state_force at each
  // sample — the forces are simulate()'s (and simulate_model()'s, with θ
  // as it takes them), to rounding.
  static constexpr int kMaxStepState = 4;
  virtual int step_state_size() const = 0;
  virtual const std::vector<std::string>& state_names() const = 0;
  virtual void rest_state(const double* theta, double* state) const = 0;
  virtual void step_state(const double* theta, double* state, const Interval& interval) const = 0;
  virtual double state_force(const double* theta, const double* state, double x_mm, double v_mm_s) const = 0;
};

// Every registered family, the thesis model first.
const std::vector<const Family*>& model_families();
// nullptr when there is no such family.
const Family* find_family(const std::string& name);
// "boucwen, boucwen-tanh, …" for messages.
std::string family_names();

// A family's current-dependent model: each parameter a polynomial in the
// coil current (ascending powers), of ln θ where the spec says log_link.
struct FamilyModel {
  const Family* family = nullptr;
  std::vector<std::vector<double>> coefficients;  // one per parameter
  std::vector<bool> log_link;                      // one per parameter

  std::vector<double> at(double current_a) const;
  // ∂θ_j/∂c_jk at `current_a`, in the order of flat(): what the joint fit's
  // chain rule needs.
  std::vector<double> flat() const;
  void set_flat(const std::vector<double>& values);
  int coefficient_count() const;
};

// Simulates a parameter vector along x/v with its own prelude (a helper for
// validation, tables and reports): returns outputs() forces.
Eigen::VectorXd simulate_force(const Family& family, const std::vector<double>& theta,
                               const SamplePath& path);

}  // namespace mrid
