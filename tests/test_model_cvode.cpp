// CVODE reference integrator against closed-form solutions of the Bouc-Wen
// state. Along a monotone path the time form reduces to dz/dx = A − β|z|^n −
// γ·sgn(ẋ)·z|z|^(n−1), which for n = 2 splits into two Riccati equations:
//   sgn(ẋ)·z ≥ 0 (loading):   dz/dx = A − (β+γ) z²  →  tanh solution
//   sgn(ẋ)·z < 0 (unloading): dz/dx = A + (γ−β) z²  →  tan solution
// The thesis's shared values have β+γ > 0 and γ−β > 0, so both apply.
#include <catch2/catch.hpp>

#include <cmath>
#include <stdexcept>

#include "core/error.h"
#include "model/boucwen/cvode.h"

namespace {

const mrid::HysteresisShape kThesis{2.0915, -0.4165, 31.7313, 2.0};

// rtol 1e-10 on |z| ≤ 4.35 with a few thousand steps keeps the global error
// near 1e-9; 1e-8 leaves margin while still catching any wrong sign or term
// (those give errors of order 1).
constexpr double kTol = 1e-8;

double loading_z(const mrid::HysteresisShape& s, double distance_mm) {
  const double zs = std::sqrt(s.A / (s.beta + s.gamma));
  const double k = std::sqrt(s.A * (s.beta + s.gamma));
  return zs * std::tanh(k * distance_mm);
}

// z after travelling `distance_mm` (≥ 0) against a positive z0 — i.e. reversed
// direction: first the tan branch down to z = 0, then the loading (tanh)
// branch with opposite sign.
double reversal_z(const mrid::HysteresisShape& s, double z0, double distance_mm) {
  const double m = s.gamma - s.beta;
  const double root = std::sqrt(s.A * m);
  const double theta0 = std::atan(z0 * std::sqrt(m / s.A));
  const double distance_to_zero = theta0 / root;
  if (distance_mm <= distance_to_zero)
    return std::sqrt(s.A / m) * std::tan(theta0 - root * distance_mm);
  return -loading_z(s, distance_mm - distance_to_zero);
}

Eigen::VectorXd sample_times(double duration_s, double rate_hz) {
  const auto n = static_cast<Eigen::Index>(std::llround(duration_s * rate_hz)) + 1;
  Eigen::VectorXd t(n);
  for (Eigen::Index k = 0; k < n; ++k) t[k] = static_cast<double>(k) / rate_hz;
  return t;
}

}  // namespace

TEST_CASE("CVODE z matches the tanh solution on a constant positive velocity") {
  const double v = 100.0;  // mm/s: the bench's peak velocity
  const auto t = sample_times(0.05, 800.0);
  const auto z = mrid::integrate_z_cvode(kThesis, [v](double) { return v; }, t, 0.0);
  for (Eigen::Index k = 0; k < t.size(); ++k) REQUIRE(z[k] == Approx(loading_z(kThesis, v * t[k])).margin(kTol));
  // The stroke is long enough to saturate: the check covers the whole curve.
  CHECK(z[t.size() - 1] == Approx(mrid::z_saturation(kThesis)).margin(kTol));
}

TEST_CASE("CVODE z is odd in the velocity when starting from zero") {
  const double v = -60.0;
  const auto t = sample_times(0.05, 1000.0);
  const auto z = mrid::integrate_z_cvode(kThesis, [v](double) { return v; }, t, 0.0);
  for (Eigen::Index k = 0; k < t.size(); ++k)
    REQUIRE(z[k] == Approx(-loading_z(kThesis, -v * t[k])).margin(kTol));
}

