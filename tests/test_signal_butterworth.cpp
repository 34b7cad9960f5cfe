// Butterworth design against MATLAB's butter(2, 0.09), the causal filter against the
// difference equation and the analytic frequency response, filtfilt against the
// MATLAB algorithm and its zero-phase property.
#include <Eigen/QR>
#include <catch2/catch.hpp>
#include <cmath>
#include <complex>
#include <numbers>

#include "core/error.h"
#include "signal/butterworth.h"

using Catch::Matchers::Contains;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kFs = 800.0;      // bench sample rate [Hz]
constexpr double kStrokeHz = 4.0;  // bench stroke frequency [Hz]

// H(e^{jω}) of a biquad, straight from the coefficients.
std::complex<double> response(const mrid::Biquad& f, double frequency_hz, double fs) {
  const std::complex<double> z1 = std::polar(1.0, -2.0 * kPi * frequency_hz / fs);  // z⁻¹
  const std::complex<double> num = f.b[0] + f.b[1] * z1 + f.b[2] * z1 * z1;
  const std::complex<double> den = f.a[0] + f.a[1] * z1 + f.a[2] * z1 * z1;
  return num / den;
}

Eigen::VectorXd sine(Eigen::Index n, double frequency_hz, double fs, double amplitude = 1.0) {
  Eigen::VectorXd y(n);
  for (Eigen::Index k = 0; k < n; ++k) y[k] = amplitude * std::sin(2 * kPi * frequency_hz * k / fs);
  return y;
}

struct SineFit {
  double amplitude;
  double phase;  // y ≈ amplitude · sin(ωt + phase)
};

// Least-squares fit of c_s·sin(ωt) + c_c·cos(ωt) to y[first..].
SineFit fit_sine(const Eigen::VectorXd& y, double frequency_hz, double fs, Eigen::Index first,
                 Eigen::Index count) {
  Eigen::MatrixXd basis(count, 2);
  for (Eigen::Index i = 0; i < count; ++i) {
    const double phase = 2 * kPi * frequency_hz * (first + i) / fs;
    basis(i, 0) = std::sin(phase);
    basis(i, 1) = std::cos(phase);
  }
  const Eigen::Vector2d c = basis.colPivHouseholderQr().solve(y.segment(first, count));
  return {std::hypot(c[0], c[1]), std::atan2(c[1], c[0])};
}

// Direct-form-I difference equation a0·y[k] = Σ b_i x[k−i] − Σ a_i y[k−i]: an
// implementation independent of the transposed form under test.
Eigen::VectorXd difference_equation(const mrid::Biquad& f, const Eigen::VectorXd& x) {
  Eigen::VectorXd y = Eigen::VectorXd::Zero(x.size());
  for (Eigen::Index k = 0; k < x.size(); ++k) {
    double acc = 0.0;
    for (int i = 0; i < 3; ++i) {
      if (k - i < 0) break;
      acc += f.b[i] * x[k - i];
      if (i > 0) acc -= f.a[i] * y[k - i];
    }
    y[k] = acc / f.a[0];
  }
  return y;
}

// MATLAB filtfilt written from its documented steps, but with the steady-state
// initial condition produced by letting the filter settle on a long constant lead-in
// (2000 samples; the poles have |p| = √a2 ≈ 0.82, so the state settles to machine
// precision in ~200) instead of by solving for zi. Independent of the code under test.
Eigen::VectorXd reference_filtfilt(const mrid::Biquad& f, const Eigen::VectorXd& x) {
  const Eigen::Index n = x.size(), pad = 6, lead = 2000;
  Eigen::VectorXd padded(n + 2 * pad);
  for (Eigen::Index i = 1; i <= pad; ++i) {
    padded[pad - i] = 2 * x[0] - x[i];                      // 2·x(1) − x(nfact+1:−1:2)
    padded[n + pad - 1 + i] = 2 * x[n - 1] - x[n - 1 - i];  // 2·x(L) − x(L−1:−1:L−nfact)
  }
  padded.segment(pad, n) = x;
  const auto settled_filter = [&](const Eigen::VectorXd& y) {
    Eigen::VectorXd with_lead(lead + y.size());
    with_lead.head(lead).setConstant(y[0]);
    with_lead.tail(y.size()) = y;
    return Eigen::VectorXd(difference_equation(f, with_lead).tail(y.size()));
  };
  const Eigen::VectorXd forward = settled_filter(padded);
  const Eigen::VectorXd backward = settled_filter(forward.reverse()).reverse();
  return backward.segment(pad, n);
}

}  // namespace

