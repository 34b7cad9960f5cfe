// The path integrator (exact Riccati steps for n = 2, RK4 otherwise) against
// SUNDIALS CVODE, and its automatic-differentiation sensitivities against
// finite differences.
#include <ceres/jet.h>

#include <catch2/catch.hpp>
#include <cmath>

#include "model/boucwen/boucwen.h"
#include "model/boucwen/cvode.h"

using namespace mrid;

namespace {

const HysteresisShape kThesisShape{2.0915, -0.4165, 31.7313, 2.0};

// 4 mm, 4 Hz stroke sampled at `fs` for `cycles` cycles.
Eigen::VectorXd stroke_samples(double fs, double cycles, Eigen::VectorXd* t_out = nullptr) {
  const auto n = static_cast<Eigen::Index>(std::lround(cycles * fs / 4.0)) + 1;
  Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(n, 0.0, (n - 1) / fs);
  if (t_out) *t_out = t;
  return 4.0 * (2 * M_PI * 4.0 * t.array()).sin();
}

double cvode_velocity(double t) { return 4.0 * 2 * M_PI * 4.0 * std::cos(2 * M_PI * 4.0 * t); }

}  // namespace

TEST_CASE("exact n = 2 path integration agrees with CVODE on the bench stroke") {
  // Sampled finely (20 kHz) the piecewise-linear path is the sine to within
  // Aω²h²/8 ≈ 3e-6 mm, so the two integrations must agree to ~1e-5 in z
  // (z saturates at 4.35): the difference left is CVODE's tolerance.
  Eigen::VectorXd t;
  const Eigen::VectorXd x = stroke_samples(20000.0, 3.0, &t);
  const Eigen::VectorXd z_path = simulate_z(kThesisShape, x, 0.0, 1);
  const Eigen::VectorXd z_cvode = integrate_z_cvode(kThesisShape, cvode_velocity, t, 0.0);
  CHECK((z_path - z_cvode).cwiseAbs().maxCoeff() < 2e-5);
}

TEST_CASE("RK4 path integration (n != 2 code path) converges to the exact n = 2 result") {
  // Same path at the bench's 800 Hz; force the RK4 branch with n_is_two = false
  // and n = 2. RK4 at h·λ ≤ 0.5 has a relative error ~(0.5)^5/120 per step of
  // the deviation from saturation: expect ≪ 1e-3 in z.
  const Eigen::VectorXd x = stroke_samples(800.0, 3.0);
  const Eigen::VectorXd exact = simulate_z(kThesisShape, x, 0.0, 1);
  const int substeps = rk4_substeps(kThesisShape, 4.0 * 2 * M_PI * 4.0 / 800.0);
  Eigen::VectorXd rk4(x.size());
  integrate_z_along_path<double>(x.data(), x.size(), substeps, kThesisShape.gamma,
                                 kThesisShape.beta, kThesisShape.A, 2.0, false, 0.0, rk4.data());
  CHECK((rk4 - exact).cwiseAbs().maxCoeff() < 1e-3);
}

TEST_CASE("an exact n = 2 step towards z = 0 longer than tan's period still crosses zero") {
  // β − γ < 0 (a fitted shape of a real damper): on the branch moving z
  // towards 0, dz/dx = A + |β − γ|·z² and t = tan(k·h)/k with k = √(A|β − γ|)
  // = 22 /mm. A 0.087 mm sample step (k·h = 1.9 > π/2) passes tan's pole; z
  // crosses 0 after 0.0007 mm and must end on the other branch near −0.2, not
  // at +48 (seen when `mrid validate` predicted a faster stroke).
  const HysteresisShape s{64.10198978919863, -60.17874934825393, 3.9232404409446935, 2.0};
  const double x[] = {1.587074070, 1.500354511};
  double exact[2], rk4[2];
  integrate_z_along_path<double>(x, 2, 1, s.gamma, s.beta, s.A, 2.0, true, 0.062935, exact);
  integrate_z_along_path<double>(x, 2, 20000, s.gamma, s.beta, s.A, 2.0, false, 0.062935, rk4);
  CHECK(rk4[1] < 0.0);
  CHECK(exact[1] == Approx(rk4[1]).margin(1e-6));
}

TEST_CASE("general-n RK4 integration agrees with CVODE for n = 1.5") {
  HysteresisShape s = kThesisShape;
  s.n = 1.5;
  Eigen::VectorXd t;
  const Eigen::VectorXd x = stroke_samples(8000.0, 2.0, &t);
  const int substeps = rk4_substeps(s, 4.0 * 2 * M_PI * 4.0 / 8000.0);
  const Eigen::VectorXd z_path = simulate_z(s, x, 0.0, substeps);
  const Eigen::VectorXd z_cvode = integrate_z_cvode(s, cvode_velocity, t, 0.0);
  // Path sampling error ~Aω²h²/8 ≈ 4e-5 mm times dz/dx ≤ A: allow 2e-3.
  CHECK((z_path - z_cvode).cwiseAbs().maxCoeff() < 2e-3);
}

