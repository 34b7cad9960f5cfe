// The model-family interface: every registered family's Jacobian against
// finite differences, the stateless tanh model against its closed form, the
// thesis model as a family against CVODE, and per-run fits recovering known
// parameters.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "fit/family_fit.h"
#include "model/boucwen/cvode.h"
#include "model/boucwen/family.h"
#include "model/family/family.h"
#include "model/family/shared_least_squares.h"
#include "model/spencer/spencer.h"

using namespace mrid;

namespace {

struct Sine {
  Eigen::VectorXd t, x, v;
};

Sine sine(double fs, double cycles, double f_hz = 4.0, double X = 4.0) {
  const auto n = static_cast<Eigen::Index>(std::lround(cycles * fs / f_hz)) + 1;
  Sine s;
  s.t = Eigen::VectorXd::LinSpaced(n, 0.0, (n - 1) / fs);
  const double w = 2 * M_PI * f_hz;
  s.x = X * (w * s.t.array()).sin();
  s.v = X * w * (w * s.t.array()).cos();
  return s;
}

SamplePath path_of(const Sine& s, Eigen::Index prelude = 0) {
  return {s.x.data(), s.v.data(), s.x.size(), prelude, s.t[1] - s.t[0]};
}

// Plausible parameters of each family for the bench (forces of a few hundred N).
std::vector<double> typical(const Family& f) {
  if (f.name() == "boucwen") return {1.2, 0.3, 2.3, 1.5, 150.0, -20.0};
  if (f.name() == "boucwen-tanh") return {1.2, 0.3, 1.5, 1.5, 120.0, 60.0, 8.0, -20.0};
  if (f.name() == "boucwen-power") return {1.2, 0.3, 1.5, 0.6, 1.5, 120.0, 60.0, 8.0, -20.0};
  if (f.name() == "tanh") return {1.8, 1.2, 180.0, 0.08, 0.4, -15.0};
  // Spencer et al. 1997 at 1 V in mrid's units and gauge, with a wider z
  // transition (A 5 /mm instead of 47) so the 4 mm bench stroke shows it.
  if (f.name() == "spencer") return {5.0, 0.0, 537.7, 2.45, 28.6, 4.69, 0.5, -71.5};
  FAIL("no typical parameters for family " << f.name());
  return {};
}

}  // namespace

TEST_CASE("every family's Jacobian agrees with central finite differences") {
  const Sine s = sine(1000.0, 1.5);
  const SamplePath p = path_of(s, 100);
  for (const Family* f : model_families()) {
    INFO(f->name());
    std::vector<double> theta = typical(*f);
    REQUIRE(static_cast<int>(theta.size()) == f->parameter_count());
    const Eigen::Index n = p.outputs();
    Eigen::VectorXd F(n);
    Eigen::MatrixXd J(n, f->parameter_count());
    f->simulate(theta.data(), p, F.data(), J.data());
    REQUIRE(F.allFinite());
    for (int j = 0; j < f->parameter_count(); ++j) {
      INFO(f->parameters()[j].name);
      // Relative step 1e-6: truncation ~1e-12·θ²·F''' and rounding ~1e-16·F/1e-6,
      // both far below the 1e-5 of the force scale (hundreds of N) checked.
      const double h = 1e-6 * std::max(1.0, std::abs(theta[j]));
      std::vector<double> up = theta, dn = theta;
      up[j] += h;
      dn[j] -= h;
      const Eigen::VectorXd fd = (simulate_force(*f, up, p) - simulate_force(*f, dn, p)) / (2 * h);
      const double scale = std::max(1.0, fd.cwiseAbs().maxCoeff());
      CHECK((fd - J.col(j)).cwiseAbs().maxCoeff() < 1e-5 * scale);
    }
  }
}

TEST_CASE("the tanh family is the closed-form Kwok model") {
  const Family* f = find_family("tanh");
  REQUIRE(f);
  const Sine s = sine(500.0, 1.0);
  const std::vector<double> th = typical(*f);
  const Eigen::VectorXd F = simulate_force(*f, th, path_of(s));
  for (Eigen::Index k = 0; k < s.x.size(); ++k) {
    const double sx = s.x[k] > 0 ? 1.0 : (s.x[k] < 0 ? -1.0 : 0.0);
    const double ref = th[0] * s.v[k] + th[1] * s.x[k] + th[2] * std::tanh(th[3] * s.v[k] + th[4] * sx) + th[5];
    CHECK(F[k] == Approx(ref).margin(1e-9));
  }
}

