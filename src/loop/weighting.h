// The ISO 2631-1 W_k frequency weighting (vertical whole-body vibration,
// seated), from the standard's analytic definition: band limiting (2nd-order
// Butterworth high-pass at f1 = 0.4 Hz and low-pass at f2 = 100 Hz), the
// acceleration–velocity transition (f3 = f4 = 12.5 Hz, Q4 = 0.63) and the
// upward step (f5 = 2.37 Hz, Q5 = 0.91, f6 = 3.35 Hz, Q6 = 0.91), gain 1.
// The time-domain filter is that product of four s-domain biquads, each
// discretised by the bilinear transform prewarped at its own corner, so the
// corners are exact at any sample rate and the rest of the curve is warped
// by f_d = (fs/π)·atan(π f/fs): 0.08 % in frequency at 80 Hz for the loop's
// default 5 kHz.
#pragma once
#include <array>
#include <complex>

namespace mrid {

// The weighting's complex response at f_hz (> 0); |wk_response(f)| is the
// weighting factor the standard tabulates (0.482 at 1 Hz, 1.054 at 6.3 Hz).
std::complex<double> wk_response(double f_hz);

// One s-domain biquad (b2 s² + b1 s + b0)/(a2 s² + a1 s + a0) as a
// z-domain section y = (n0 + n1 z⁻¹ + n2 z⁻²)/(1 + d1 z⁻¹ + d2 z⁻²) x.
struct Biquad {
  double n0 = 1, n1 = 0, n2 = 0, d1 = 0, d2 = 0;
  double w1 = 0, w2 = 0;  // direct form II transposed state
  double operator()(double x) {
    const double y = n0 * x + w1;
    w1 = n1 * x - d1 * y + w2;
    w2 = n2 * x - d2 * y;
    return y;
  }
};

// The W_k weighting as a causal filter at `sample_rate_hz` (≥ 1 kHz, so
// that 100 Hz, the band's upper limit, is well inside Nyquist), from rest.
// Feed it an acceleration sample by sample; it returns the weighted one in
// the same unit.
class WkFilter {
 public:
  explicit WkFilter(double sample_rate_hz);
  double operator()(double a);
  void reset();

 private:
  std::array<Biquad, 4> sections_;
};

}  // namespace mrid
