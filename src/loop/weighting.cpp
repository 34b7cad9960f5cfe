#include "loop/weighting.h"

#include <cmath>
#include <numbers>
#include <string>

#include "core/error.h"

namespace mrid {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// ISO 2631-1 Table 3, W_k: frequencies in Hz.
constexpr double kF1 = 0.4, kF2 = 100.0, kF3 = 12.5, kF4 = 12.5, kQ4 = 0.63;
constexpr double kF5 = 2.37, kQ5 = 0.91, kF6 = 3.35, kQ6 = 0.91;
const double kQ1 = 1.0 / std::sqrt(2.0), kQ2 = kQ1;

// s-domain coefficients {b2, b1, b0, a2, a1, a0} and the frequency [rad/s]
// the bilinear transform is prewarped at.
struct AnalogBiquad {
  double b2, b1, b0, a2, a1, a0, warp_rad_s;
};

std::array<AnalogBiquad, 4> analog_sections() {
  const double w1 = kTwoPi * kF1, w2 = kTwoPi * kF2, w3 = kTwoPi * kF3, w4 = kTwoPi * kF4;
  const double w5 = kTwoPi * kF5, w6 = kTwoPi * kF6;
  return {{
      // High-pass s²/(s² + ω1 s/Q1 + ω1²).
      {1.0, 0.0, 0.0, 1.0, w1 / kQ1, w1 * w1, w1},
      // Low-pass ω2²/(s² + ω2 s/Q2 + ω2²).
      {0.0, 0.0, w2 * w2, 1.0, w2 / kQ2, w2 * w2, w2},
      // a-v transition (1 + s/ω3)/(1 + s/(Q4 ω4) + s²/ω4²), scaled by ω4².
      {0.0, w4 * w4 / w3, w4 * w4, 1.0, w4 / kQ4, w4 * w4, w4},
      // Upward step (s² + ω5 s/Q5 + ω5²)/(s² + ω6 s/Q6 + ω6²): gain
      // (f5/f6)² ≈ 0.5 below, 1 above (the band where W_k is flat).
      {1.0, w5 / kQ5, w5 * w5, 1.0, w6 / kQ6, w6 * w6, std::sqrt(w5 * w6)},
  }};
}

std::complex<double> analog_response(const AnalogBiquad& q, double w) {
  const std::complex<double> s(0.0, w);
  return (q.b2 * s * s + q.b1 * s + q.b0) / (q.a2 * s * s + q.a1 * s + q.a0);
}

// Bilinear transform s = K (1 − z⁻¹)/(1 + z⁻¹), K = ω_p / tan(ω_p T/2).
Biquad discretise(const AnalogBiquad& q, double sample_rate_hz) {
  const double K = q.warp_rad_s / std::tan(q.warp_rad_s / (2.0 * sample_rate_hz));
  const double K2 = K * K;
  const double n0 = q.b2 * K2 + q.b1 * K + q.b0, n1 = 2.0 * (q.b0 - q.b2 * K2), n2 = q.b2 * K2 - q.b1 * K + q.b0;
  const double d0 = q.a2 * K2 + q.a1 * K + q.a0, d1 = 2.0 * (q.a0 - q.a2 * K2), d2 = q.a2 * K2 - q.a1 * K + q.a0;
  Biquad b;
  b.n0 = n0 / d0;
  b.n1 = n1 / d0;
  b.n2 = n2 / d0;
  b.d1 = d1 / d0;
  b.d2 = d2 / d0;
  return b;
}

}  // namespace

std::complex<double> wk_response(double f_hz) {
  std::complex<double> h = 1.0;
  for (const AnalogBiquad& q : analog_sections()) h *= analog_response(q, kTwoPi * f_hz);
  return h;
}

WkFilter::WkFilter(double sample_rate_hz) {
  if (!(sample_rate_hz >= 1000.0) || !std::isfinite(sample_rate_hz))
    throw Error("W_k filter: the sample rate must be at least 1000 Hz (got " + std::to_string(sample_rate_hz) +
                " Hz); the weighting extends to 100 Hz");
  const auto analog = analog_sections();
  for (std::size_t k = 0; k < analog.size(); ++k) sections_[k] = discretise(analog[k], sample_rate_hz);
}

double WkFilter::operator()(double a) {
  for (Biquad& b : sections_) a = b(a);
  return a;
}

void WkFilter::reset() {
  for (Biquad& b : sections_) b.w1 = b.w2 = 0.0;
}

}  // namespace mrid
