#include "signal/butterworth.h"

#include <cmath>
#include <numbers>
#include <sstream>

#include "core/error.h"

namespace mrid {

namespace {

// 3 × (filter length − 1): MATLAB filtfilt's edge padding for a biquad.
constexpr Eigen::Index kFiltfiltPadding = 6;

using State = std::array<double, 2>;

// Direct form II transposed, MATLAB filter(b, a, x, zi). `a` is normalised by a[0]
// first, as MATLAB does; `state` is the initial condition.
Eigen::VectorXd run_df2t(const Biquad& f, const Eigen::VectorXd& x, State state) {
  const double a0 = f.a[0];
  if (a0 == 0.0 || !std::isfinite(a0)) {
    throw Error("filter: leading denominator coefficient a[0] must be finite and non-zero");
  }
  const double b0 = f.b[0] / a0, b1 = f.b[1] / a0, b2 = f.b[2] / a0;
  const double a1 = f.a[1] / a0, a2 = f.a[2] / a0;
  Eigen::VectorXd y(x.size());
  for (Eigen::Index k = 0; k < x.size(); ++k) {
    const double xk = x[k];
    const double yk = b0 * xk + state[0];
    state[0] = b1 * xk - a1 * yk + state[1];
    state[1] = b2 * xk - a2 * yk;
    y[k] = yk;
  }
  return y;
}

// Filter state that a unit step reaches in steady state, MATLAB filtfilt's zi:
//   (I − [−a(2:3) [1;0]]) \ (b(2:3) − b(1)·a(2:3)).
// For a biquad the 2×2 system [[1+a1, −1], [a2, 1]]·z = r solves in closed form
// (add the rows to eliminate z1).
State unit_step_steady_state(const Biquad& f) {
  const double a0 = f.a[0];
  const double b0 = f.b[0] / a0, b1 = f.b[1] / a0, b2 = f.b[2] / a0;
  const double a1 = f.a[1] / a0, a2 = f.a[2] / a0;
  const double r0 = b1 - b0 * a1;
  const double r1 = b2 - b0 * a2;
  const double denominator = 1.0 + a1 + a2;  // A(z = 1): zero only for a pole at DC
  if (denominator == 0.0) {
    throw Error("filtfilt: the filter has a pole at z = 1, so it has no step steady state");
  }
  const double z0 = (r0 + r1) / denominator;
  return {z0, r1 - a2 * z0};
}

State scaled(const State& s, double factor) { return {s[0] * factor, s[1] * factor}; }

Eigen::VectorXd reversed(const Eigen::VectorXd& x) { return x.reverse(); }

// [2·x0 − x(6..1), x, 2·x_end − x(end−1..end−6)]: odd reflection about the end
// samples keeps value and slope continuous, so the filter sees no step.
Eigen::VectorXd pad_odd_reflection(const Eigen::VectorXd& x) {
  const Eigen::Index n = x.size(), p = kFiltfiltPadding;
  Eigen::VectorXd padded(n + 2 * p);
  for (Eigen::Index i = 0; i < p; ++i) {
    padded[i] = 2.0 * x[0] - x[p - i];
    padded[n + p + i] = 2.0 * x[n - 1] - x[n - 2 - i];
  }
  padded.segment(p, n) = x;
  return padded;
}

std::string format_hz(double value) {
  std::ostringstream out;
  out << value << " Hz";
  return out.str();
}

}  // namespace

Biquad design_butterworth_lowpass2(double cutoff_hz, double sample_rate_hz) {
  if (!std::isfinite(sample_rate_hz) || sample_rate_hz <= 0.0) {
    throw Error("Butterworth low-pass: sample rate " + format_hz(sample_rate_hz) +
                " must be finite and positive");
  }
  const double nyquist_hz = sample_rate_hz / 2.0;
  if (!std::isfinite(cutoff_hz) || cutoff_hz <= 0.0 || cutoff_hz >= nyquist_hz) {
    throw Error("Butterworth low-pass: cut-off " + format_hz(cutoff_hz) +
                " must lie strictly between 0 and the Nyquist frequency " + format_hz(nyquist_hz) +
                " (sample rate " + format_hz(sample_rate_hz) + ")");
  }
  // Analog prototype 1 / (s² + √2·s + 1) at the pre-warped cut-off
  // K = tan(π·Wn/2), Wn = fc / (fs/2), so the digital filter's −3 dB point lands
  // exactly on fc. The bilinear substitution s = (1 − z⁻¹)/(1 + z⁻¹)/K, multiplied
  // through by K²(1 + z⁻¹)², gives
  //   H(z) = K²(1 + 2z⁻¹ + z⁻²) / [(1 + √2K + K²) + 2(K² − 1)z⁻¹ + (1 − √2K + K²)z⁻²].
  const double wn = cutoff_hz / nyquist_hz;
  const double k = std::tan(std::numbers::pi * wn / 2.0);
  const double k2 = k * k;
  const double sqrt2k = std::numbers::sqrt2 * k;
  const double d = 1.0 + sqrt2k + k2;
  Biquad f;
  f.b = {k2 / d, 2.0 * k2 / d, k2 / d};
  f.a = {1.0, 2.0 * (k2 - 1.0) / d, (1.0 - sqrt2k + k2) / d};
  return f;
}

Eigen::VectorXd filter_causal(const Biquad& f, const Eigen::VectorXd& x) {
  return run_df2t(f, x, State{0.0, 0.0});
}

Eigen::VectorXd filtfilt(const Biquad& f, const Eigen::VectorXd& x) {
  if (x.size() <= kFiltfiltPadding) {
    throw Error("filtfilt: the signal has " + std::to_string(x.size()) +
                " samples, needs at least " + std::to_string(kFiltfiltPadding + 1) +
                " (3 × filter order + 1, for the edge padding)");
  }
  const State zi = unit_step_steady_state(f);
  const Eigen::VectorXd padded = pad_odd_reflection(x);
  const Eigen::VectorXd forward = run_df2t(f, padded, scaled(zi, padded[0]));
  const Eigen::VectorXd backward_input = reversed(forward);
  const Eigen::VectorXd backward =
      reversed(run_df2t(f, backward_input, scaled(zi, backward_input[0])));
  return backward.segment(kFiltfiltPadding, x.size());
}

}  // namespace mrid