TEST_CASE("CVODE z follows the tan branch and then the tanh branch after a reversal") {
  const double v = -80.0;
  const double z0 = 0.9 * mrid::z_saturation(kThesis);
  const auto t = sample_times(0.05, 800.0);
  const auto z = mrid::integrate_z_cvode(kThesis, [v](double) { return v; }, t, z0);
  bool crossed_zero = false;
  for (Eigen::Index k = 0; k < t.size(); ++k) {
    REQUIRE(z[k] == Approx(reversal_z(kThesis, z0, -v * t[k])).margin(kTol));
    crossed_zero = crossed_zero || z[k] < 0.0;
  }
  CHECK(crossed_zero);  // both branches were exercised
}

TEST_CASE("CVODE z over the first half cycle of the sinusoidal bench stroke") {
  // x = X sin(ωt): up-stroke from x = 0 is a loading branch in x, then after
  // the turn at x = X the path reverses and travels X − x(t) back.
  const mrid::Stroke stroke{4.0, 4.0};
  const double w = 2.0 * M_PI * stroke.frequency_hz;
  const double X = stroke.amplitude_mm;
  const auto t = sample_times(0.5 / stroke.frequency_hz, 800.0);
  const auto z = mrid::integrate_z_cvode(
      kThesis, [&](double s) { return X * w * std::cos(w * s); }, t, 0.0);
  const double quarter = 0.25 / stroke.frequency_hz;
  const double z_turn = loading_z(kThesis, X);
  for (Eigen::Index k = 0; k < t.size(); ++k) {
    const double x = X * std::sin(w * t[k]);
    const double expected = t[k] <= quarter ? loading_z(kThesis, x) : reversal_z(kThesis, z_turn, X - x);
    REQUIRE(z[k] == Approx(expected).margin(kTol));
  }
}

TEST_CASE("CVODE z for n = 1 matches the exponential solution") {
  // n = 1, z ≥ 0, ẋ > 0: dz/dx = A − (β+γ) z → z = A/(β+γ)·(1 − e^{−(β+γ)x}).
  // Exercises the general-n (pow) path of the right-hand side.
  const mrid::HysteresisShape s{2.0, 0.5, 10.0, 1.0};
  const double v = 50.0;
  const auto t = sample_times(0.04, 800.0);
  const auto z = mrid::integrate_z_cvode(s, [v](double) { return v; }, t, 0.0);
  for (Eigen::Index k = 0; k < t.size(); ++k) {
    const double expected = s.A / (s.beta + s.gamma) * (1.0 - std::exp(-(s.beta + s.gamma) * v * t[k]));
    REQUIRE(z[k] == Approx(expected).margin(kTol));
  }
}

TEST_CASE("CVODE rejects output times that are not ascending") {
  Eigen::VectorXd t(3);
  t << 0.0, 0.2, 0.1;
  REQUIRE_THROWS_WITH(mrid::integrate_z_cvode(kThesis, [](double) { return 1.0; }, t, 0.0),
                      Catch::Contains("strictly ascending") && Catch::Contains("times[2]"));
  REQUIRE_THROWS_AS(mrid::integrate_z_cvode(kThesis, [](double) { return 1.0; }, Eigen::VectorXd(), 0.0),
                    mrid::Error);
}

TEST_CASE("CVODE failures become mrid::Error naming the flag") {
  mrid::CvodeOptions tight;
  tight.max_steps = 5;  // far too few for 0.1 s at a 6e-5 s step cap
  const auto t = sample_times(0.1, 800.0);
  REQUIRE_THROWS_WITH(mrid::integrate_z_cvode(kThesis, [](double) { return 100.0; }, t, 0.0, tight),
                      Catch::Contains("CV_TOO_MUCH_WORK"));
}

TEST_CASE("Exceptions from the velocity function propagate unchanged") {
  const auto t = sample_times(0.01, 800.0);
  auto failing = [](double s) -> double {
    if (s > 0.005) throw std::runtime_error("velocity trace ended");
    return 10.0;
  };
  REQUIRE_THROWS_WITH(mrid::integrate_z_cvode(kThesis, failing, t, 0.0), "velocity trace ended");
}