TEST_CASE("Jet sensitivities of z match central finite differences") {
  const Eigen::VectorXd x = stroke_samples(800.0, 2.0);
  using J = ceres::Jet<double, 3>;
  std::vector<J> z(x.size());
  const J g(kThesisShape.gamma, 0), b(kThesisShape.beta, 1), A(kThesisShape.A, 2);
  integrate_z_along_path<J>(x.data(), x.size(), 1, g, b, A, J(2.0), true, J(0.0), z.data());
  for (int k = 0; k < 3; ++k) {
    // Central differences with h = 1e-6·|θ|: truncation ~h², round-off ~1e-16/h.
    double theta[3] = {kThesisShape.gamma, kThesisShape.beta, kThesisShape.A};
    const double h = 1e-6 * std::abs(theta[k]);
    theta[k] += h;
    const Eigen::VectorXd zp = simulate_z({theta[0], theta[1], theta[2], 2.0}, x, 0.0, 1);
    theta[k] -= 2 * h;
    const Eigen::VectorXd zm = simulate_z({theta[0], theta[1], theta[2], 2.0}, x, 0.0, 1);
    double worst = 0.0, scale = 0.0;
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      const double fd = (zp[i] - zm[i]) / (2 * h);
      worst = std::max(worst, std::abs(fd - z[i].v[k]));
      scale = std::max(scale, std::abs(fd));
    }
    INFO("parameter " << k);
    CHECK(worst <= 1e-5 * scale + 1e-9);
  }
}

TEST_CASE("steady-state loop is periodic and saturates at z_sat on a long stroke") {
  BoucWenParams p{2.0915, -0.4165, 31.7313, 2.3264, 0.67, 56.97, -29.483, 2.0};
  const SteadyLoop loop = steady_state_loop(p, Stroke{}, 2000);
  // Closed form: after a monotone 8 mm stroke z is tanh(√(A(β+γ))·8)·z_sat ≈ z_sat.
  CHECK(loop.z.maxCoeff() == Approx(z_saturation(kThesisShape)).epsilon(1e-6));
  // At x = 0 on the rising stroke (phase 0) F = c0·v_peak + α·z + f0.
  const double v_peak = Stroke{}.peak_velocity_mm_s();
  CHECK(loop.force_n[0] == Approx(p.c0 * v_peak + p.alpha * loop.z[0] + p.f0).margin(1e-9));
}

// The uniform phase grid is built only where a shape with n ≠ 2 needs it:
// a general-n shape must get it, alone or among n = 2 shapes.
TEST_CASE("branch states of a general-n shape follow its steady loop, alone or with n = 2 shapes") {
  const Stroke stroke;
  const double peak = stroke.peak_velocity_mm_s();
  const std::vector<double> v = {-0.9 * peak, -10.0, 0.0, 35.0, 0.99 * peak};
  HysteresisShape general = kThesisShape;
  general.n = 1.5;
  const BranchStates alone = steady_branch_states(general, stroke, v);
  BoucWenParams p{general.gamma, general.beta, general.A, 0, 0, 1, 0, general.n};
  const SteadyLoop loop = steady_state_loop(p, stroke, 200000);
  for (std::size_t i = 0; i < v.size(); ++i) {
    const auto kd = static_cast<Eigen::Index>(std::lround(std::acos(v[i] / peak) / (2 * M_PI) * 200000)) % 200000;
    // As for n = 2 below: one loop sample apart, |Δz| ≤ A·|Δx| ≈ 4e-3.
    CHECK(alone.z_decel[i] == Approx(loop.z[kd]).margin(5e-3));
  }
  const std::vector<BranchStates> mixed = steady_branch_states({kThesisShape, general}, stroke, v);
  const BranchStates two = steady_branch_states(kThesisShape, stroke, v);
  for (std::size_t i = 0; i < v.size(); ++i) {
    CHECK(mixed[0].z_decel[i] == two.z_decel[i]);
    CHECK(mixed[0].z_accel[i] == two.z_accel[i]);
    CHECK(mixed[1].z_decel[i] == alone.z_decel[i]);
    CHECK(mixed[1].z_accel[i] == alone.z_accel[i]);
  }
}

TEST_CASE("branch states match the steady loop at the same phase") {
  const Stroke stroke;
  const double peak = stroke.peak_velocity_mm_s();
  const std::vector<double> v = {-0.9 * peak, -10.0, 0.0, 35.0, 0.99 * peak, 1.2 * peak};
  const BranchStates b = steady_branch_states(kThesisShape, stroke, v);
  BoucWenParams p{kThesisShape.gamma, kThesisShape.beta, kThesisShape.A, 0, 0, 1, 0, 2};
  const SteadyLoop loop = steady_state_loop(p, stroke, 200000);
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double vc = std::clamp(v[i], -peak, peak);
    // Decelerating branch: phase acos(v/peak) ∈ [0, π]; nearest of 200 000 loop samples.
    const double phase_d = std::acos(vc / peak);
    const auto kd = static_cast<Eigen::Index>(std::lround(phase_d / (2 * M_PI) * 200000)) % 200000;
    // One loop sample is 2π/200000 rad: |Δz| ≤ A·|Δx| ≈ 31.7·4·3e-5 ≈ 4e-3.
    CHECK(b.z_decel[i] == Approx(loop.z[kd]).margin(5e-3));
    CHECK(b.x_decel_mm[i] == Approx(4.0 * std::sin(phase_d)).margin(1e-12));
    const double phase_a = 2 * M_PI - phase_d;
    CHECK(b.x_accel_mm[i] == Approx(4.0 * std::sin(phase_a)).margin(1e-12));
    CHECK(b.clamped[i] == (std::abs(v[i]) > peak));
  }
}
