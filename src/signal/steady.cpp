#include "signal/steady.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/statistics.h"

namespace mrid {

namespace {

// Crossings are armed 10 % of the amplitude below the centre line (as in
// estimate_stroke_period), so LVDT noise around a crossing counts once.
constexpr double kArmFraction = 0.10;

// Cycles this close to the largest amplitude define the held stroke; ramp
// cycles are smaller, and the median over the candidates ignores a glitch.
constexpr double kHeldAmplitudeFraction = 0.9;

struct HeldStroke {
  double high_mm, low_mm, period_samples;
  double amplitude_mm() const { return 0.5 * (high_mm - low_mm); }
};

HeldStroke held_stroke(const std::vector<StrokeCycle>& cycles) {
  double largest = 0.0;
  for (const StrokeCycle& c : cycles) largest = std::max(largest, c.amplitude_mm());
  std::vector<double> highs, lows, periods;
  for (const StrokeCycle& c : cycles) {
    if (c.amplitude_mm() < kHeldAmplitudeFraction * largest) continue;
    highs.push_back(c.high_mm);
    lows.push_back(c.low_mm);
    periods.push_back(c.period_samples());
  }
  return {median(highs), median(lows), median(periods)};
}

bool is_steady(const StrokeCycle& c, const HeldStroke& held, const SteadyOptions& o) {
  // A sampled sine's extreme lies up to A·(1 − cos(π/N)) inside the true one
  // at N samples per cycle: 0.3 % at the 40 samples of a 5 Hz stroke at 200 Hz.
  const double sampling = 1.0 - std::cos(std::numbers::pi / held.period_samples);
  const double tolerance = (o.amplitude_tolerance + 2.0 * sampling) * held.amplitude_mm();
  return std::abs(c.high_mm - held.high_mm) <= tolerance &&
         std::abs(c.low_mm - held.low_mm) <= tolerance &&
         std::abs(c.period_samples() - held.period_samples) <=
             o.period_tolerance * held.period_samples;
}

}  // namespace

std::vector<StrokeCycle> stroke_cycles(const Eigen::VectorXd& x_mm) {
  std::vector<StrokeCycle> cycles;
  if (x_mm.size() < 3) return cycles;
  const double high = x_mm.maxCoeff(), low = x_mm.minCoeff();
  const double centre = 0.5 * (high + low), arm = centre - kArmFraction * 0.5 * (high - low);
  if (!(high > low)) return cycles;
  std::vector<double> crossings;
  bool armed = false;
  for (Eigen::Index k = 0; k < x_mm.size(); ++k) {
    if (!armed) {
      armed = x_mm[k] < arm;
    } else if (x_mm[k] >= centre) {
      const double below = x_mm[k - 1] - centre, above = x_mm[k] - centre;
      crossings.push_back(static_cast<double>(k - 1) + (-below) / (above - below));
      armed = false;
    }
  }
  for (std::size_t i = 0; i + 1 < crossings.size(); ++i) {
    const auto from = static_cast<Eigen::Index>(std::ceil(crossings[i]));
    const auto to = static_cast<Eigen::Index>(std::floor(crossings[i + 1]));
    const auto part = x_mm.segment(from, to - from + 1);
    cycles.push_back({crossings[i], crossings[i + 1], part.maxCoeff(), part.minCoeff()});
  }
  return cycles;
}

SteadyWindow find_steady_window(const Eigen::VectorXd& x_mm, double sample_rate_hz,
                                const SteadyOptions& o) {
  SteadyWindow w;
  const Eigen::Index n = x_mm.size();
  std::vector<StrokeCycle> cycles;
  for (const StrokeCycle& c : stroke_cycles(x_mm))
    if (c.start >= static_cast<double>(o.margin) &&
        c.end <= static_cast<double>(n - 1 - o.margin))
      cycles.push_back(c);
  if (cycles.empty()) {
    w.reason = "no whole stroke cycle clear of the record ends";
    return w;
  }
  const HeldStroke held = held_stroke(cycles);

  // The longest run of consecutive steady cycles; the earliest on a tie.
  std::size_t best_first = 0, best_count = 0;
  for (std::size_t i = 0; i < cycles.size();) {
    if (!is_steady(cycles[i], held, o)) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j + 1 < cycles.size() && is_steady(cycles[j + 1], held, o)) ++j;
    if (j - i + 1 > best_count) best_first = i, best_count = j - i + 1;
    i = j + 1;
  }
  if (best_count == 0) {
    w.reason = "no cycle holds the stroke's amplitude and period";
    return w;
  }
  const StrokeCycle& first = cycles[best_first];
  const StrokeCycle& last = cycles[best_first + best_count - 1];
  w.found = true;
  w.first = static_cast<Eigen::Index>(std::lround(first.start));
  w.count = static_cast<Eigen::Index>(std::lround(last.end)) - w.first;
  w.cycles = static_cast<int>(best_count);
  w.period_s = (last.end - first.start) / static_cast<double>(best_count) / sample_rate_hz;
  w.amplitude_mm = held.amplitude_mm();
  return w;
}

}  // namespace mrid