TEST_CASE("butter(2, 0.09) coefficients match MATLAB", "[signal][butterworth]") {
  // 36 Hz at 800 Hz is Wn = 36 / 400 = 0.09. MATLAB prints 8 decimals, so the
  // rounding error of the reference is ≤ 5e-9 < 1e-8.
  const mrid::Biquad f = mrid::design_butterworth_lowpass2(36.0, kFs);
  CHECK(f.b[0] == Approx(0.01658193).margin(1e-8));
  CHECK(f.b[1] == Approx(0.03316386).margin(1e-8));
  CHECK(f.b[2] == Approx(0.01658193).margin(1e-8));
  CHECK(f.a[0] == 1.0);
  CHECK(f.a[1] == Approx(-1.60413018).margin(1e-8));
  CHECK(f.a[2] == Approx(0.67045791).margin(1e-8));
}

TEST_CASE("Butterworth response: unit DC gain, −3 dB at the cut-off, zero at Nyquist",
          "[signal][butterworth]") {
  // Properties that hold exactly for the pre-warped bilinear design; only rounding
  // (~1e-15) separates them from the computed coefficients.
  for (const double fc : {6.0, 36.0, 100.0, 300.0}) {
    const mrid::Biquad f = mrid::design_butterworth_lowpass2(fc, kFs);
    CHECK(std::abs(response(f, 0.0, kFs)) == Approx(1.0).margin(1e-12));
    CHECK(std::abs(response(f, fc, kFs)) == Approx(1.0 / std::sqrt(2.0)).margin(1e-12));
    CHECK(std::abs(response(f, kFs / 2, kFs)) == Approx(0.0).margin(1e-12));
  }
}

TEST_CASE("Butterworth design rejects cut-offs outside (0, fs/2) and bad sample rates",
          "[signal][butterworth]") {
  CHECK_THROWS_WITH(mrid::design_butterworth_lowpass2(0.0, kFs), Contains("cut-off 0 Hz"));
  CHECK_THROWS_WITH(mrid::design_butterworth_lowpass2(-5.0, kFs), Contains("cut-off -5 Hz"));
  CHECK_THROWS_WITH(mrid::design_butterworth_lowpass2(400.0, kFs),
                    Contains("cut-off 400 Hz") && Contains("Nyquist frequency 400 Hz"));
  CHECK_THROWS_WITH(mrid::design_butterworth_lowpass2(500.0, kFs), Contains("cut-off 500 Hz"));
  CHECK_THROWS_AS(mrid::design_butterworth_lowpass2(std::nan(""), kFs), mrid::Error);
  CHECK_THROWS_WITH(mrid::design_butterworth_lowpass2(36.0, 0.0), Contains("sample rate 0 Hz"));
  CHECK_THROWS_WITH(mrid::design_butterworth_lowpass2(36.0, -800.0),
                    Contains("sample rate -800 Hz"));
  CHECK_NOTHROW(mrid::design_butterworth_lowpass2(399.0, kFs));
}

TEST_CASE("filter_causal equals the difference equation with zero initial state",
          "[signal][butterworth]") {
  const mrid::Biquad f = mrid::design_butterworth_lowpass2(36.0, kFs);
  Eigen::VectorXd x(500);
  for (Eigen::Index k = 0; k < x.size(); ++k)
    x[k] = std::sin(0.37 * k) + 0.01 * static_cast<double>((k * k) % 7);
  const Eigen::VectorXd y = mrid::filter_causal(f, x);
  const Eigen::VectorXd expected = difference_equation(f, x);
  REQUIRE(y.size() == x.size());
  // Both forms do the same arithmetic up to reassociation: differences ~1e-15 · |y|.
  CHECK((y - expected).cwiseAbs().maxCoeff() < 1e-12);
  // Impulse response head, by hand from MATLAB's definition.
  Eigen::VectorXd impulse = Eigen::VectorXd::Zero(3);
  impulse[0] = 1.0;
  const Eigen::VectorXd h = mrid::filter_causal(f, impulse);
  CHECK(h[0] == Approx(f.b[0]).epsilon(1e-14));
  CHECK(h[1] == Approx(f.b[1] - f.a[1] * f.b[0]).epsilon(1e-14));
  CHECK(h[2] == Approx(f.b[2] - f.a[1] * h[1] - f.a[2] * h[0]).epsilon(1e-14));
}

