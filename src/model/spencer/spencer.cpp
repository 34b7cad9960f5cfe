// The Spencer family. Its internal state (u = x − y, z) has no exact step and
// is stiff at realistic parameters (eigenvalues ~1e4 1/s against sample rates
// of 200–3000 Hz), so it is stepped with an L-stable 2-stage SDIRK (Alexander
// 1977, γ = 1 − 1/√2, stiffly accurate, order 2): A-stability alone (the
// trapezoidal rule) would let the fast mode ring at λ·h ≫ 1. Newton on the
// 2×2 stage equations runs in double; with Jets one more Newton step with
// the converged matrix gives the derivative part exactly (implicit function
// theorem), so the Jacobian is that of the discrete simulation.
#include "model/spencer/spencer.h"

#include <ceres/jet.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <type_traits>

#include "model/boucwen/family.h"
#include "model/family/state_space.h"
#include "model/spencer/equations.h"

namespace mrid {

namespace {

using namespace spencer;
using Jet = ceres::Jet<double, kParams>;

constexpr double kGamma = 0.29289321881345248;  // 1 − 1/√2

inline double value_of(double t) { return t; }
inline double value_of(const Jet& t) { return t.a; }

// d = M⁻¹·r for the stage matrix M = I − gh·∂f/∂(u, z).
struct StageMatrix {
  double m00, m01, m10, m11, det;
  StageMatrix(const Linearization& L, double gh)
      : m00(1 - gh * L.w_u), m01(-gh * L.w_z), m10(-gh * L.g_u), m11(1 - gh * L.g_z),
        det(m00 * m11 - m01 * m10) {}
  template <class T>
  void solve(const T& r0, const T& r1, T& d0, T& d1) const {
    d0 = (m11 * r0 - m01 * r1) / det;
    d1 = (m00 * r1 - m10 * r0) / det;
  }
};

// Y = base + gh·f(Y) at velocity v; Y holds the initial guess. The |w| kink
// can make plain Newton alternate between its two sides, so steps are
// halved once it has not converged in a few iterations.
template <class T>
void solve_stage(const T* p, const double* pv, const T* base, double v, double gh, T* Y) {
  const double b0 = value_of(base[0]), b1 = value_of(base[1]);
  double y0 = value_of(Y[0]), y1 = value_of(Y[1]);
  for (int it = 0; it < 60; ++it) {
    const Linearization L = linearize(pv, y0, y1, v);
    double d0, d1;
    StageMatrix(L, gh).solve(y0 - b0 - gh * L.w, y1 - b1 - gh * L.g, d0, d1);
    const double damping = it < 8 ? 1.0 : 0.5;
    y0 -= damping * d0;
    y1 -= damping * d1;
    if (std::abs(d0) <= 1e-13 * (1 + std::abs(y0)) && std::abs(d1) <= 1e-13) break;
  }
  if constexpr (std::is_same_v<T, double>) {
    Y[0] = y0;
    Y[1] = y1;
  } else {
    const StageMatrix M(linearize(pv, y0, y1, v), gh);
    const T u(y0), z(y1);
    const T w = relative_velocity(p, u, z, T(v));
    T d0, d1;
    M.solve(u - base[0] - gh * w, z - base[1] - gh * z_rate(p, z, w), d0, d1);
    Y[0] = u - d0;
    Y[1] = z - d1;
  }
}

// One sample interval in ⌈rate·dt⌉ SDIRK steps, ẋ linear across it.
template <class T>
void step_interval(const T* p, const double* pv, T* s, double dt, double v0, double v1, double rate) {
  const int k = std::max(1, static_cast<int>(std::ceil(rate * dt - 1e-9)));
  const double h = dt / k;
  for (int j = 0; j < k; ++j) {
    const double va = v0 + (v1 - v0) * (j + kGamma) / k, vb = v0 + (v1 - v0) * (j + 1.0) / k;
    T Y1[2] = {s[0], s[1]};
    solve_stage(p, pv, s, va, kGamma * h, Y1);
    // f(Y1) = (Y1 − s)/(γh) exactly at the stage solution: no evaluation.
    const double c = (1 - kGamma) / kGamma;
    const T base[2] = {s[0] + c * (Y1[0] - s[0]), s[1] + c * (Y1[1] - s[1])};
    T Y2[2] = {Y1[0], Y1[1]};
    solve_stage(p, pv, base, vb, kGamma * h, Y2);
    s[0] = Y2[0];
    s[1] = Y2[1];
  }
}

template <class T, class Sink>
void run_sdirk(const T* p, const SamplePath& path, double rate, Sink&& sink) {
  double pv[kParams];
  for (int i = 0; i < kParams; ++i) pv[i] = value_of(p[i]);
  T s[2] = {T(0.0), T(0.0)};  // rest: y = x, z = 0
  for (Eigen::Index k = 0; k < path.size; ++k) {
    if (k > 0) step_interval(p, pv, s, path.dt_s, path.v_mm_s[k - 1], path.v_mm_s[k], rate);
    if (k < path.prelude) continue;
    const T w = relative_velocity(p, s[0], s[1], T(path.v_mm_s[k]));
    sink(k - path.prelude, force(p, w, path.x_mm[k], path.v_mm_s[k]));
  }
}

std::vector<ParameterSpec> specs() {
  const double inf = INFINITY;
  auto s = saturation_shape_specs();
  s.push_back({"alpha", "N", 0.0, inf, 3, false, true, "hysteretic force amplitude of the Bouc-Wen element"});
  s.push_back({"c0", "N·s/mm", 0.0, inf, 1, false, true, "viscous damping in parallel with the Bouc-Wen element (high speed)"});
  // c0 + c1 > 0 keeps ẏ defined; c1 is the low-speed roll-off dashpot.
  s.push_back({"c1", "N·s/mm", 1e-3, inf, 1, false, true, "dashpot in series (roll-off at low speed)"});
  s.push_back({"k0", "N/mm", 0.0, inf, 0, false, true, "stiffness in parallel with the Bouc-Wen element"});
  s.push_back({"k1", "N/mm", -inf, inf, 0, false, true, "accumulator stiffness"});
  s.push_back({"f0", "N", -inf, inf, 0, false, false, "force offset −k1·x0"});
  return s;
}

double peak(const double* a, Eigen::Index from, Eigen::Index to, double centre = 0.0) {
  double m = 0.0;
  for (Eigen::Index k = from; k < to; ++k) m = std::max(m, std::abs(a[k] - centre));
  return m;
}

class SpencerFamily final : public Family {
 public:
  explicit SpencerFamily(SpencerIntegration i) : integration_(i), parameters_(specs()) {}

