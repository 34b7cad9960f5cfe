#include "signal/condition.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include "core/error.h"
#include "core/statistics.h"
#include "signal/butterworth.h"
#include "signal/steady.h"

namespace mrid {

namespace {

// A run of identical samples at the record's extreme at least this long means the
// load cell sat at a rail. 16-bit quantisation flattens a noisy 4 Hz peak at 800 Hz
// for only 1–3 samples, so 5 does not fire on healthy records.
constexpr Eigen::Index kClipRunSamples = 5;

// The displacement counts as "not moving" below this peak-to-peak, relative to
// (|mean| + 1 mm): far below any LVDT noise floor, so only dead channels trip it.
constexpr double kNoExcitationRelative = 1e-6;

// An actuator at rest leaves the displacement channel reading its sensor's
// and ADC's noise, which the peak-to-peak test above passes (fixtures/real's
// LVDT toggles by 0.003 mm at rest). Such noise is white: its RMS about the
// mean equals the σ its second differences give (var Δ²x = 6σ² for white
// noise), a ratio of 1. Displacement that moves is smooth at the sample rate:
// random content flat up to a fifth of the sample rate already gives 3.8,
// a white-noise test's 50 Hz band at 1 kHz 55. A record that is not a
// periodic stroke (a stroke is never noise) below 3 is an actuator at rest.
constexpr double kMinMotionOverNoise = 3.0;

// An upward zero crossing counts only after the mean-removed displacement went below
// this fraction of its amplitude, so noise around zero cannot add crossings.
constexpr double kHysteresisFraction = 0.10;

// A sinusoidal stroke crosses its mean at one interval; the intervals of a
// random (white-noise) displacement scatter by half their median or more.
// Lead-in, amplitude ramps and a skipped small cycle leave the median
// absolute deviation of the intervals far below this.
constexpr double kMaxCrossingScatter = 0.2;
constexpr std::size_t kMinCrossingsForScatter = 6;

// The seed's conditioning: butter(2, 0.09) → cut-off 0.09 × Nyquist = 0.045 × fs, and
// MATLAB span 100:350 at 800 Hz.
constexpr double kThesisCutoffPerSampleRate = 0.045;
constexpr double kThesisSampleRateHz = 800.0;
constexpr double kThesisFirstSample = 99.0;   // MATLAB 100, 0-based
constexpr double kThesisSpanSamples = 251.0;  // 100:350 inclusive

// Automatic cut-off: 9 × stroke frequency (36 Hz on the 4 Hz bench, as in the seed)
// keeps the first harmonics of the hysteresis loop, capped below Nyquist.
constexpr double kCutoffPerStrokeFrequency = 9.0;
constexpr double kMaxCutoffPerSampleRate = 0.4;

std::string str(double value) {
  std::ostringstream out;
  out.precision(10);
  out << value;
  return out.str();
}

std::string str(Eigen::Index value) { return std::to_string(value); }

void require_sample_rate(double sample_rate_hz, const std::string& file) {
  if (!std::isfinite(sample_rate_hz) || sample_rate_hz <= 0.0) {
    throw Error(file + ": sample rate " + str(sample_rate_hz) + " Hz must be finite and positive");
  }
}

// Runs a file-agnostic step (filter design, filtfilt, derivative) and prefixes any
// error with the run's file, so the user knows which record it was.
template <typename Step>
auto with_file(const std::string& file, Step step) {
  try {
    return step();
  } catch (const Error& e) {
    throw Error(file + ": " + e.what());
  }
}

void require_finite(const Eigen::VectorXd& y, const std::string& file, const std::string& channel) {
  for (Eigen::Index k = 0; k < y.size(); ++k) {
    if (!std::isfinite(y[k])) {
      throw Error(file + ": " + channel + " sample " + str(k) + " (0-based) is " +
                  (std::isnan(y[k]) ? "NaN" : "infinite") +
                  " — every sample must be a finite number");
    }
  }
}

// Sub-sample positions (in samples) of upward zero crossings of `centred`, each
// counted only after the signal dropped below `arm_level` (< 0) since the last one.
std::vector<double> upward_crossings(const Eigen::VectorXd& centred, double arm_level) {
  std::vector<double> crossings;
  bool armed = false;
  for (Eigen::Index k = 0; k < centred.size(); ++k) {
    if (!armed) {
      armed = centred[k] < arm_level;
    } else if (centred[k] >= 0.0) {
      // armed implies k ≥ 1 and centred[k-1] < 0: interpolate linearly between them.
      const double below = centred[k - 1], above = centred[k];
      crossings.push_back(static_cast<double>(k - 1) + (-below) / (above - below));
      armed = false;
    }
  }
  return crossings;
}

Eigen::Index longest_run_at(const Eigen::VectorXd& y, double value) {
  Eigen::Index longest = 0, current = 0;
  for (Eigen::Index k = 0; k < y.size(); ++k) {
    current = (y[k] == value) ? current + 1 : 0;
    longest = std::max(longest, current);
  }
  return longest;
}

void require_force_not_clipped(const Eigen::VectorXd& force_n, const std::string& file) {
  const double high = force_n.maxCoeff(), low = force_n.minCoeff();
  if (high == low) {
    throw Error(file + ": force channel is constant at " + str(high) + " N over all " +
                str(force_n.size()) +
                " samples — the load cell is disconnected or was not recorded");
  }
  for (const double rail : {high, low}) {
    const Eigen::Index run = longest_run_at(force_n, rail);
    if (run >= kClipRunSamples) {
      throw Error(file + ": force channel clipped at " + str(rail) + " N (" + str(run) +
                  " consecutive samples at the rail) — the load cell saturated; "
                  "re-record with a larger range");
    }
  }
}

// The channel's step near `rail`: the smallest gap between its distinct
// values within 2 % of the range of the rail, the rail itself left out. Near
// the rail, because a record written with 4 significant digits steps by
// 0.01 mm above 10 mm and by 0.001 mm below; between values, because the
// steps into a clip are all the samples of a twice-clipped stroke take there.
// The whole record's smallest step where fewer than two values are that near.
double step_near(const Eigen::VectorXd& x, double rail) {
  const double band = 0.02 * (x.maxCoeff() - x.minCoeff());
  std::vector<double> near;
  for (const double v : x)
    if (v != rail && std::abs(v - rail) <= band) near.push_back(v);
  std::sort(near.begin(), near.end());
  near.erase(std::unique(near.begin(), near.end()), near.end());
  double step = INFINITY;
  for (std::size_t i = 1; i < near.size(); ++i) step = std::min(step, near[i] - near[i - 1]);
  if (std::isfinite(step)) return step;
  for (Eigen::Index k = 1; k < x.size(); ++k)
    if (x[k] != x[k - 1]) step = std::min(step, std::abs(x[k] - x[k - 1]));
  return step;
}

// The LVDT (or its ADC) at a rail inside the fitted span: runs of at least
// kClipRunSamples samples at the record's extreme, entered by more than four
// of the channel's steps there (step_near). A sine's flat top is entered by
// one step; an actuator at rest from the record's first sample is not entered
// at all, and one coming to rest decelerates into it. A warning, not an
// error: the span may be narrowed to avoid the clips (window_s).
std::string displacement_clip_warning(const Eigen::VectorXd& x, Span span, double sample_rate_hz,
                                      const std::string& file) {
  const Eigen::Index n = x.size();
  if (n < 2 || x.maxCoeff() == x.minCoeff()) return {};
  Eigen::Index runs = 0, longest = 0, first_clip = -1;
  double rail_mm = 0.0;
  for (const double rail : {x.maxCoeff(), x.minCoeff()}) {
    const double step = step_near(x, rail);
    for (Eigen::Index k = 1; k < n;) {
      if (x[k] != rail || x[k - 1] == rail) { ++k; continue; }
      Eigen::Index end = k;
      while (end < n && x[end] == rail) ++end;
      const bool inside = end > span.first && k < span.first + span.count;
      const bool entered_fast = std::abs(x[k] - x[k - 1]) > 4.0 * step;
      if (end - k >= kClipRunSamples && inside && entered_fast) {
        ++runs;
        if (end - k > longest) longest = end - k, rail_mm = rail;
        if (first_clip < 0 || k < first_clip) first_clip = k;
      }
      k = end;
    }
  }
  if (runs == 0) return {};
  return file + ": displacement channel clipped at " + str(rail_mm) + " mm inside the fitted span (" +
         str(static_cast<double>(runs)) + " runs at the rail, the longest " + str(static_cast<double>(longest)) +
         " samples, the first at " + str(static_cast<double>(first_clip) / sample_rate_hz) +
         " s): the model sees the actuator standing there; re-record with a larger range, or fit a "
         "window without the clips (window_s)";
}

// A damper dissipates: over the span its force and velocity correlate
// positively (r = 0.93–0.98 over the bench and CSV fixtures, the 15 real
// sine runs and synthetic white noise). Clearly negative, one channel's sign is reversed against the
// other's (a load cell read in compression, an LVDT mounted the other way),
// and every model would be fitted to a damper that generates power.
constexpr double kReversedSignCorrelation = -0.2;

std::string reversed_sign_warning(const ConditionedRun& run, const std::string& file) {
  const Eigen::ArrayXd f = run.force_n.segment(run.span.first, run.span.count).array();
  const Eigen::ArrayXd v = run.v_mm_s.segment(run.span.first, run.span.count).array();
  const Eigen::ArrayXd fc = f - f.mean(), vc = v - v.mean();
  const double r = (fc * vc).sum() / std::sqrt(fc.square().sum() * vc.square().sum());
  if (!(r < kReversedSignCorrelation)) return {};
  return file + ": force and velocity are anti-correlated over the fitted span (r = " + str(r) +
         "): the damper would be generating power. Is the load cell's or the LVDT's sign reversed? "
         "A negative force_n_per_volt (or displacement_mm_per_volt) in [calibration] flips it";
}

void validate_run(const RunTrace& run, const std::string& file) {
  require_sample_rate(run.sample_rate_hz, file);
  if (run.displacement_mm.size() != run.force_n.size()) {
    throw Error(file + ": displacement has " + str(run.displacement_mm.size()) +
                " samples but force has " + str(run.force_n.size()) +
                " — the two channels must have the same length");
  }
  if (run.displacement_mm.size() == 0) {
    throw Error(file + ": the record has no samples");
  }
  require_finite(run.displacement_mm, file, "displacement");
  require_finite(run.force_n, file, "force");
  require_force_not_clipped(run.force_n, file);
}

// v[k] = (y[k] − y[k−1]) / dt with v[0] = v[1]: the seed's diff()-based derivative,
// first-order accurate and delayed by half a sample.
Eigen::VectorXd backward_difference(const Eigen::VectorXd& y, double dt, const std::string& file) {
  const Eigen::Index n = y.size();
  if (n < 2) {
    throw Error(file + ": backward difference needs at least 2 samples, got " + str(n));
  }
  Eigen::VectorXd d(n);
  d.tail(n - 1) = (y.tail(n - 1) - y.head(n - 1)) / dt;
  d[0] = d[1];
  return d;
}

bool has_explicit_range(const SpanOptions& span) {
  return span.first_sample.has_value() || span.last_sample.has_value();
}

Span explicit_span(Eigen::Index n, const SpanOptions& options, const std::string& file) {
  const Eigen::Index first = options.first_sample.value_or(0);
  const Eigen::Index last = options.last_sample.value_or(n - 1);
  for (const auto& [name, index] : {std::pair{"first", first}, std::pair{"last", last}}) {
    if (index < 0 || index >= n) {
      throw Error(file + ": span " + name + " sample " + str(index) +
                  " is outside the record (0-based samples 0 … " + str(n - 1) + ")");
    }
  }
  const Eigen::Index count = last - first + 1;
  if (count < 3) {
    throw Error(file + ": span " + str(first) + " … " + str(last) + " has " + str(count) +
                " samples, needs at least 3 (first ≤ last − 2)");
  }
  return Span{first, count, 0};
}

// [[run]] window_s = [t0, t1]: samples t0·fs … up to t1 (exclusive), from the
// record's first sample.
Span window_span(Eigen::Index n, double sample_rate_hz, const std::array<double, 2>& window,
                 const std::string& file) {
  // A thousandth of a sample of slack: a rate read from a time column printed
  // to 10 digits puts t1 = 20 s at 59999.99999 samples, not 60000.
  const auto first = static_cast<Eigen::Index>(std::ceil(window[0] * sample_rate_hz - 1e-3));
  const auto end = static_cast<Eigen::Index>(std::floor(window[1] * sample_rate_hz + 1e-3));
  if (end > n || first >= end - 2)
    throw Error(file + ": window_s = [" + str(window[0]) + ", " + str(window[1]) +
                "] s is outside the record or shorter than 3 samples (the record lasts " +
                str(static_cast<double>(n) / sample_rate_hz) + " s)");
  return Span{first, end - first, 0};
}

Span thesis_span(Eigen::Index n, double sample_rate_hz, const std::string& file) {
  const double scale = sample_rate_hz / kThesisSampleRateHz;
  const auto first = static_cast<Eigen::Index>(std::lround(kThesisFirstSample * scale));
  const auto count = static_cast<Eigen::Index>(std::lround(kThesisSpanSamples * scale));
  if (count < 3 || first + count > n) {
    throw Error(file + ": the thesis span (MATLAB 100:350 at 800 Hz = 0-based samples " +
                str(first) + " … " + str(first + count - 1) + " at " + str(sample_rate_hz) +
                " Hz) needs " + str(first + count) + " samples, the record has " + str(n));
  }
  return Span{first, count, 0};
}

double automatic_cutoff_hz(double stroke_frequency_hz, double sample_rate_hz) {
  return std::min(kCutoffPerStrokeFrequency * stroke_frequency_hz,
                  kMaxCutoffPerSampleRate * sample_rate_hz);
}

double chosen_cutoff_hz(const ConditionOptions& options, double stroke_frequency_hz,
                        double sample_rate_hz, const std::string& file) {
  if (options.thesis) return kThesisCutoffPerSampleRate * sample_rate_hz;
  if (std::isnan(options.cutoff_hz) || options.cutoff_hz < 0.0) {
    throw Error(file + ": cut-off " + str(options.cutoff_hz) +
                " Hz is invalid — use a positive frequency, or 0 for automatic");
  }
  if (options.cutoff_hz == 0.0) return automatic_cutoff_hz(stroke_frequency_hz, sample_rate_hz);
  return options.cutoff_hz;
}

// Keep the automatic span clear of both record ends, where the filter's edge
// transients and the one-sided derivatives live (seen: velocity errors of
// 38 mm/s in the last samples): two time constants of the low-pass,
// 2·fs/cutoff samples, at each end.
Eigen::Index edge_margin(Eigen::Index n, double sample_rate_hz, double cutoff_hz) {
  return std::min<Eigen::Index>(
      n / 4, static_cast<Eigen::Index>(std::ceil(2.0 * sample_rate_hz / cutoff_hz)));
}

// Fewer steady cycles than this make a poor estimate of a periodic loop.
constexpr int kFewSteadyCycles = 3;

// The first `cycles` whole cycles of the window (all when 0).
Span steady_span(const SteadyWindow& w, int cycles, double samples_per_cycle,
                 const std::string& file) {
  if (cycles > w.cycles)
    throw Error(file + ": " + std::to_string(cycles) + " whole cycles requested but the record's "
                "steady part holds " + std::to_string(w.cycles));
  if (cycles == 0 || cycles == w.cycles) return Span{w.first, w.count, w.cycles};
  return Span{w.first, static_cast<Eigen::Index>(std::lround(cycles * samples_per_cycle)), cycles};
}

}  // namespace

Eigen::VectorXd differentiate(const Eigen::VectorXd& y, double dt) {
  const Eigen::Index n = y.size();
  if (n < 3) {
    throw Error("differentiate: needs at least 3 samples for 2nd-order differences, got " + str(n));
  }
  if (!std::isfinite(dt) || dt <= 0.0) {
    throw Error("differentiate: sample interval " + str(dt) + " s must be finite and positive");
  }
  // Central: (y[k+1] − y[k−1]) / 2dt = y' + h²/6·y''' + O(h⁴).
  // Ends: (∓3y0 ± 4y1 ∓ y2) / 2dt = y' − h²/3·y''' + O(h³), same order as inside.
  Eigen::VectorXd d(n);
  d.segment(1, n - 2) = (y.tail(n - 2) - y.head(n - 2)) / (2.0 * dt);
  d[0] = (-3.0 * y[0] + 4.0 * y[1] - y[2]) / (2.0 * dt);
  d[n - 1] = (3.0 * y[n - 1] - 4.0 * y[n - 2] + y[n - 3]) / (2.0 * dt);
  return d;
}

namespace {

// Why a displacement is not a periodic stroke (white noise, random road
// profiles), or "" when it is one: a stroke is not invented from the mean
// crossing rate of a random signal.
std::string aperiodic_reason(const std::vector<double>& crossings, double sample_rate_hz) {
  if (crossings.size() < kMinCrossingsForScatter) return "";
  std::vector<double> intervals;
  for (std::size_t i = 1; i < crossings.size(); ++i) intervals.push_back(crossings[i] - crossings[i - 1]);
  const double typical = median(intervals);
  std::vector<double> deviation;
  for (double d : intervals) deviation.push_back(std::abs(d - typical));
  const double scatter = median(deviation) / typical;
  if (scatter <= kMaxCrossingScatter) return "";
  return "the displacement is not a periodic stroke: the intervals between its " +
         str(static_cast<Eigen::Index>(crossings.size())) + " upward mean crossings scatter by " +
         str(std::round(100.0 * scatter)) + " % (median absolute deviation; median interval " +
         str(typical / sample_rate_hz) + " s), a sine's by a few %";
}

struct StrokeAnalysis {
  double period_s = 0.0;   // 0 when the displacement is not a periodic stroke
  double crossing_rate_hz = 0.0;  // upward mean crossings per second
  std::string aperiodic;   // why it is not a stroke
};

StrokeAnalysis analyse_stroke(const Eigen::VectorXd& x_mm, double sample_rate_hz, const std::string& file) {
  require_sample_rate(sample_rate_hz, file);
  const Eigen::Index n = x_mm.size();
  if (n == 0) throw Error(file + ": displacement has no samples");
  require_finite(x_mm, file, "displacement");

  const double mean = x_mm.mean();
  const Eigen::VectorXd centred = x_mm.array() - mean;
  const double peak_to_peak = centred.maxCoeff() - centred.minCoeff();
  if (peak_to_peak <= kNoExcitationRelative * (std::abs(mean) + 1.0)) {
    throw Error(file + ": no excitation — displacement peak-to-peak is " + str(peak_to_peak) +
                " mm around a mean of " + str(mean) + " mm; the actuator did not move");
  }
  const double amplitude = peak_to_peak / 2.0;
  const std::vector<double> crossings = upward_crossings(centred, -kHysteresisFraction * amplitude);
  if (crossings.size() < 2) {
    throw Error(file + ": fewer samples than one stroke cycle: " + str(n) + " samples contain " +
                str(static_cast<Eigen::Index>(crossings.size())) +
                " upward zero crossing(s) of the mean-removed displacement, need ≥ 2 "
                "(one whole cycle)");
  }
  StrokeAnalysis a;
  const double samples_per_cycle =
      (crossings.back() - crossings.front()) / static_cast<double>(crossings.size() - 1);
  a.crossing_rate_hz = sample_rate_hz / samples_per_cycle;
  a.aperiodic = aperiodic_reason(crossings, sample_rate_hz);
  if (a.aperiodic.empty()) {
    a.period_s = samples_per_cycle / sample_rate_hz;
    return a;
  }
  if (n >= 3) {
    const double rms = std::sqrt(centred.squaredNorm() / static_cast<double>(n));
    const Eigen::VectorXd second = x_mm.segment(2, n - 2) - 2.0 * x_mm.segment(1, n - 2) + x_mm.head(n - 2);
    const double noise = std::sqrt(second.squaredNorm() / static_cast<double>(n - 2) / 6.0);
    if (rms < kMinMotionOverNoise * noise)
      throw Error(file + ": no excitation — the displacement (" + str(peak_to_peak) +
                  " mm peak-to-peak around a mean of " + str(mean) + " mm) is sensor noise: its RMS " +
                  str(rms) + " mm is " + str(std::round(10.0 * rms / noise) / 10.0) +
                  " × the noise of its sample-to-sample changes (" + str(noise) + " mm), a moving "
                  "actuator's is ≥ " + str(kMinMotionOverNoise) + " ×; the actuator did not move");
  }
  return a;
}

}  // namespace

double estimate_stroke_period(const Eigen::VectorXd& x_mm, double sample_rate_hz,
                              const std::string& file) {
  const StrokeAnalysis a = analyse_stroke(x_mm, sample_rate_hz, file);
  if (!a.aperiodic.empty())
    throw Error(file + ": " + a.aperiodic + "; such a record is fitted as a record without a stroke "
                "(condition_run), not as a sinusoidal stroke");
  return a.period_s;
}

Span select_span(const Eigen::VectorXd& x_mm, double sample_rate_hz, double period_s,
                 const SpanOptions& options, const std::string& file) {
  const Eigen::Index n = x_mm.size();
  if (has_explicit_range(options)) return explicit_span(n, options, file);

  require_sample_rate(sample_rate_hz, file);
  if (!std::isfinite(period_s) || period_s <= 0.0) {
    throw Error(file + ": stroke period " + str(period_s) + " s must be finite and positive");
  }
  if (!std::isfinite(options.skip_cycles) || options.skip_cycles < 0.0) {
    throw Error(file + ": skip_cycles " + str(options.skip_cycles) +
                " must be a finite number ≥ 0");
  }
  if (options.cycles < 0) {
    throw Error(file + ": cycles " + std::to_string(options.cycles) +
                " must be ≥ 0 (0 = as many whole cycles as fit)");
  }
  const double samples_per_cycle = period_s * sample_rate_hz;
  const auto first =
      static_cast<Eigen::Index>(std::lround(options.skip_cycles * samples_per_cycle));
  const Eigen::Index available = std::max<Eigen::Index>(0, n - first);
  // floor keeps round(cycles × samples_per_cycle) ≤ available.
  const int fitting =
      static_cast<int>(std::floor(static_cast<double>(available) / samples_per_cycle));
  if (fitting < 1) {
    throw Error(file + ": not even one whole stroke cycle (" + str(samples_per_cycle) +
                " samples) fits after skipping " + str(options.skip_cycles) +
                " cycle(s) = " + str(first) + " samples; the record has " + str(n) + " samples");
  }
  if (options.cycles > fitting) {
    throw Error(file + ": " + std::to_string(options.cycles) + " whole cycles requested but only " +
                std::to_string(fitting) + " fit after skipping " + str(options.skip_cycles) +
                " cycle(s) (" + str(n) + " samples, " + str(samples_per_cycle) +
                " samples per cycle)");
  }
  const int cycles = options.cycles == 0 ? fitting : options.cycles;
  const auto count = static_cast<Eigen::Index>(std::lround(cycles * samples_per_cycle));
  if (count < 3) {
    throw Error(file + ": the span of " + std::to_string(cycles) + " cycle(s) has only " +
                str(count) + " samples, needs at least 3");
  }
  return Span{first, count, cycles};
}

namespace {

// The steady cycles of the record (signal/steady.h) unless the user chose how
// many cycles to skip; a record without a steady part falls back to skipping
// one cycle, with a warning.
void automatic_span(ConditionedRun& out, const ConditionOptions& options, double period_s,
                    const std::string& file) {
  const Eigen::Index n = out.x_mm.size();
  const Eigen::Index margin = edge_margin(n, out.sample_rate_hz, out.cutoff_hz);
  if (options.steady_window) {
    SteadyOptions so;
    so.margin = margin;
    const SteadyWindow w = find_steady_window(out.x_mm, out.sample_rate_hz, so);
    if (w.found) {
      out.span = steady_span(w, options.span.cycles, w.period_s * out.sample_rate_hz, file);
      out.span_source = SpanSource::kSteady;
      out.stroke_frequency_hz = 1.0 / w.period_s;
      if (w.cycles < kFewSteadyCycles)
        out.warnings.push_back(file + ": only " + std::to_string(w.cycles) +
                               " steady stroke cycle(s); the fit may not represent the damper");
      return;
    }
    out.warnings.push_back(file + ": no steady part found (" + w.reason +
                           "); fitting whole cycles after skipping " +
                           str(options.span.skip_cycles) + " cycle(s)");
  }
  out.span = select_span(out.x_mm.segment(margin, n - 2 * margin), out.sample_rate_hz, period_s,
                         options.span, file);
  out.span.first += margin;
  out.span_source = SpanSource::kSkip;
}

}  // namespace

const char* to_string(SpanSource s) {
  switch (s) {
    case SpanSource::kSteady: return "steady cycles";
    case SpanSource::kExplicit: return "explicit";
    case SpanSource::kThesis: return "thesis 100:350";
    case SpanSource::kSkip: return "skip cycles";
    case SpanSource::kRecord: return "whole record";
  }
  return "?";
}

std::string run_name(const std::string& file, const std::optional<int>& segment) {
  return segment ? file + " (segment " + std::to_string(*segment) + ")" : file;
}

ConditionedRun condition_run(const RunTrace& run, const ConditionOptions& options) {
  const std::string file = run_name(run.file.string(), run.segment);
  validate_run(run, file);

  ConditionedRun out;
  out.current_a = run.current_a;
  out.file = run.file.string();
  out.segment = run.segment;
  out.sample_rate_hz = run.sample_rate_hz;
  out.force_raw_n = run.force_n;
  out.current_series_a = run.current_series_a;
  if (out.current_series_a.size() && out.current_series_a.size() != run.displacement_mm.size())
    throw Error(file + ": the current channel has " + str(out.current_series_a.size()) +
                " samples but the displacement has " + str(run.displacement_mm.size()));
  const StrokeAnalysis stroke = analyse_stroke(run.displacement_mm, run.sample_rate_hz, file);
  out.has_stroke = stroke.aperiodic.empty();
  if (!out.has_stroke && options.thesis)
    throw Error(file + ": " + stroke.aperiodic + "; the thesis mode fits sinusoidal strokes only");
  const double period_s = stroke.period_s;
  // Without a stroke the cut-off follows the mean crossing rate (for a sine
  // the two are the same): 9 × 29 Hz = 260 Hz for white noise to 50 Hz.
  out.stroke_frequency_hz = out.has_stroke ? 1.0 / period_s : 0.0;
  const double excitation_hz = out.has_stroke ? out.stroke_frequency_hz : stroke.crossing_rate_hz;

  // Thesis mode fixes the seed's causal filter whatever zero_phase/cutoff_hz say.
  out.zero_phase = options.thesis ? false : options.zero_phase;
  out.cutoff_hz = chosen_cutoff_hz(options, excitation_hz, run.sample_rate_hz, file);
  const Biquad lowpass = with_file(
      file, [&] { return design_butterworth_lowpass2(out.cutoff_hz, run.sample_rate_hz); });
  const auto apply = [&](const Eigen::VectorXd& y) {
    return with_file(
        file, [&] { return out.zero_phase ? filtfilt(lowpass, y) : filter_causal(lowpass, y); });
  };
  out.x_mm = apply(run.displacement_mm);
  out.force_n = apply(run.force_n);

  const double dt = 1.0 / run.sample_rate_hz;
  if (options.thesis) {
    out.v_mm_s = backward_difference(out.x_mm, dt, file);
    out.a_mm_s2 = backward_difference(out.v_mm_s, dt, file);
  } else {
    out.v_mm_s = with_file(file, [&] { return differentiate(out.x_mm, dt); });
    out.a_mm_s2 = with_file(file, [&] { return differentiate(out.v_mm_s, dt); });
  }

  const Eigen::Index n = out.x_mm.size();
  if (has_explicit_range(options.span)) {
    out.span = explicit_span(n, options.span, file);
    out.span_source = SpanSource::kExplicit;
  } else if (run.window_s && !options.thesis) {
    out.span = window_span(n, run.sample_rate_hz, *run.window_s, file);
    out.span_source = SpanSource::kExplicit;
  } else if (options.thesis) {
    out.span = thesis_span(n, run.sample_rate_hz, file);
    out.span_source = SpanSource::kThesis;
  } else if (!out.has_stroke) {
    const Eigen::Index margin = edge_margin(n, out.sample_rate_hz, out.cutoff_hz);
    out.span = Span{margin, n - 2 * margin, 0};
    out.span_source = SpanSource::kRecord;
  } else {
    automatic_span(out, options, period_s, file);
  }
  if (std::string clip = displacement_clip_warning(run.displacement_mm, out.span, run.sample_rate_hz, file);
      !clip.empty())
    out.warnings.push_back(std::move(clip));
  if (std::string sign = reversed_sign_warning(out, file); !sign.empty()) out.warnings.push_back(std::move(sign));
  const Eigen::VectorXd x_span = out.x_mm.segment(out.span.first, out.span.count);
  // Without a stroke: the amplitude of a sine with the same RMS (what start
  // grids scale with), not the half range of the random signal's extremes.
  out.stroke_amplitude_mm = out.has_stroke ? (x_span.maxCoeff() - x_span.minCoeff()) / 2.0
                                           : std::sqrt(2.0) * std::sqrt((x_span.array() - x_span.mean()).square().mean());
  if (options.centre && !options.thesis) {
    out.x_offset_mm = x_span.mean();
    out.x_mm.array() -= out.x_offset_mm;
  }
  return out;
}

}  // namespace mrid
