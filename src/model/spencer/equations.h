// The Spencer et al. (1997) modified Bouc-Wen model in mrid's saturation
// gauge, written once for the CVODES reference (double) and the fixed-step
// integrator (double and ceres::Jet).
//
// States: u = x − y (the stretch of the Bouc-Wen element above the internal
// dashpot c1) and z. With u instead of y the rest state is (0, 0) for any
// starting displacement, and the state equation needs only ẋ, not x:
//   w = u̇ = ẋ − ẏ = (c1·ẋ − α·z − k0·u) / (c0 + c1)
//   ż = −γ|w|·z|z| − β·w·z² + A·w,   γ = A(1+r)/2, β = A(1−r)/2
//   F = c1·ẏ + k1·(x − x0) = c1·(ẋ − w) + k1·x + f0
#pragma once
#include <cmath>

namespace mrid::spencer {

// Parameter order of the family (fit.json, manifest).
enum Param { kA = 0, kR, kAlpha, kC0, kC1, kK0, kK1, kF0, kParams };

template <class T>
T relative_velocity(const T* p, const T& u, const T& z, const T& v) {
  return (p[kC1] * v - p[kAlpha] * z - p[kK0] * u) / (p[kC0] + p[kC1]);
}

template <class T>
T z_rate(const T* p, const T& z, const T& w) {
  using std::abs;
  const T gamma = T(0.5) * p[kA] * (T(1.0) + p[kR]), beta = T(0.5) * p[kA] * (T(1.0) - p[kR]);
  return -gamma * abs(w) * z * abs(z) - beta * w * z * z + p[kA] * w;
}

template <class T>
T force(const T* p, const T& w, double x, double v) {
  return p[kC1] * (T(v) - w) + p[kK1] * T(x) + p[kF0];
}

// ∂(u̇, ż)/∂(u, z) and the partial derivatives the sensitivity equations
// need, at one point (double only: CVODES and the Newton iterations).
struct Linearization {
  double w, g;              // u̇ and ż
  double w_u, w_z;          // ∂w/∂u, ∂w/∂z
  double g_w;               // ∂ż/∂w (one-sided at w = 0: the |w| kink)
  double g_u, g_z;          // total ∂ż/∂u, ∂ż/∂z
  double w_p[kParams];      // ∂w/∂θ at fixed (u, z)
  double g_p[kParams];      // ∂ż/∂θ at fixed (u, z), through w included
};

// θ's combinations the state equation uses, computed once per parameter set:
// the Newton iterations then divide only by their 2×2 determinant.
struct Coefficients {
  double A, gamma, beta;          // z's equation
  double inv_d, c1_d, alpha_d, k0_d;  // 1/(c0 + c1) and c1, α, k0 over it
  explicit Coefficients(const double* p)
      : A(p[kA]), gamma(0.5 * p[kA] * (1 + p[kR])), beta(0.5 * p[kA] * (1 - p[kR])),
        inv_d(1.0 / (p[kC0] + p[kC1])), c1_d(p[kC1] * inv_d), alpha_d(p[kAlpha] * inv_d), k0_d(p[kK0] * inv_d) {}
};

// Only (u̇, ż) and ∂(u̇, ż)/∂(u, z): what Newton's iterations need.
inline Linearization linearize_state(const Coefficients& c, double u, double z, double v) {
  Linearization L{};  // parameter partials zero: linearize() fills the non-zero ones
  L.w = c.c1_d * v - c.alpha_d * z - c.k0_d * u;
  const double sw = L.w >= 0 ? 1.0 : -1.0, az = std::abs(z), aw = std::abs(L.w);
  L.g = -c.gamma * aw * z * az - c.beta * L.w * z * z + c.A * L.w;
  L.w_u = -c.k0_d;
  L.w_z = -c.alpha_d;
  L.g_w = c.A - c.beta * z * z - c.gamma * sw * z * az;
  L.g_u = L.g_w * L.w_u;
  L.g_z = L.g_w * L.w_z - 2.0 * c.gamma * aw * az - 2.0 * c.beta * L.w * z;
  return L;
}

inline Linearization linearize(const double* p, const Coefficients& c, double u, double z, double v) {
  Linearization L = linearize_state(c, u, z, v);
  L.w_p[kAlpha] = -z * c.inv_d;
  L.w_p[kC0] = -L.w * c.inv_d;
  L.w_p[kC1] = (v - L.w) * c.inv_d;
  L.w_p[kK0] = -u * c.inv_d;
  for (int i = 0; i < kParams; ++i) L.g_p[i] = L.g_w * L.w_p[i];
  const double az = std::abs(z), zz = z * az, aw = std::abs(L.w);
  L.g_p[kA] += L.g / p[kA];  // ż is proportional to A at fixed w and r
  L.g_p[kR] += -0.5 * c.A * aw * zz + 0.5 * c.A * L.w * z * z;
  return L;
}

inline Linearization linearize(const double* p, double u, double z, double v) {
  return linearize(p, Coefficients(p), u, z, v);
}

}  // namespace mrid::spencer