  const std::string& name() const override { return name_; }
  const std::string& summary() const override { return summary_; }
  const std::string& gauge() const override { return gauge_; }
  const std::vector<ParameterSpec>& parameters() const override { return parameters_; }

  void simulate(const double* theta, const SamplePath& path, double* F, double* jacobian) const override {
    if (integration_.method == SpencerIntegration::Method::kCvodes)
      return simulate_spencer_cvodes(theta, path, F, jacobian, integration_.cvodes);
    const double rate = integration_.substep_rate_hz;
    if (!jacobian) return run_sdirk(theta, path, rate, [&](Eigen::Index k, double f) { F[k] = f; });
    std::array<Jet, kParams> th;
    for (int i = 0; i < kParams; ++i) th[i] = Jet(theta[i], i);
    const Eigen::Index n = path.outputs();
    run_sdirk(th.data(), path, rate, [&](Eigen::Index k, const Jet& f) {
      F[k] = f.a;
      for (int i = 0; i < kParams; ++i) jacobian[i * n + k] = f.v[i];
    });
  }

  std::vector<std::vector<double>> start_candidates(const SamplePath& path, const double* force,
                                                    double amplitude_mm) const override;

 private:
  SpencerIntegration integration_;
  std::vector<ParameterSpec> parameters_;
  std::string name_ = "spencer";
  std::string summary_ =
      "F = c1·ẏ + k1·x + f0, ẏ = (α·z + c0·ẋ + k0·(x − y))/(c0 + c1), z Bouc-Wen in ẋ − ẏ "
      "(n = 2, Spencer et al. 1997)";
  std::string gauge_ =
      "z saturation fixed to 1 (A = β + γ, r = (γ − β)/A): α is the hysteretic force amplitude "
      "in N; x0 enters only as f0 = −k1·x0, so the offset is fitted, not x0. k0 and k1 act on "
      "x − y and x, which differ only by the slow drift of y: on a single sine they may be "
      "weakly identified (strongly correlated), as may the c0/c1 split when the stroke never "
      "reaches the low-speed roll-off";
};

// Start values. With c1 → ∞ the internal dashpot locks (ẏ → 0) and the model
// becomes the thesis model F = α·z + c0·ẋ + (k0 + k1)·x + f0, so the thesis
// family's grid starts (A, r, α, c0, stiffness) are mapped over a range of
// c1 around the force-to-speed ratio (where the roll-off shows) and two
// stiffness splits; k1 and f0 are exactly linear (the state does not depend
// on them) and are solved by least squares.
std::vector<std::vector<double>> SpencerFamily::start_candidates(const SamplePath& path,
                                                                 const double* force,
                                                                 double amplitude_mm) const {
  const Eigen::Index n = path.outputs();
  double mean = 0.0;
  for (Eigen::Index k = 0; k < n; ++k) mean += force[k] / std::max<Eigen::Index>(n, 1);
  const double scale = std::max(peak(force, 0, n, mean), 1e-6) /
                       std::max(peak(path.v_mm_s, path.prelude, path.size), 1e-6);
  std::vector<std::vector<double>> grid;
  for (const auto& bw : boucwen_family().start_candidates(path, force, amplitude_mm))
    for (double m : {0.5, 1.0, 2.0, 4.0, 16.0})
      for (double k0 : {0.0, std::max(bw[3], 0.0)})
        grid.push_back({bw[0], bw[1], bw[4], bw[2], m * scale, k0, 0.0, 0.0});
  return linear_grid_starts(*this, path, force, {kK1, kF0}, grid, 4);
}

}  // namespace

const Family& spencer_family() {
  static const SpencerFamily family{SpencerIntegration{}};
  return family;
}

std::unique_ptr<Family> make_spencer_family(const SpencerIntegration& integration) {
  return std::make_unique<SpencerFamily>(integration);
}

}  // namespace mrid
