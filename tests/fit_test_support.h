// Synthetic conditioned runs for tests: known parameters, ideal stroke, white noise.
// (Loop errors against truth: report/truth_compare.h; the thesis truth: model/synth.h.)
#pragma once
#include <cmath>
#include <random>

#include "fit/fit.h"
#include "model/boucwen/boucwen.h"

namespace mrid::testing {

// A run with exact displacement and velocity (so only the force is noisy)
// and z integrated with 64 RK4 substeps per sample from z = 0 at t = 0.
inline ConditionedRun synthetic_run(const BoucWenParams& p, double current_a, double noise_n,
                                    unsigned seed, double fs = 800.0, double duration_s = 2.5,
                                    Stroke stroke = {}) {
  const auto n = static_cast<Eigen::Index>(std::lround(duration_s * fs));
  const double w = 2 * M_PI * stroke.frequency_hz;
  ConditionedRun r;
  r.current_a = current_a;
  r.file = "synthetic.mat";
  r.sample_rate_hz = fs;
  r.x_mm.resize(n);
  r.v_mm_s.resize(n);
  r.a_mm_s2.resize(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = k / fs;
    r.x_mm[k] = stroke.amplitude_mm * std::sin(w * t);
    r.v_mm_s[k] = stroke.amplitude_mm * w * std::cos(w * t);
    r.a_mm_s2[k] = -stroke.amplitude_mm * w * w * std::sin(w * t);
  }
  const Eigen::VectorXd f = simulate_force(p, r.x_mm, r.v_mm_s, 0.0, 64);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_n);
  r.force_raw_n = f;
  for (Eigen::Index k = 0; k < n; ++k) r.force_raw_n[k] += noise(rng);
  r.force_n = r.force_raw_n;
  r.stroke_frequency_hz = stroke.frequency_hz;
  r.stroke_amplitude_mm = stroke.amplitude_mm;
  const auto period = static_cast<Eigen::Index>(std::lround(fs / stroke.frequency_hz));
  r.span.first = period;
  r.span.cycles = static_cast<int>((n - period) / period);
  r.span.count = r.span.cycles * period;
  return r;
}

}  // namespace mrid::testing
