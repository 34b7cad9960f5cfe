#include "damper/damper.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "fit/fit_json.h"
#include "model/boucwen/boucwen.h"
#include "model/family/varying.h"

namespace mrid {

// θ at a coil current, the rest state, one interval's step and the force:
// the pieces of a family's simulate() (or of validate's thesis-model
// integration), with θ in a buffer the Damper owns.
struct Damper::Kernel {
  virtual ~Kernel() = default;
  virtual void theta(double current_a, double* out) const = 0;
  virtual void rest(const double* theta, double* state) const = 0;
  virtual void step(const double* theta, double* state, const Interval& iv, int substeps) const = 0;
  virtual double force(const double* theta, const double* state, double x_mm, double v_mm_s) const = 0;
  static constexpr int kMaxTheta = VaryingTheta::kMaxParameters;
};

namespace {

// Any registered family, through its step state.
struct FamilyKernel final : Damper::Kernel {
  explicit FamilyKernel(const FamilyModel& m) : model(m), theta_of(model) {}
  FamilyModel model;
  VaryingTheta theta_of;  // refers to `model`: a kernel lives on the heap and never moves
  void theta(double current_a, double* out) const override { theta_of.values(current_a, out); }
  void rest(const double* th, double* s) const override { model.family->rest_state(th, s); }
  void step(const double* th, double* s, const Interval& iv, int) const override {
    model.family->step_state(th, s, iv);
  }
  double force(const double* th, const double* s, double x, double v) const override {
    return model.family->state_force(th, s, x, v);
  }
};

// The thesis model as `mrid validate` integrates it (boucwen.h,
// integrate_z_along_path_to): z stepped over each interval's net
// displacement, exactly for n = 2, by RK4 substeps otherwise. The boucwen
// family steps z to the turning point inside intervals where the velocity
// reverses instead; validate's thesis prediction does not, and this is
// what it predicts.
struct ThesisKernel final : Damper::Kernel {
  explicit ThesisKernel(const CurrentModel& m) : model(m) {}
  CurrentModel model;
  // θ: γ, β, A, n, c0, k0, α, f0.
  void theta(double current_a, double* out) const override {
    const BoucWenParams p = model.at(current_a);
    const double values[8] = {p.gamma, p.beta, p.A, p.n, p.c0, p.k0, p.alpha, p.f0};
    std::copy_n(values, 8, out);
  }
  void rest(const double*, double* s) const override { s[0] = 0.0; }
  void step(const double* th, double* s, const Interval& iv, int substeps) const override {
    const double dx = iv.x1_mm - iv.x0_mm;
    const double dir = dx > 0 ? 1.0 : (dx < 0 ? -1.0 : 0.0);
    if (dir == 0.0) return;
    const double gamma = th[0], beta = th[1], A = th[2], n = th[3];
    const bool two = n == 2.0;
    double& z = s[0];
    if (two) {
      z = detail::riccati_step(z, dx, dir, gamma, beta, A);
      return;
    }
    const int m = substeps > 0 ? substeps : std::max(1, rk4_substeps(model.shape, std::abs(dx)));
    const double h = dx / m;
    for (int k = 0; k < m; ++k) {
      const double k1 = dz_dx(z, dir, gamma, beta, A, n, two);
      const double k2 = dz_dx(z + 0.5 * h * k1, dir, gamma, beta, A, n, two);
      const double k3 = dz_dx(z + 0.5 * h * k2, dir, gamma, beta, A, n, two);
      const double k4 = dz_dx(z + h * k3, dir, gamma, beta, A, n, two);
      z = z + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
  }
  double force(const double* th, const double* s, double x, double v) const override {
    return th[4] * v + th[5] * x + th[6] * s[0] + th[7];
  }
};

bool finite(double a) { return std::isfinite(a); }

static_assert(Family::kMaxStepState == 4, "Damper::state_ holds Family::kMaxStepState values");
static_assert(Damper::Kernel::kMaxTheta == 16, "Damper::theta_ holds Kernel::kMaxTheta values");

}  // namespace

Damper Damper::load(const std::filesystem::path& fit_json) {
  if (!std::filesystem::exists(fit_json))
    throw Error(fit_json.string() + ": no fit record here (run `mrid fit` first)");
  return Damper(read_fit_json(fit_json));
}

Damper::Damper(const FitRecord& record) {
  double lo = INFINITY, hi = -INFINITY;
  if (record.family) {
    const FamilyFitSummary& f = *record.family;
    const FamilyModel& m = f.joint.model;
    if (!m.family) throw Error("fit record: the joint model names no family");
    if (m.family->parameter_count() > Kernel::kMaxTheta)
      throw Error("fit record: family " + m.family->name() + " has too many parameters for a Damper");
    family_ = m.family->name();
    for (const ParameterSpec& p : m.family->parameters()) {
      parameter_names_.push_back(p.name);
      parameter_units_.push_back(p.unit);
    }
    state_names_ = m.family->state_names();
    eta_per_s_ = f.joint.eta_per_s;
    kernel_ = std::make_unique<FamilyKernel>(m);
    for (const auto& run : f.runs) lo = std::min(lo, run.current_a), hi = std::max(hi, run.current_a);
    for (const auto& run : f.varying) lo = std::min(lo, run.current_min_a), hi = std::max(hi, run.current_max_a);
  } else {
    family_ = "boucwen";
    parameter_names_ = {"gamma", "beta", "A", "n", "c0", "k0", "alpha", "f0"};
    const std::string per_mm_n = "1/mm^n";
    parameter_units_ = {per_mm_n, per_mm_n, "-", "-", "N·s/mm", "N/mm", "N", "N"};
    state_names_ = {"z"};
    kernel_ = std::make_unique<ThesisKernel>(record.summary.joint.model);
    for (const auto& run : record.summary.runs) lo = std::min(lo, run.current_a), hi = std::max(hi, run.current_a);
  }
  if (!(lo <= hi)) lo = hi = 0.0;  // a record without runs: no range to state
  current_min_a_ = lo;
  current_max_a_ = hi;
}

Damper::Damper(Damper&&) noexcept = default;
Damper& Damper::operator=(Damper&&) noexcept = default;
Damper::~Damper() = default;

void Damper::parameters(double current_a, double* values) const { kernel_->theta(current_a, values); }

std::vector<double> Damper::parameters(double current_a) const {
  std::vector<double> v(static_cast<std::size_t>(Kernel::kMaxTheta));
  parameters(current_a, v.data());
  v.resize(parameter_names_.size());
  return v;
}

void Damper::reset() {
  started_ = false;
  state_given_ = false;
}

void Damper::reset(const double* state) {
  started_ = false;
  state_given_ = true;
  state_.fill(0.0);
  std::copy_n(state, state_names_.size(), state_.data());
}

void Damper::state(double* out) const { std::copy_n(state_.data(), state_names_.size(), out); }

const double* Damper::theta_at(double current_a) {
  if (current_a != theta_current_a_) {  // θ is a function of the current alone
    kernel_->theta(current_a, theta_.data());
    theta_current_a_ = current_a;
  }
  return theta_.data();
}

double Damper::step(double x, double v, double i, double dt) {
  if (!finite(x) || !finite(v) || !finite(i))
    throw Error("Damper::step: displacement, velocity and current must be finite numbers");
  const double* th = nullptr;
  if (!started_) {
    // The coil settled at the driver's first current (lag_current's u[0]).
    coil_a_ = i;
    th = theta_at(coil_a_);
    if (!state_given_) kernel_->rest(th, state_.data());
    started_ = true;
  } else {
    if (!(dt > 0.0) || !finite(dt)) throw Error("Damper::step: the time step must be a positive finite number");
    // Exact for the driver's current linear across the interval (lag_current).
    double u = i;
    if (std::isfinite(eta_per_s_)) {
      const double eh = eta_per_s_ * dt, a = std::exp(-eh), b = 1.0 - a, ramp = 1.0 - b / eh;
      u = a * coil_a_ + b * i_prev_ + ramp * (i - i_prev_);
    }
    kernel_->step(theta_at(0.5 * (coil_a_ + u)), state_.data(), Interval{dt, x_prev_, x, v_prev_, v}, rk4_substeps_);
    coil_a_ = u;
    th = theta_at(coil_a_);
  }
  x_prev_ = x;
  v_prev_ = v;
  i_prev_ = i;
  return kernel_->force(th, state_.data(), x, v);
}

int Damper::validate_rk4_substeps(const Eigen::VectorXd& x) const {
  const auto* thesis = dynamic_cast<const ThesisKernel*>(kernel_.get());
  if (!thesis || x.size() < 2) return 1;
  const Eigen::Index n = x.size();
  const double dx_max = (x.tail(n - 1) - x.head(n - 1)).cwiseAbs().maxCoeff();
  return std::max(1, rk4_substeps(thesis->model.shape, dx_max));
}

Damper::Simulation Damper::simulate(const Eigen::VectorXd& t, const Eigen::VectorXd& x, const Eigen::VectorXd& v,
                                    const Eigen::VectorXd& current) {
  const Eigen::Index n = t.size();
  if (x.size() != n || v.size() != n || current.size() != n)
    throw Error("Damper::simulate: time, displacement, velocity and current need the same length (got " +
                std::to_string(n) + ", " + std::to_string(x.size()) + ", " + std::to_string(v.size()) + ", " +
                std::to_string(current.size()) + ")");
  for (Eigen::Index k = 1; k < n; ++k)
    if (!(t[k] > t[k - 1]))
      throw Error("Damper::simulate: time must increase from sample to sample (sample " + std::to_string(k) +
                  ": " + std::to_string(t[k]) + " s after " + std::to_string(t[k - 1]) + " s)");
  Simulation s{Eigen::VectorXd(n), Eigen::VectorXd(n), Eigen::MatrixXd(n, state_count())};
  reset();
  for (Eigen::Index k = 0; k < n; ++k) {
    s.force_n[k] = step(x[k], v[k], current[k], k ? t[k] - t[k - 1] : 0.0);
    s.coil_current_a[k] = coil_a_;
    for (int j = 0; j < state_count(); ++j) s.states(k, j) = state_[static_cast<std::size_t>(j)];
  }
  return s;
}

Damper::Simulation Damper::simulate(const Eigen::VectorXd& t, const Eigen::VectorXd& x,
                                    const Eigen::VectorXd& current) {
  if (x.size() != t.size())
    throw Error("Damper::simulate: time and displacement need the same length (got " + std::to_string(t.size()) +
                " and " + std::to_string(x.size()) + ")");
  return simulate(t, x, signal_velocity(t, x), current);
}

Eigen::VectorXd signal_velocity(const Eigen::VectorXd& t, const Eigen::VectorXd& x) {
  const Eigen::Index n = x.size();
  if (t.size() != n) throw Error("signal_velocity: time and displacement need the same length");
  Eigen::VectorXd v = Eigen::VectorXd::Zero(n);
  if (n < 2) return v;
  if (n == 2) {
    v.setConstant((x[1] - x[0]) / (t[1] - t[0]));
    return v;
  }
  // Lagrange's three-point derivative at each node of (a, b, c).
  const auto at = [&](Eigen::Index a, Eigen::Index node) {
    const double t0 = t[a], t1 = t[a + 1], t2 = t[a + 2], s = t[node];
    return x[a] * (2 * s - t1 - t2) / ((t0 - t1) * (t0 - t2)) +
           x[a + 1] * (2 * s - t0 - t2) / ((t1 - t0) * (t1 - t2)) +
           x[a + 2] * (2 * s - t0 - t1) / ((t2 - t0) * (t2 - t1));
  };
  v[0] = at(0, 0);
  for (Eigen::Index k = 1; k + 1 < n; ++k) v[k] = at(k - 1, k);
  v[n - 1] = at(n - 3, n - 1);
  return v;
}

}  // namespace mrid
