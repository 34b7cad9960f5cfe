#include "model/boucwen/boucwen.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "core/error.h"
#include "core/parallel.h"

namespace mrid {

namespace {
constexpr double kTwoPi = 2.0 * M_PI;
// Largest RK4 step in units of the local stiffness: h·λ = 0.5 keeps the
// relative error per step near (0.5)^5/120 ≈ 3e-4 of the (decaying) deviation
// from saturation; tests check the result against CVODE.
constexpr double kStiffnessStep = 0.5;

bool is_two(double n) { return n == 2.0; }
}  // namespace

int rk4_substeps(const HysteresisShape& s, double max_abs_dx) {
  // |∂(dz/dx)/∂z| = n·|β ± γ|·|z|^(n−1) (loading / unloading), and on a
  // steady loop |z| ≤ z_saturation; 10 % margin for iterates between steady states.
  const double zsat = z_saturation(s);
  const double zmax = 1.1 * (std::isfinite(zsat) ? zsat : 1.0);
  const double stiffness = s.n * std::max(std::abs(s.beta + s.gamma), std::abs(s.beta - s.gamma)) *
                           std::pow(zmax, s.n - 1.0);
  const double steps = std::ceil(max_abs_dx * stiffness / kStiffnessStep);
  if (!std::isfinite(steps)) return 64;
  return static_cast<int>(std::clamp(steps, 1.0, 4096.0));
}

Eigen::VectorXd simulate_z(const HysteresisShape& s, const Eigen::VectorXd& x, double z0,
                           int substeps) {
  Eigen::VectorXd z(x.size());
  if (x.size() == 0) return z;
  integrate_z_along_path<double>(x.data(), x.size(), substeps, s.gamma, s.beta, s.A, s.n,
                                 is_two(s.n), z0, z.data());
  return z;
}

Eigen::VectorXd simulate_force(const BoucWenParams& p, const Eigen::VectorXd& x,
                               const Eigen::VectorXd& v, double z0, int substeps) {
  const Eigen::VectorXd z = simulate_z(shape_of(p), x, z0, substeps);
  return (p.c0 * v + p.k0 * x + p.alpha * z).array() + p.f0;
}

namespace {

// z on the periodic steady state at phase 0 of x = X sin φ: repeat whole
// cycles from z = 0 until the state returns to itself.
double periodic_start_state(const HysteresisShape& s, const Eigen::VectorXd& x_cycle,
                            int substeps) {
  Eigen::VectorXd z(x_cycle.size());
  double z0 = 0.0;
  for (int cycle = 0; cycle < 200; ++cycle) {
    integrate_z_along_path<double>(x_cycle.data(), x_cycle.size(), substeps, s.gamma, s.beta,
                                   s.A, s.n, is_two(s.n), z0, z.data());
    const double z1 = z[z.size() - 1];
    if (std::abs(z1 - z0) <= 1e-13 * std::max(1.0, std::abs(z1))) return z1;
    z0 = z1;
  }
  return z0;  // slowly converging shapes: 200 cycles is as steady as a bench gets
}

Eigen::VectorXd stroke_x(const Stroke& stroke, const Eigen::VectorXd& phase) {
  return stroke.amplitude_mm * phase.array().sin();
}

}  // namespace

SteadyLoop steady_state_loop(const BoucWenParams& p, const Stroke& stroke,
                             int samples_per_cycle) {
  if (samples_per_cycle < 8) throw Error("steady_state_loop: need at least 8 samples per cycle");
  const HysteresisShape s = shape_of(p);
  const double omega = kTwoPi * stroke.frequency_hz;
  // Closed cycle (N + 1 points, last = first) for the periodicity iteration.
  const Eigen::VectorXd phase_closed =
      Eigen::VectorXd::LinSpaced(samples_per_cycle + 1, 0.0, kTwoPi);
  const Eigen::VectorXd x_closed = stroke_x(stroke, phase_closed);
  const double dx_max = stroke.amplitude_mm * kTwoPi / samples_per_cycle;
  const int substeps = rk4_substeps(s, dx_max);
  const double z0 = periodic_start_state(s, x_closed, substeps);

  SteadyLoop loop;
  const Eigen::VectorXd phase = phase_closed.head(samples_per_cycle);
  loop.t_s = phase / omega;
  loop.x_mm = x_closed.head(samples_per_cycle);
  loop.v_mm_s = stroke.amplitude_mm * omega * phase.array().cos();
  loop.a_mm_s2 = -stroke.amplitude_mm * omega * omega * phase.array().sin();
  loop.z = simulate_z(s, loop.x_mm, z0, substeps);
  loop.force_n = (p.c0 * loop.v_mm_s + p.k0 * loop.x_mm + p.alpha * loop.z).array() + p.f0;
  return loop;
}

namespace {

// Phase on the steady loop where velocity is v: decelerating branch
// φ ∈ [0, π] (v falls from +peak to −peak), accelerating φ ∈ [π, 2π].
double branch_phase(double v_over_peak, bool accelerating) {
  const double c = std::acos(std::clamp(v_over_peak, -1.0, 1.0));
  return accelerating ? kTwoPi - c : c;
}

}  // namespace

namespace {

// The phases a steady loop is integrated over: a uniform grid (for accuracy)
// plus every target phase, plus the stroke's turning points so each interval
// has one direction. The same for every shape; `phases` and `x` are empty
// unless a shape with n ≠ 2 uses them (branch_grid's `uniform`).
struct BranchGrid {
  struct Target {
    double phase;
    std::size_t index;
    bool accelerating;
  };
  std::vector<Target> targets;
  std::vector<double> phases;
  Eigen::VectorXd x;
  double dx_max = 0.0;
  std::vector<bool> clamped;
  // For n = 2 the step is exact between any two samples of a monotone
  // stretch, so the targets and the turning points are the whole grid (the
  // uniform points would only repeat the same flow map in pieces).
  std::vector<double> exact_phases;
  Eigen::VectorXd exact_x;
  Eigen::VectorXd turning_x;  // one closed cycle through the turning points only
};

std::vector<double> sorted_unique(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

Eigen::VectorXd x_at(const Stroke& stroke, const std::vector<double>& phases) {
  return stroke_x(stroke, Eigen::Map<const Eigen::VectorXd>(phases.data(),
                                                             static_cast<Eigen::Index>(phases.size())));
}

// `uniform`: whether a shape with n ≠ 2 will use the uniform grid (sorting
// and placing its 8 193 points was ~0.7 of the 3.2 ms the thesis model's
// tables took to build).
BranchGrid branch_grid(const Stroke& stroke, const std::vector<double>& velocities,
                       int max_steps_per_cycle, bool uniform) {
  const double peak = stroke.peak_velocity_mm_s();
  BranchGrid g;
  g.targets.reserve(2 * velocities.size());
  for (std::size_t i = 0; i < velocities.size(); ++i) {
    g.clamped.push_back(std::abs(velocities[i]) > peak);
    for (bool acc : {false, true})
      g.targets.push_back({branch_phase(velocities[i] / peak, acc), i, acc});
  }
  std::vector<double> fixed{0.0, 0.5 * M_PI, 1.5 * M_PI, kTwoPi};
  for (const auto& t : g.targets) fixed.push_back(t.phase);
  g.exact_phases = sorted_unique(fixed);
  g.exact_x = x_at(stroke, g.exact_phases);
  g.turning_x = x_at(stroke, {0.0, 0.5 * M_PI, 1.5 * M_PI, kTwoPi});
  g.dx_max = stroke.amplitude_mm * kTwoPi / max_steps_per_cycle;
  if (!uniform) return g;
  for (int k = 0; k <= max_steps_per_cycle; ++k) fixed.push_back(kTwoPi * k / max_steps_per_cycle);
  g.phases = sorted_unique(std::move(fixed));
  g.x = x_at(stroke, g.phases);
  return g;
}

BranchStates branch_states_on(const BranchGrid& g, const HysteresisShape& s,
                              const std::vector<double>& velocities) {
  const std::size_t m = velocities.size();
  BranchStates out;
  out.velocity_mm_s = velocities;
  out.x_accel_mm.resize(m);
  out.z_accel.resize(m);
  out.x_decel_mm.resize(m);
  out.z_decel.resize(m);
  out.clamped = g.clamped;
  const bool exact = is_two(s.n);
  if (!exact && g.phases.empty()) throw std::logic_error("branch_states_on: no uniform phase grid for n != 2");
  const std::vector<double>& phases = exact ? g.exact_phases : g.phases;
  const Eigen::VectorXd& x = exact ? g.exact_x : g.x;
  const int substeps = rk4_substeps(s, g.dx_max);
  const double z0 = exact ? periodic_start_state(s, g.turning_x, 1)
                          : periodic_start_state(s, x, substeps);
  const Eigen::VectorXd z = simulate_z(s, x, z0, substeps);
  for (const auto& t : g.targets) {
    const auto k = static_cast<Eigen::Index>(
        std::lower_bound(phases.begin(), phases.end(), t.phase) - phases.begin());
    (t.accelerating ? out.x_accel_mm : out.x_decel_mm)[t.index] = x[k];
    (t.accelerating ? out.z_accel : out.z_decel)[t.index] = z[k];
  }
  return out;
}

}  // namespace

BranchStates steady_branch_states(const HysteresisShape& s, const Stroke& stroke,
                                  const std::vector<double>& velocities,
                                  int max_steps_per_cycle) {
  return branch_states_on(branch_grid(stroke, velocities, max_steps_per_cycle, !is_two(s.n)), s, velocities);
}

std::vector<BranchStates> steady_branch_states(const std::vector<HysteresisShape>& shapes,
                                               const Stroke& stroke,
                                               const std::vector<double>& velocities,
                                               int max_steps_per_cycle) {
  const bool uniform = std::any_of(shapes.begin(), shapes.end(), [](const HysteresisShape& s) { return !is_two(s.n); });
  const BranchGrid g = branch_grid(stroke, velocities, max_steps_per_cycle, uniform);
  std::vector<BranchStates> out(shapes.size());
  parallel_for(shapes.size(), thread_count(0, shapes.size()),
               [&](std::size_t i) { out[i] = branch_states_on(g, shapes[i], velocities); });
  return out;
}

}  // namespace mrid
