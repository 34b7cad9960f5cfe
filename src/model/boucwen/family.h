// The Bouc-Wen hysteretic state in mrid's saturation gauge, shared by the
// families built on it (boucwen, boucwen-tanh, boucwen-power).
#pragma once
#include <algorithm>
#include <vector>

#include "model/boucwen/boucwen.h"
#include "model/family/family.h"
#include "model/family/interval.h"

namespace mrid {

// z over one interval of displacement change dx, n = 2, with γ = A(1+r)/2,
// β = A(1−r)/2 (z saturates at 1): the exact Riccati step of boucwen.h.
template <class T>
void boucwen_z_step(const T& A, const T& r, T& z, double dx) {
  if (dx == 0.0) return;
  const T gamma = T(0.5) * A * (T(1.0) + r), beta = T(0.5) * A * (T(1.0) - r);
  z = detail::riccati_step(z, dx, dx > 0 ? 1.0 : -1.0, gamma, beta, A);
}

// z over a sample interval: turned where the velocity changes sign inside
// it (turning_point), otherwise one step over its displacement.
template <class T>
void boucwen_z_interval(const T& A, const T& r, T& z, const Interval& iv) {
  double x_turn;
  if (turning_point(iv, x_turn)) {
    boucwen_z_step(A, r, z, x_turn - iv.x0_mm);
    boucwen_z_step(A, r, z, iv.x1_mm - x_turn);
  } else {
    boucwen_z_step(A, r, z, iv.x1_mm - iv.x0_mm);
  }
}

// The steady loop of a saturation-gauge family M (θ[0] = A, θ[1] = r, z its
// only state) at the stroke's branch points (Family::exact_steady_branches):
// z from the thesis model's exact periodic branch states, F from M's force.
template <class M>
void saturation_steady_branches(const std::vector<std::vector<double>>& thetas, const Stroke& stroke,
                                const std::vector<double>& velocities, std::vector<double>& accel,
                                std::vector<double>& decel) {
  std::vector<HysteresisShape> shapes;
  shapes.reserve(thetas.size());
  for (const auto& th : thetas) shapes.push_back(saturation_shape(th[0], th[1]));
  const std::vector<BranchStates> s = steady_branch_states(shapes, stroke, velocities);
  const double peak = stroke.peak_velocity_mm_s();
  const std::size_t nv = velocities.size();
  accel.resize(thetas.size() * nv);
  decel.resize(thetas.size() * nv);
  for (std::size_t i = 0; i < thetas.size(); ++i)
    for (std::size_t j = 0; j < nv; ++j) {
      const double v = std::clamp(velocities[j], -peak, peak);
      accel[i * nv + j] = M::force(thetas[i].data(), &s[i].z_accel[j], s[i].x_accel_mm[j], v);
      decel[i * nv + j] = M::force(thetas[i].data(), &s[i].z_decel[j], s[i].x_decel_mm[j], v);
    }
}

// The state of a saturation-gauge family M (θ[0] = A, θ[1] = r): z from
// rest, stepped exactly, and its steady loop in closed form. M derives from
// SaturationZ<M> and adds kParams and its force.
template <class M>
struct SaturationZ {
  static constexpr int kStates = 1;
  static constexpr int kStateParams = 2;  // z depends on A and r alone
  static std::vector<std::string> state_names() { return {"z"}; }
  template <class T>
  static void rest(const T*, T* s) { s[0] = T(0.0); }
  template <class T>
  static void step(const T* p, T* s, const Interval& iv) {
    boucwen_z_interval(p[0], p[1], s[0], iv);
  }
  static void steady_branches(const std::vector<std::vector<double>>& thetas, const Stroke& stroke,
                              const std::vector<double>& velocities, std::vector<double>& accel,
                              std::vector<double>& decel) {
    saturation_steady_branches<M>(thetas, stroke, velocities, accel, decel);
  }
};

// Specs of A (log link, cubic in I) and r (shared), the first two parameters
// of every saturation-gauge family.
std::vector<ParameterSpec> saturation_shape_specs();

// Start grid over (A, r) for a stroke of half range `amplitude_mm`; the other
// `parameters` − 2 entries are zero.
std::vector<std::vector<double>> saturation_shape_grid(double amplitude_mm, int parameters);

const Family& boucwen_family();

}  // namespace mrid
