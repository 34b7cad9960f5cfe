// 2nd-order Butterworth low-pass and the two ways of applying it: the seed's
// causal `filter(b,a,x)` and MATLAB-style zero-phase `filtfilt`.
#pragma once
#include <Eigen/Core>
#include <array>

namespace mrid {

struct Biquad {
  std::array<double, 3> b{};  // numerator, b[0] + b[1] z^-1 + b[2] z^-2
  std::array<double, 3> a{};  // denominator, a[0] == 1
};

// Same coefficients as MATLAB's butter(2, cutoff_hz / (sample_rate_hz / 2))
// (bilinear transform with frequency pre-warping).
Biquad design_butterworth_lowpass2(double cutoff_hz, double sample_rate_hz);

// MATLAB filter(b, a, x) with zero initial state: delays the signal.
Eigen::VectorXd filter_causal(const Biquad& f, const Eigen::VectorXd& x);

// MATLAB filtfilt(b, a, x): odd reflection padding of 3*(order) samples at each end,
// steady-state initial conditions, forward then backward pass. Zero phase.
Eigen::VectorXd filtfilt(const Biquad& f, const Eigen::VectorXd& x);

}  // namespace mrid
