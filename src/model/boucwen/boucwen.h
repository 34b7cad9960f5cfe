// The simple Bouc-Wen MR-damper model of the seed (eq. 2.6/2.7), units mm, mm/s, N:
//
//   F  = c0·ẋ + k0·x + α·z + f0
//   ż  = −γ·|ẋ|·z·|z|^(n−1) − β·ẋ·|z|^n + A·ẋ
//
// Dividing ż by ẋ shows that z depends on the displacement path only
// (rate independence): dz/dx = A − β|z|^n − γ·sgn(ẋ)·z|z|^(n−1).
// mrid integrates z along the sampled displacement with that form, so the
// same code serves measured traces, ideal strokes and automatic differentiation
// (T = double or ceres::Jet). model/cvode.h integrates the time form with
// SUNDIALS CVODE as an independent reference.
#pragma once
#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "model/family/stroke.h"

namespace mrid {

struct BoucWenParams {
  double gamma = 0.0;  // [mm^-n]
  double beta = 0.0;   // [mm^-n]
  double A = 1.0;      // [-]
  double c0 = 0.0;     // [N·s/mm]
  double k0 = 0.0;     // [N/mm]
  double alpha = 0.0;  // [N per unit z]
  double f0 = 0.0;     // [N]
  double n = 2.0;      // [-]
};

// The parameters z depends on.
struct HysteresisShape {
  double gamma = 0.0, beta = 0.0, A = 1.0, n = 2.0;
};

inline HysteresisShape shape_of(const BoucWenParams& p) { return {p.gamma, p.beta, p.A, p.n}; }

// The shape of mrid's saturation gauge (A, r = (γ − β)/A): γ = A(1+r)/2,
// β = A(1−r)/2, so z saturates at 1.
inline HysteresisShape saturation_shape(double A, double r, double n = 2.0) {
  return {0.5 * A * (1.0 + r), 0.5 * A * (1.0 - r), A, n};
}

// Saturation value of z on a monotone stroke: (A / (β + γ))^(1/n). Requires β + γ > 0.
inline double z_saturation(const HysteresisShape& s) {
  return std::pow(s.A / (s.beta + s.gamma), 1.0 / s.n);
}

inline double bouc_wen_force(const BoucWenParams& p, double x, double v, double z) {
  return p.c0 * v + p.k0 * x + p.alpha * z + p.f0;
}

// |z|^n and z|z|^(n-1) with the n = 2 case exact and free of pow (and of
// log|z| in derivatives at z = 0).
template <typename T>
inline T dz_dx(const T& z, double direction, const T& gamma, const T& beta, const T& A,
               const T& n, bool n_is_two) {
  using std::abs;
  using std::pow;
  if (n_is_two) {
    const T az = abs(z);
    return A - beta * z * z - gamma * direction * z * az;
  }
  const T az = abs(z);
  if (az < T(1e-300)) return A;
  const T azn = pow(az, n);
  return A - beta * azn - gamma * direction * (z / az) * azn;
}

// n = 2, one interval of constant direction: with c = β + γ·sgn(ẋ)·sgn(z)
// fixed, dz/dx = A − c·z² is a Riccati equation with the exact solution
//   z(h) = (z0 + A·t) / (1 + c·t·z0),  t = tanh(√(Ac)·h)/√(Ac)   (Ac > 0)
//                                      t = tan(√(−Ac)·h)/√(−Ac)  (Ac < 0)
// (t → h as Ac → 0). When z changes sign inside the interval, c changes
// there: the step is split at the zero crossing. Exact for a displacement
// that is linear between samples, so no substeps and no step-size error.
namespace detail {

template <typename T>
T riccati_t(const T& q, const T& h) {
  using std::abs;
  using std::sqrt;
  using std::tan;
  using std::tanh;
  const T qh2 = q * h * h;
  if (abs(qh2) < T(1e-8)) return h * (T(1.0) - qh2 / 3.0);
  if (q > T(0.0)) {
    const T k = sqrt(q);
    return tanh(k * h) / k;
  }
  const T k = sqrt(-q);
  return tan(k * h) / k;
}

// Signed h* between 0 and h where z reaches 0 (solves t(h*) = −z0/A).
template <typename T>
T riccati_zero_crossing(const T& z0, const T& A, const T& q) {
  using std::abs;
  using std::atan;
  using std::log;
  using std::sqrt;
  const T u = -z0 / A;
  if (abs(q * u * u) < T(1e-12)) return u;
  if (q > T(0.0)) {
    const T y = sqrt(q) * u;  // atanh(y) / √q
    return T(0.5) * log((T(1.0) + y) / (T(1.0) - y)) / sqrt(q);
  }
  return atan(sqrt(-q) * u) / sqrt(-q);
}

template <typename T>
T riccati_step(const T& z0, double h, double dir, const T& gamma, const T& beta, const T& A) {
  const double sz = z0 > T(0.0) ? 1.0 : (z0 < T(0.0) ? -1.0 : dir);
  const T c = beta + gamma * (dir * sz);
  const T q = A * c;
  const T t = riccati_t(q, T(h));
  const T z1 = (z0 + A * t) / (T(1.0) + c * t * z0);
  bool crossed = (sz > 0 && z1 < T(0.0)) || (sz < 0 && z1 > T(0.0));
  // Moving towards 0 (dir·sz < 0) with c < 0, z reaches 0 before t's pole at
  // √(−q)·|h| = π/2; a longer step wraps tan's sign and z1 looks uncrossed.
  using std::sqrt;
  if (!crossed && dir * sz < 0 && q < T(0.0) && sqrt(-q) * std::abs(h) >= T(M_PI / 2))
    crossed = true;
  if (!crossed || z0 == T(0.0)) return z1;
  // Beyond the crossing z starts again from 0 on the other branch's c.
  const T hs = riccati_zero_crossing(z0, A, q);
  const T c2 = beta - gamma * (dir * sz);
  return A * riccati_t(T(A * c2), T(T(h) - hs));
}

}  // namespace detail

// Integrates z along a displacement path sampled at x[0..N-1] (linear between
// samples), from z0 at x[0]. For n = 2 each interval is solved exactly
// (detail::riccati_step); otherwise with `substeps` classical RK4 steps.
// Calls sink(k, z_k) for k = 0 … N−1, so callers keep only what they need
// (the fitter, ∂z/∂θ over the span). The direction sgn(ẋ) is that of each interval.
template <typename T, typename Sink>
void integrate_z_along_path_to(const double* x, Eigen::Index N, int substeps, const T& gamma,
                               const T& beta, const T& A, const T& n, bool n_is_two, const T& z0,
                               Sink&& sink) {
  if (N <= 0) return;
  sink(Eigen::Index{0}, z0);
  T zk = z0;
  for (Eigen::Index k = 0; k + 1 < N; ++k) {
    const double dx_total = x[k + 1] - x[k];
    const double dir = dx_total > 0 ? 1.0 : (dx_total < 0 ? -1.0 : 0.0);
    if (dir != 0.0 && n_is_two) {
      zk = detail::riccati_step(zk, dx_total, dir, gamma, beta, A);
    } else if (dir != 0.0) {
      const double h = dx_total / substeps;
      for (int s = 0; s < substeps; ++s) {
        const T k1 = dz_dx(zk, dir, gamma, beta, A, n, n_is_two);
        const T k2 = dz_dx(T(zk + 0.5 * h * k1), dir, gamma, beta, A, n, n_is_two);
        const T k3 = dz_dx(T(zk + 0.5 * h * k2), dir, gamma, beta, A, n, n_is_two);
        const T k4 = dz_dx(T(zk + h * k3), dir, gamma, beta, A, n, n_is_two);
        zk = zk + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
      }
    }
    sink(k + 1, zk);
  }
}

// The same, writing z[0..N-1].
template <typename T>
void integrate_z_along_path(const double* x, Eigen::Index N, int substeps, const T& gamma,
                            const T& beta, const T& A, const T& n, bool n_is_two, const T& z0,
                            T* z) {
  integrate_z_along_path_to(x, N, substeps, gamma, beta, A, n, n_is_two, z0,
                            [z](Eigen::Index k, const T& zk) { z[k] = zk; });
}


// RK4 substeps per sample interval (n ≠ 2) so that |∂(dz/dx)/∂z|·|Δx|/substeps ≤ 0.5
// wherever a steady loop takes z (|z| ≤ z_saturation): well inside RK4's
// stability region and accurate to ≪ 0.1 % of the hysteretic force.
int rk4_substeps(const HysteresisShape& shape, double max_abs_dx);

// z along a displacement path with the double-precision integrator above.
Eigen::VectorXd simulate_z(const HysteresisShape& shape, const Eigen::VectorXd& x_mm, double z0,
                           int substeps);

// Force along a measured path: z from the path, then F = c0·v + k0·x + α·z + f0.
Eigen::VectorXd simulate_force(const BoucWenParams& p, const Eigen::VectorXd& x_mm,
                               const Eigen::VectorXd& v_mm_s, double z0, int substeps);

// One cycle of the periodic steady state under an ideal stroke, sampled at
// phases φ_k = 2π k / samples_per_cycle (t = φ / (2π f)).
struct SteadyLoop {
  Eigen::VectorXd t_s, x_mm, v_mm_s, a_mm_s2, z, force_n;
};
SteadyLoop steady_state_loop(const BoucWenParams& p, const Stroke& stroke,
                             int samples_per_cycle = 2000);

// State (x, z) of the steady-state loop where it passes through velocity v on
// the accelerating branch (ẍ > 0, x < 0) and on the decelerating branch
// (ẍ ≤ 0). Velocities beyond the stroke's peak are clamped to the peak
// (`clamped` says which). z depends only on the shape, so one call serves every
// current of a model whose α and k0 alone vary with current.
struct BranchStates {
  std::vector<double> velocity_mm_s;
  std::vector<double> x_accel_mm, z_accel, x_decel_mm, z_decel;
  std::vector<bool> clamped;
};
BranchStates steady_branch_states(const HysteresisShape& shape, const Stroke& stroke,
                                  const std::vector<double>& velocities_mm_s,
                                  int max_steps_per_cycle = 8192);

// The same for several shapes (one per grid current of a model whose shape
// varies with current): the phase grid is built once, the shapes are
// integrated in parallel (one thread per core).
std::vector<BranchStates> steady_branch_states(const std::vector<HysteresisShape>& shapes,
                                               const Stroke& stroke,
                                               const std::vector<double>& velocities_mm_s,
                                               int max_steps_per_cycle = 8192);

}  // namespace mrid