TEST_CASE("filter_causal: steady-state phase and gain at 4 Hz equal arg H and |H|",
          "[signal][butterworth]") {
  const mrid::Biquad f = mrid::design_butterworth_lowpass2(36.0, kFs);
  const Eigen::VectorXd x = sine(1600, kStrokeHz, kFs);
  const Eigen::VectorXd y = mrid::filter_causal(f, x);
  // The transient decays like |p|^k = 0.82^k: after 400 samples it is < 1e-30.
  const SineFit fit = fit_sine(y, kStrokeHz, kFs, 400, 1200);
  const std::complex<double> h = response(f, kStrokeHz, kFs);
  INFO("causal phase " << fit.phase << " rad, arg H " << std::arg(h) << " rad");
  CHECK(std::abs(fit.phase - std::arg(h)) < 1e-4);
  CHECK(fit.amplitude == Approx(std::abs(h)).epsilon(1e-9));
  CHECK(fit.phase < -0.1);  // the causal filter really does delay the stroke
}

TEST_CASE("filtfilt: 4 Hz sine has zero phase lag and gain |H|²", "[signal][butterworth]") {
  const mrid::Biquad f = mrid::design_butterworth_lowpass2(36.0, kFs);
  const Eigen::VectorXd x = sine(1600, kStrokeHz, kFs, 4.0);
  const Eigen::VectorXd y = mrid::filtfilt(f, x);
  REQUIRE(y.size() == x.size());
  // Edge transients (from either end) decay like 0.82^k; fit away from both ends.
  const SineFit fit = fit_sine(y, kStrokeHz, kFs, 400, 800);
  const double gain = std::norm(response(f, kStrokeHz, kFs));
  INFO("filtfilt phase " << fit.phase << " rad, gain " << fit.amplitude / 4.0 << " vs |H|² "
                         << gain);
  CHECK(std::abs(fit.phase) < 1e-4);
  CHECK(fit.amplitude / 4.0 == Approx(gain).epsilon(1e-9));
}

TEST_CASE("filtfilt follows MATLAB's padding and steady-state initial conditions",
          "[signal][butterworth]") {
  const mrid::Biquad f = mrid::design_butterworth_lowpass2(36.0, kFs);
  // A record that starts and ends off zero with a slope, so the padding and zi matter.
  Eigen::VectorXd x(300);
  for (Eigen::Index k = 0; k < x.size(); ++k) {
    const double t = k / kFs;
    x[k] = 3.0 + 4.0 * std::sin(2 * kPi * kStrokeHz * t + 0.7) + 0.5 * std::cos(2 * kPi * 50.0 * t);
  }
  const Eigen::VectorXd y = mrid::filtfilt(f, x);
  const Eigen::VectorXd expected = reference_filtfilt(f, x);
  // The settled lead-in reproduces zi to rounding, so only ~1e-14 differences remain.
  CHECK((y - expected).cwiseAbs().maxCoeff() < 1e-11);

  // The shortest accepted input, 7 samples (padding reads x[1..6]).
  const Eigen::VectorXd shortest = x.head(7);
  CHECK((mrid::filtfilt(f, shortest) - reference_filtfilt(f, shortest)).cwiseAbs().maxCoeff() <
        1e-11);
}

TEST_CASE("filtfilt passes a constant unchanged, edges included", "[signal][butterworth]") {
  const mrid::Biquad f = mrid::design_butterworth_lowpass2(36.0, kFs);
  for (const double level : {0.0, 1.0, -2224.0, 12.5}) {
    const Eigen::VectorXd x = Eigen::VectorXd::Constant(200, level);
    const Eigen::VectorXd y = mrid::filtfilt(f, x);
    // Steady-state zi makes the filter start settled; DC gain is 1 to ~1e-16.
    CHECK((y.array() - level).abs().maxCoeff() <= 1e-12 * std::max(1.0, std::abs(level)));
  }
}

TEST_CASE("filtfilt rejects inputs shorter than its edge padding", "[signal][butterworth]") {
  const mrid::Biquad f = mrid::design_butterworth_lowpass2(36.0, kFs);
  CHECK_THROWS_WITH(mrid::filtfilt(f, Eigen::VectorXd::Ones(6)),
                    Contains("6 samples") && Contains("at least 7"));
  CHECK_THROWS_WITH(mrid::filtfilt(f, Eigen::VectorXd(0)), Contains("0 samples"));
  CHECK(mrid::filter_causal(f, Eigen::VectorXd(0)).size() == 0);
}
