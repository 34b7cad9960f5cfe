#include "loop/metrics.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>

#include "core/error.h"
#include "loop/excitation.h"

namespace mrid {

namespace {

double rms(const std::vector<double>& v, std::size_t first) {
  double sum = 0.0;
  for (std::size_t k = first; k < v.size(); ++k) sum += v[k] * v[k];
  return std::sqrt(sum / static_cast<double>(v.size() - first));
}

double peak_abs(const std::vector<double>& v, std::size_t first) {
  double p = 0.0;
  for (std::size_t k = first; k < v.size(); ++k) p = std::max(p, std::abs(v[k]));
  return p;
}

// The largest RMS over any 1 s of the window (ISO 2631-1 §6.3.3, τ = 1 s,
// linear integration); the whole window's RMS when it is shorter.
double mtvv(const std::vector<double>& aw, std::size_t first, double dt) {
  const std::size_t w = static_cast<std::size_t>(std::llround(1.0 / dt));
  if (aw.size() - first <= w) return rms(aw, first);
  double sum = 0.0, best = 0.0;
  for (std::size_t k = first; k < aw.size(); ++k) {
    sum += aw[k] * aw[k];
    if (k >= first + w) sum -= aw[k - w] * aw[k - w];
    if (k + 1 >= first + w) best = std::max(best, sum);
  }
  return std::sqrt(std::max(best, 0.0) / static_cast<double>(w));
}

}  // namespace

double harmonic_amplitude(const std::vector<double>& t, const std::vector<double>& x, std::size_t first,
                          double f_hz) {
  const double dt = t[1] - t[0];
  const double span = t.back() - t[first];
  const std::size_t cycles = static_cast<std::size_t>(std::floor(span * f_hz + 1e-9));
  if (cycles < 1) throw Error("closed loop: the window holds no whole cycle at " + std::to_string(f_hz) + " Hz");
  const std::size_t n = static_cast<std::size_t>(std::llround(static_cast<double>(cycles) / (f_hz * dt)));
  std::complex<double> sum = 0.0;
  for (std::size_t k = 0; k < n; ++k)
    sum += x[first + k] * std::exp(std::complex<double>(0.0, -2.0 * std::numbers::pi * f_hz * t[first + k]));
  return 2.0 * std::abs(sum) / static_cast<double>(n);
}

LoopMetrics loop_metrics(const LoopSeries& s, double settle_s, double frequency_hz) {
  if (s.size() < 3) throw Error("closed loop: too few samples for metrics");
  const double dt = s.t_s[1] - s.t_s[0];
  const std::size_t first =
      std::min(s.size() - 2, static_cast<std::size_t>(std::max(0.0, std::ceil(settle_s / dt - 1e-9))));
  LoopMetrics m;
  m.aw_rms_m_s2 = rms(s.aw_m_s2, first);
  double fourth = 0.0;
  for (std::size_t k = first; k < s.size(); ++k) fourth += std::pow(s.aw_m_s2[k], 4) * dt;
  m.vdv_m_s175 = std::pow(fourth, 0.25);
  m.crest_factor = m.aw_rms_m_s2 > 0.0 ? peak_abs(s.aw_m_s2, first) / m.aw_rms_m_s2 : 0.0;
  m.mtvv_m_s2 = mtvv(s.aw_m_s2, first, dt);
  std::vector<double> a_m_s2(s.a_mm_s2.size()), stroke(s.size());
  for (std::size_t k = 0; k < s.size(); ++k) a_m_s2[k] = 1e-3 * s.a_mm_s2[k];
  // The stroke about its value at rest (the damper's offset force sets it off zero).
  const double s0 = s.x_mm[0] - s.y_mm[0];
  for (std::size_t k = 0; k < s.size(); ++k) stroke[k] = s.x_mm[k] - s.y_mm[k] - s0;
  m.accel_rms_m_s2 = rms(a_m_s2, first);
  m.accel_peak_m_s2 = peak_abs(a_m_s2, first);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  m.accel_at_frequency_g =
      frequency_hz > 0.0 ? 1000.0 * harmonic_amplitude(s.t_s, a_m_s2, first, frequency_hz) / kStandardGravity : nan;
  if (frequency_hz > 0.0) {
    const auto [lo, hi] = std::minmax_element(s.x_mm.begin() + static_cast<std::ptrdiff_t>(first), s.x_mm.end());
    m.mass_amplitude_mm = 0.5 * (*hi - *lo);
  } else {
    m.mass_amplitude_mm = nan;
  }
  m.stroke_peak_mm = peak_abs(stroke, first);
  m.stroke_rms_mm = rms(stroke, first);
  const auto [fmin, fmax] =
      std::minmax_element(s.delivered_n.begin() + static_cast<std::ptrdiff_t>(first), s.delivered_n.end());
  m.force_min_n = *fmin;
  m.force_max_n = *fmax;
  m.force_peak_n = std::max(std::abs(*fmin), std::abs(*fmax));
  m.current_rms_a = rms(s.current_a, first);
  double sq = 0.0, worst = 0.0;
  for (std::size_t k = first; k + 1 < s.size(); ++k) {
    const double e = s.delivered_n[k + 1] - s.demanded_n[k];
    sq += e * e;
    worst = std::max(worst, std::abs(e));
  }
  m.tracking_rms_n = std::sqrt(sq / static_cast<double>(s.size() - 1 - first));
  m.tracking_worst_n = worst;
  return m;
}

std::vector<std::pair<std::string, double>> metric_values(const LoopMetrics& m) {
  return {{"aw_rms_m_s2", m.aw_rms_m_s2},
          {"vdv_m_s1.75", m.vdv_m_s175},
          {"crest_factor", m.crest_factor},
          {"mtvv_m_s2", m.mtvv_m_s2},
          {"accel_rms_m_s2", m.accel_rms_m_s2},
          {"accel_peak_m_s2", m.accel_peak_m_s2},
          {"accel_at_frequency_g", m.accel_at_frequency_g},
          {"mass_amplitude_mm", m.mass_amplitude_mm},
          {"stroke_peak_mm", m.stroke_peak_mm},
          {"stroke_rms_mm", m.stroke_rms_mm},
          {"force_min_n", m.force_min_n},
          {"force_max_n", m.force_max_n},
          {"force_peak_n", m.force_peak_n},
          {"current_rms_a", m.current_rms_a},
          {"tracking_rms_n", m.tracking_rms_n},
          {"tracking_worst_n", m.tracking_worst_n}};
}

}  // namespace mrid