TEST_CASE("boucwen-power is boucwen-tanh at m = 1 and bends only its viscous term otherwise") {
  const Family* power = find_family("boucwen-power");
  const Family* tanh = find_family("boucwen-tanh");
  REQUIRE(power);
  REQUIRE(tanh);
  REQUIRE(power->nested() == tanh);
  const Sine s = sine(500.0, 1.0);
  const std::vector<double> th = typical(*tanh);
  const std::vector<double> embedded = power->embed(th);
  REQUIRE(static_cast<int>(embedded.size()) == power->parameter_count());
  const Eigen::VectorXd F_tanh = simulate_force(*tanh, th, path_of(s));
  const Eigen::VectorXd F_one = simulate_force(*power, embedded, path_of(s));
  CHECK((F_one - F_tanh).cwiseAbs().maxCoeff() < 1e-9 * F_tanh.cwiseAbs().maxCoeff());
  // m ≠ 1 changes the force by the viscous term alone (z does not depend on
  // it): c0·ẋ·((ẋ² + v0²)/100²)^((m−1)/2) in place of c0·ẋ.
  std::vector<double> bent = embedded;
  bent[3] = 0.6;
  const Eigen::VectorXd F_bent = simulate_force(*power, bent, path_of(s));
  const double c0 = th[2], v0 = th[6];
  for (Eigen::Index k = 0; k < s.x.size(); ++k) {
    const double v = s.v[k];
    const double viscous = c0 * v * std::pow((v * v + v0 * v0) / 1e4, -0.2);
    CHECK(F_bent[k] - F_tanh[k] == Approx(viscous - c0 * v).margin(1e-9));
  }
}

TEST_CASE("the thesis model as a family agrees with the CVODE reference") {
  // 20 kHz: the piecewise-linear path is the sine to ~3e-6 mm, so z agrees
  // with CVODE's time integration to its tolerance, ~1e-5 (see test_model_boucwen).
  const Sine s = sine(20000.0, 2.0);
  const std::vector<double> th = typical(boucwen_family());
  const double A = th[0], r = th[1];
  const HysteresisShape shape{0.5 * A * (1 + r), 0.5 * A * (1 - r), A, 2.0};
  const Eigen::VectorXd z = integrate_z_cvode(
      shape, [](double t) { return 4.0 * 2 * M_PI * 4.0 * std::cos(2 * M_PI * 4.0 * t); }, s.t, 0.0);
  const Eigen::VectorXd F = simulate_force(boucwen_family(), th, path_of(s));
  const Eigen::VectorXd ref =
      (th[2] * s.v.array() + th[3] * s.x.array() + th[4] * z.array() + th[5]).matrix();
  CHECK((F - ref).cwiseAbs().maxCoeff() < 1e-5 * th[4] + 1e-9);
}

namespace {

// A conditioned run of `family` at θ along an ideal 4 Hz, 4 mm stroke at 1 kHz
// for 3 s, white noise of sigma N on the force.
ConditionedRun family_run(const Family& family, const std::vector<double>& theta, double sigma,
                          unsigned seed) {
  const Sine s = sine(1000.0, 12.0);
  ConditionedRun r;
  r.file = "synthetic-" + family.name();
  r.sample_rate_hz = 1000.0;
  r.x_mm = s.x;
  r.v_mm_s = s.v;
  r.a_mm_s2 = Eigen::VectorXd::Zero(s.x.size());
  r.force_raw_n = simulate_force(family, theta, path_of(s));
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  for (Eigen::Index k = 0; k < r.force_raw_n.size(); ++k) r.force_raw_n[k] += noise(rng);
  r.force_n = r.force_raw_n;
  r.stroke_frequency_hz = 4.0;
  r.stroke_amplitude_mm = 4.0;
  r.span = {250, 2500, 10};
  return r;
}

}  // namespace

TEST_CASE("per-run fits of every family recover the parameters they were made with") {
  for (const Family* f : model_families()) {
    INFO(f->name());
    const std::vector<double> truth = typical(*f);
    // 3 N of noise on ~300 N over 2500 samples: parameter errors of a few
    // standard errors are ≪ 2 % for the well-identified ones (checked as
    // within 4 standard errors and 2 %, whichever is larger).
    const ConditionedRun run = family_run(*f, truth, 3.0, 7);
    const FamilyRunFit fit = fit_family_run(*f, run, {});
    CHECK(fit.converged);
    CHECK(fit.rmse_n < 3.3);
    for (int j = 0; j < f->parameter_count(); ++j) {
      INFO(f->parameters()[j].name << " fitted " << fit.value[j] << " ± " << fit.std_error[j]
                                   << " truth " << truth[j]);
      CHECK(std::abs(fit.value[j] - truth[j]) <
            std::max(4 * fit.std_error[j], 0.02 * std::abs(truth[j])));
    }
  }
}

TEST_CASE("a Spencer fit that reuses its trial points' Jacobians ends where one without them does") {
  // spencer_family() computes the Jacobian with each trial point and reuses
  // it once the step is accepted (Family::cheap_jacobian); the Jet variant
  // evaluates trial points without it, as Ceres asks. Their Jacobians agree
  // to rounding (test_model_spencer), so both fits must reach the same
  // optimum. Both stop at a relative cost change of 1e-10: on a cost of
  // n·σ²/2 (2500 samples, 3 N) that allows parameter offsets of ~5e-4
  // standard errors; 1e-2 leaves a margin of 20.
  const Family& cached = spencer_family();
  SpencerIntegration jets;
  jets.explicit_sensitivities = false;
  const auto plain = make_spencer_family(jets);
  REQUIRE(cached.cheap_jacobian());
  REQUIRE_FALSE(plain->cheap_jacobian());
  const ConditionedRun run = family_run(cached, typical(cached), 3.0, 11);
  const FamilyRunFit a = fit_family_run(cached, run, {});
  const FamilyRunFit b = fit_family_run(*plain, run, {});
  REQUIRE(a.converged);
  REQUIRE(b.converged);
  for (int j = 0; j < cached.parameter_count(); ++j) {
    INFO(cached.parameters()[j].name << ": " << a.value[j] << " and " << b.value[j] << " ± " << a.std_error[j]);
    CHECK(std::abs(a.value[j] - b.value[j]) <= 1e-2 * a.std_error[j]);
  }
}

TEST_CASE("at 13 samples per cycle the thesis model as a family follows every reversal") {
  // 2 mm at 15 Hz sampled at 200 Hz (a sweep's top on a 200 Hz DAQ): the
  // reversals fall inside sample intervals, where a straight line from
  // sample to sample misses the extreme by up to X(1 − cos(πf/fs)) =
  // 0.055 mm. The reference is CVODE's time integration of z along the
  // exact velocity; the family's step turns at the velocity's zero.
  const double fs = 200.0, f = 15.0, X = 2.0, w = 2 * M_PI * f;
  const Sine s = sine(fs, 6.0, f, X);
  const std::vector<double> th = {30.0, 0.3, 2.3, 1.5, 400.0, 0.0};  // α·A = 12 000 N/mm near reversal
  const double A = th[0], r = th[1];
  const HysteresisShape shape{0.5 * A * (1 + r), 0.5 * A * (1 - r), A, 2.0};
  const Eigen::VectorXd z_ref =
      integrate_z_cvode(shape, [&](double t) { return X * w * std::cos(w * t); }, s.t, 0.0);
  const Eigen::VectorXd ref = (th[2] * s.v.array() + th[3] * s.x.array() + th[4] * z_ref.array()).matrix();
  const Eigen::VectorXd F = simulate_force(boucwen_family(), th, path_of(s));
  // The straight-line path, for scale: z stepped exactly from sample to sample.
  Eigen::VectorXd straight(s.x.size());
  double z = 0.0;
  for (Eigen::Index k = 0; k < s.x.size(); ++k) {
    if (k > 0) boucwen_z_step(A, r, z, s.x[k] - s.x[k - 1]);
    straight[k] = th[2] * s.v[k] + th[3] * s.x[k] + th[4] * z;
  }
  const Eigen::Index skip = s.x.size() / 3;  // after the start-up cycles
  auto rms = [&](const Eigen::VectorXd& e) { return std::sqrt(e.tail(e.size() - skip).squaredNorm() / (e.size() - skip)); };
  const double peak = ref.cwiseAbs().maxCoeff();
  const double turned = rms(F - ref), linear = rms(straight - ref);
  INFO("RMS error / peak: turning point " << 100 * turned / peak << " %, straight line " << 100 * linear / peak << " %");
  // Measured: 0.18 % against 9.4 % of peak; what is left is the velocity
  // taken linear in time around the turn.
  CHECK(turned < 0.1 * linear);
  CHECK(turned < 0.01 * peak);
}

TEST_CASE("least squares with shared columns agrees with a QR of the whole matrix") {
  // Columns of very different scales (as z ∈ [−1, 1], w in mm/s, x in mm
  // and 1 in a start search) and a known solution plus noise.
  std::mt19937 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::Index n = 2000;
  Eigen::MatrixXd B(n, 3), Z(n, 2);
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / n;
    B.row(k) << 150.0 * std::sin(40 * t) + normal(rng), 2.0 * t, 1.0;
    Z.row(k) << std::tanh(3 * std::cos(25 * t)), 1e-3 * normal(rng);
  }
  const Eigen::VectorXd truth = (Eigen::VectorXd(5) << 300.0, 2e4, 0.8, -12.0, 45.0).finished();
  Eigen::MatrixXd X(n, 5);
  X << Z, B;
  Eigen::VectorXd F = X * truth;
  for (Eigen::Index k = 0; k < n; ++k) F[k] += 3.0 * normal(rng);
  const mrid::SharedColumnsLeastSquares shared(B, F);

  SECTION("full rank") {
    Eigen::VectorXd c;
    const double ssr = shared.solve(Z, c);
    const Eigen::VectorXd reference = X.colPivHouseholderQr().solve(F);
    const double reference_ssr = (X * reference - F).squaredNorm();
    // The scaled normal equations' condition here is ~10 (nearly
    // uncorrelated columns), so both solutions agree to ~1e-13 of each
    // coefficient's own scale; 1e-9 leaves room without hiding a wrong block.
    for (Eigen::Index i = 0; i < 5; ++i) CHECK(c[i] == Approx(reference[i]).epsilon(1e-9));
    // |F|² ≈ 1e8 and the ssr ≈ 1.8e4: the expansion's error ~κ·1e-16·|F|²
    // is ~1e-7 absolute.
    CHECK(ssr == Approx(reference_ssr).epsilon(1e-9));
  }
  SECTION("an exact fit: the residual summed, not cancelled") {
    const Eigen::VectorXd exact = X * truth;
    const mrid::SharedColumnsLeastSquares noiseless(B, exact);
    Eigen::VectorXd c;
    const double ssr = noiseless.solve(Z, c);
    // |F|² − 2cᵀg + cᵀGc would leave ~1e-16·|F|² ≈ 1e-8 of rounding, of
    // either sign (a negative one clamped to 0); summed, the residual is c's
    // own rounding, ~(1e-16·|F|)² ≈ 1e-23.
    CHECK(ssr > 0.0);
    CHECK(ssr < 1e-20 * exact.squaredNorm());
    for (Eigen::Index i = 0; i < 5; ++i) CHECK(c[i] == Approx(truth[i]).epsilon(1e-8));
  }
  SECTION("a zero column: rank deficient, the same residual") {
    Eigen::MatrixXd Z0 = Z;
    Z0.col(1).setZero();
    Eigen::MatrixXd X0(n, 5);
    X0 << Z0, B;
    Eigen::VectorXd c;
    const double ssr = shared.solve(Z0, c);
    const double reference_ssr = (X0 * X0.colPivHouseholderQr().solve(F) - F).squaredNorm();
    REQUIRE(c.allFinite());
    CHECK(ssr == Approx(reference_ssr).epsilon(1e-9));
    CHECK((X0 * c - F).squaredNorm() == Approx(reference_ssr).epsilon(1e-9));
  }
}
