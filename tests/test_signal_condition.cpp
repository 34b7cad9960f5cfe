// Differentiation, stroke-period estimation, span selection and the whole
// conditioning of a run, on synthetic bench signals with known truth.
#include <catch2/catch.hpp>
#include <cmath>
#include <complex>
#include <numbers>
#include <random>

#include "core/error.h"
#include "signal/butterworth.h"
#include "signal/condition.h"

using Catch::Matchers::Contains;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kFs = 800.0;      // bench sample rate [Hz]
constexpr double kStrokeHz = 4.0;  // bench stroke frequency [Hz]
constexpr double kAmplitudeMm = 4.0;
const std::string kFile = "runs/0.7A4Hz.mat";

Eigen::VectorXd stroke(Eigen::Index n, double frequency_hz = kStrokeHz, double fs = kFs,
                       double offset_mm = 0.0, double phase = 0.0) {
  Eigen::VectorXd x(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    x[k] = offset_mm + kAmplitudeMm * std::sin(2 * kPi * frequency_hz * k / fs + phase);
  }
  return x;
}

// A run whose force is a viscous-plus-stiffness damper with a little noise, so the
// force channel has no flat extremes.
mrid::RunTrace synthetic_run(Eigen::Index n, double frequency_hz = kStrokeHz, double fs = kFs) {
  mrid::RunTrace run;
  run.current_a = 0.7;
  run.file = kFile;
  run.sample_rate_hz = fs;
  run.displacement_mm = stroke(n, frequency_hz, fs, 1.0);
  run.force_n.resize(n);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.5);
  const double w = 2 * kPi * frequency_hz;
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = k / fs;
    run.force_n[k] = 2.3 * kAmplitudeMm * w * std::cos(w * t) +
                     4.7 * kAmplitudeMm * std::sin(w * t) + noise(rng);
  }
  return run;
}

// |H(f)| of a biquad.
double gain(const mrid::Biquad& f, double frequency_hz, double fs) {
  const double w = 2 * kPi * frequency_hz / fs;
  const std::complex<double> z1 = std::polar(1.0, -w);
  return std::abs((f.b[0] + f.b[1] * z1 + f.b[2] * z1 * z1) /
                  (f.a[0] + f.a[1] * z1 + f.a[2] * z1 * z1));
}

// 16-bit ADC over ±10 V at 1000 N/V: one count is 20000/65536 ≈ 0.305 N.
double quantise(double force_n) {
  const double lsb = 20000.0 / 65536.0;
  return lsb * std::round(force_n / lsb);
}

}  // namespace

// ---------------------------------------------------------------- differentiate

TEST_CASE("differentiate: 4 Hz 4 mm sine within the truncation bound", "[signal][condition]") {
  const double h = 1.0 / kFs, w = 2 * kPi * kStrokeHz;
  const Eigen::VectorXd y = stroke(800);
  const Eigen::VectorXd d = mrid::differentiate(y, h);
  REQUIRE(d.size() == y.size());
  // Central differences err by h²/6·|y'''| ≤ h²/6·A·ω³ = 0.0165 mm/s (exactly: the
  // error is A·cos(ωt)·(ω − sin(ωh)/h) and sin x ≥ x − x³/6). The one-sided ends err by
  // h²/3·|y'''| plus an O(h³·y⁗) term that is ωh·3/4 ≈ 2.4 % of it; allow 5 %.
  const double y3 = kAmplitudeMm * w * w * w;
  const double central_bound = h * h / 6.0 * y3;
  const double end_bound = 1.05 * h * h / 3.0 * y3;
  double worst_inside = 0.0;
  for (Eigen::Index k = 1; k + 1 < y.size(); ++k) {
    worst_inside = std::max(worst_inside, std::abs(d[k] - kAmplitudeMm * w * std::cos(w * k * h)));
  }
  INFO("worst interior error " << worst_inside << " mm/s, bound " << central_bound);
  CHECK(worst_inside <= central_bound);
  CHECK(worst_inside >= 0.99 * central_bound);  // the scheme is 2nd order, not better
  const Eigen::Index last = y.size() - 1;
  CHECK(std::abs(d[0] - kAmplitudeMm * w) <= end_bound);
  CHECK(std::abs(d[last] - kAmplitudeMm * w * std::cos(w * last * h)) <= end_bound);
}

TEST_CASE("differentiate is exact for quadratics, ends included", "[signal][condition]") {
  const double h = 0.01;
  Eigen::VectorXd y(5);
  for (int k = 0; k < 5; ++k) y[k] = 3.0 - 2.0 * (k * h) + 7.0 * (k * h) * (k * h);
  const Eigen::VectorXd d = mrid::differentiate(y, h);
  for (int k = 0; k < 5; ++k) CHECK(d[k] == Approx(-2.0 + 14.0 * k * h).margin(1e-10));
}

TEST_CASE("differentiate rejects too few samples and bad steps", "[signal][condition]") {
  CHECK_THROWS_WITH(mrid::differentiate(Eigen::VectorXd::Ones(2), 0.1),
                    Contains("at least 3 samples") && Contains("got 2"));
  CHECK_THROWS_WITH(mrid::differentiate(Eigen::VectorXd::Ones(5), 0.0), Contains("interval 0 s"));
  CHECK_THROWS_AS(mrid::differentiate(Eigen::VectorXd::Ones(5), std::nan("")), mrid::Error);
}

// ---------------------------------------------------------------- stroke period

TEST_CASE("stroke period of a clean sine with offset and arbitrary phase", "[signal][condition]") {
  // 2.3 cycles of mean bias and 0.4 rad phase: the offset shifts every upward crossing
  // equally, and linear interpolation at a sine's zero (where y'' = 0) errs O(h³).
  for (const double frequency : {4.0, 3.7, 11.0}) {
    const Eigen::VectorXd x =
        stroke(static_cast<Eigen::Index>(2.3 * kFs), frequency, kFs, 12.0, 0.4);
    const double period = mrid::estimate_stroke_period(x, kFs, kFile);
    INFO("frequency " << frequency << " Hz: period error " << period - 1.0 / frequency << " s");
    CHECK(period == Approx(1.0 / frequency).margin(1e-7));
  }
}

TEST_CASE("stroke period: hysteresis ignores ripple around zero", "[signal][condition]") {
  // 0.2 mm at fs/4 (samples 0, +0.2, 0, −0.2) makes the signal cross zero three times
  // per upward pass (its slope near zero is only 0.126 mm/sample). The ripple repeats
  // identically every 200-sample cycle, so each counted crossing shifts equally and
  // the period stays exact.
  Eigen::VectorXd x = stroke(1000);
  for (Eigen::Index k = 0; k < x.size(); ++k) x[k] += 0.2 * std::sin(kPi / 2 * k);
  Eigen::Index raw_upward = 0;
  for (Eigen::Index k = 1; k < x.size(); ++k) raw_upward += (x[k - 1] < 0 && x[k] >= 0);
  REQUIRE(raw_upward > 5);  // the ripple would fool a plain crossing count
  CHECK(mrid::estimate_stroke_period(x, kFs, kFile) == Approx(0.25).margin(1e-9));
}

TEST_CASE("stroke period with LVDT noise", "[signal][condition]") {
  // σ = 0.01 mm jitters each crossing by σ/(Aω) ≈ 1e-4 s; over 7 periods the period
  // error is ≈ √2·1e-4/7 ≈ 2e-5 s. Allow 1e-4 s.
  Eigen::VectorXd x = stroke(1600);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.01);
  for (Eigen::Index k = 0; k < x.size(); ++k) x[k] += noise(rng);
  CHECK(mrid::estimate_stroke_period(x, kFs, kFile) == Approx(0.25).margin(1e-4));
}

TEST_CASE("stroke period errors name the file and the problem", "[signal][condition]") {
  CHECK_THROWS_WITH(mrid::estimate_stroke_period(Eigen::VectorXd::Constant(800, 3.0), kFs, kFile),
                    Contains(kFile) && Contains("no excitation"));
  // 1e-7 mm peak-to-peak on a 5 mm mean: below 1e-6 · (5 + 1) mm.
  Eigen::VectorXd still = Eigen::VectorXd::Constant(800, 5.0);
  still[100] += 1e-7;
  CHECK_THROWS_WITH(mrid::estimate_stroke_period(still, kFs, kFile),
                    Contains(kFile) && Contains("no excitation") && Contains("peak-to-peak"));
  // 150 samples = 0.75 of a 4 Hz cycle.
  CHECK_THROWS_WITH(mrid::estimate_stroke_period(stroke(150), kFs, kFile),
                    Contains(kFile) && Contains("fewer samples than one stroke cycle") &&
                        Contains("150 samples") && Contains("need ≥ 2"));
  Eigen::VectorXd bad = stroke(800);
  bad[321] = std::nan("");
  CHECK_THROWS_WITH(mrid::estimate_stroke_period(bad, kFs, kFile),
                    Contains(kFile) && Contains("displacement sample 321") && Contains("NaN"));
  CHECK_THROWS_WITH(mrid::estimate_stroke_period(Eigen::VectorXd(0), kFs, kFile),
                    Contains(kFile) && Contains("no samples"));
  CHECK_THROWS_WITH(mrid::estimate_stroke_period(stroke(800), 0.0, kFile),
                    Contains(kFile) && Contains("sample rate 0 Hz"));
}

TEST_CASE("stroke period: a random displacement is not a stroke", "[signal][condition]") {
  // Band-limited noise (200 sines between 0.5 and 50 Hz, random phases) as in
  // a white-noise characterisation: its mean crossings come at random
  // intervals, and a "stroke" at their mean rate would be invented.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> frequency(0.5, 50.0), phase(0.0, 2.0 * kPi);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(10 * kFs));
  for (int c = 0; c < 200; ++c) {
    const double f = frequency(rng), p = phase(rng);
    for (Eigen::Index k = 0; k < x.size(); ++k) x[k] += 0.5 / (1.0 + f) * std::sin(2 * kPi * f * k / kFs + p);
  }
  CHECK_THROWS_WITH(mrid::estimate_stroke_period(x, kFs, kFile),
                    Contains(kFile) && Contains("not a periodic stroke") && Contains("without a stroke"));
}

// Flat random content from 0.2 Hz to band_hz (0.1 Hz apart, random phases),
// `rms_mm` about 30 mm, plus white noise of `noise_mm`.
Eigen::VectorXd random_displacement(double band_hz, double rms_mm, double noise_mm, double fs, Eigen::Index n) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * kPi);
  std::normal_distribution<double> noise(0.0, 1.0);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  int count = 0;
  for (double f = 0.2; f <= band_hz + 1e-9; f += 0.1, ++count) {
    const double p = phase(rng);
    for (Eigen::Index k = 0; k < n; ++k) x[k] += std::sin(2 * kPi * f * static_cast<double>(k) / fs + p);
  }
  if (count > 0) x *= rms_mm / std::sqrt(0.5 * count);
  for (Eigen::Index k = 0; k < n; ++k) x[k] += 30.0 + noise_mm * noise(rng);
  return x;
}

TEST_CASE("a record whose displacement is only sensor noise is an actuator at rest", "[signal][condition]") {
  mrid::RunTrace run = synthetic_run(4000, kStrokeHz, 1000.0);
  run.file = kFile;
  run.segment = 3;
  SECTION("white noise of 3 µm about 30 mm: well above the peak-to-peak floor") {
    run.displacement_mm = random_displacement(0.0, 0.0, 0.003, 1000.0, 4000);
    CHECK_THROWS_WITH(mrid::condition_run(run, {}),
                      Contains(kFile + " (segment 3): no excitation") && Contains("sensor noise") &&
                          Contains("did not move"));
  }
  SECTION("a 16-bit LVDT toggling by one count") {
    std::mt19937 rng(5);
    std::bernoulli_distribution up(0.3);
    for (Eigen::Index k = 0; k < run.displacement_mm.size(); ++k)
      run.displacement_mm[k] = 29.934 + (up(rng) ? 0.003 : 0.0);
    CHECK_THROWS_WITH(mrid::condition_run(run, {}), Contains("no excitation") && Contains("did not move"));
  }
  SECTION("a white-noise test moves: 1 mm RMS over 50 Hz, with the same sensor noise") {
    run.displacement_mm = random_displacement(50.0, 1.0, 0.003, 1000.0, 4000);
    const mrid::ConditionedRun c = mrid::condition_run(run, {});
    CHECK_FALSE(c.has_stroke);
  }
  SECTION("random motion of 0.05 mm RMS up to a fifth of the sample rate still moves") {
    run.displacement_mm = random_displacement(200.0, 0.05, 0.0, 1000.0, 4000);
    CHECK_FALSE(mrid::condition_run(run, {}).has_stroke);
  }
}

TEST_CASE("stroke period: lead-in at rest and an amplitude ramp are still a stroke", "[signal][condition]") {
  // 1 s at rest, then 4 Hz with the amplitude ramped from 0 over 3 cycles:
  // the ramp's first small cycles miss the crossing hysteresis (one interval
  // of two periods), which the median absolute deviation ignores.
  const Eigen::VectorXd sine = stroke(static_cast<Eigen::Index>(4 * kFs));
  Eigen::VectorXd x = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(5 * kFs));
  for (Eigen::Index k = 0; k < sine.size(); ++k)
    x[static_cast<Eigen::Index>(kFs) + k] = std::min(1.0, k / (3.0 * kFs / kStrokeHz)) * sine[k];
  CHECK(mrid::estimate_stroke_period(x, kFs, kFile) == Approx(0.25).margin(2e-3));
}

// ---------------------------------------------------------------- span

TEST_CASE("automatic span: whole cycles after the skipped transient", "[signal][condition]") {
  SECTION("integer samples per cycle, as many cycles as fit") {
    const Eigen::VectorXd x = stroke(2640);  // 13.2 cycles of 200 samples
    const mrid::Span span = mrid::select_span(x, kFs, 0.25, mrid::SpanOptions{}, kFile);
    CHECK(span.first == 200);  // one cycle skipped
    CHECK(span.cycles == 12);  // 2440 samples left hold 12 whole cycles
    CHECK(span.count == 2400);
  }
  SECTION("non-integer samples per cycle") {
    const double frequency = 3.7, period = 1.0 / frequency;  // 216.2 samples per cycle
    const Eigen::VectorXd x = stroke(2000, frequency);
    mrid::SpanOptions options;
    options.skip_cycles = 1.5;
    options.cycles = 5;
    const mrid::Span span = mrid::select_span(x, kFs, period, options, kFile);
    CHECK(span.cycles == 5);
    CHECK(span.first == std::lround(1.5 * period * kFs));
    CHECK(std::abs(span.count - 5 * period * kFs) <= 0.5);  // integer periods within a sample
    CHECK(span.first + span.count <= x.size());
    // The sample after the span starts the next cycle: it repeats the first sample
    // to within half a sample of stroke motion (A·ω/fs/2 ≈ 0.06 mm).
    CHECK(std::abs(x[span.first + span.count] - x[span.first]) <
          0.5 * kAmplitudeMm * 2 * kPi * frequency / kFs);
  }
  SECTION("no skip, all whole cycles") {
    mrid::SpanOptions options;
    options.skip_cycles = 0.0;
    const mrid::Span span = mrid::select_span(stroke(1000), kFs, 0.25, options, kFile);
    CHECK(span.first == 0);
    CHECK(span.cycles == 5);
    CHECK(span.count == 1000);
  }
}

TEST_CASE("explicit span overrides the automatic choice", "[signal][condition]") {
  const Eigen::VectorXd x = stroke(2000);
  mrid::SpanOptions options;
  options.first_sample = 99;
  options.last_sample = 349;
  options.cycles = 3;  // ignored for an explicit range
  mrid::Span span = mrid::select_span(x, kFs, 0.25, options, kFile);
  CHECK(span.first == 99);
  CHECK(span.count == 251);
  CHECK(span.cycles == 0);

  options.last_sample.reset();  // first only: to the end of the record
  span = mrid::select_span(x, kFs, 0.25, options, kFile);
  CHECK(span.first == 99);
  CHECK(span.count == 2000 - 99);

  options.first_sample.reset();
  options.last_sample = 9;  // last only: from the start
  span = mrid::select_span(x, kFs, 0.25, options, kFile);
  CHECK(span.first == 0);
  CHECK(span.count == 10);
}

TEST_CASE("span errors name the file and the problem", "[signal][condition]") {
  const Eigen::VectorXd x = stroke(1000);
  const auto with_range = [](std::optional<Eigen::Index> first, std::optional<Eigen::Index> last) {
    mrid::SpanOptions o;
    o.first_sample = first;
    o.last_sample = last;
    return o;
  };
  CHECK_THROWS_WITH(mrid::select_span(x, kFs, 0.25, with_range(-1, 10), kFile),
                    Contains(kFile) && Contains("first sample -1") && Contains("0 … 999"));
  CHECK_THROWS_WITH(mrid::select_span(x, kFs, 0.25, with_range(10, 1000), kFile),
                    Contains(kFile) && Contains("last sample 1000"));
  CHECK_THROWS_WITH(mrid::select_span(x, kFs, 0.25, with_range(10, 11), kFile),
                    Contains(kFile) && Contains("2 samples") && Contains("at least 3"));
  CHECK_THROWS_WITH(mrid::select_span(x, kFs, 0.25, with_range(50, 10), kFile),
                    Contains(kFile) && Contains("at least 3"));

  mrid::SpanOptions options;
  options.skip_cycles = 4.5;  // 900 samples skipped, 100 left: half a cycle
  CHECK_THROWS_WITH(mrid::select_span(x, kFs, 0.25, options, kFile),
                    Contains(kFile) && Contains("not even one whole stroke cycle") &&
                        Contains("200 samples") && Contains("900 samples"));
  options.skip_cycles = 1.0;
  options.cycles = 5;  // only 4 fit in 800 samples
  CHECK_THROWS_WITH(mrid::select_span(x, kFs, 0.25, options, kFile),
                    Contains(kFile) && Contains("5 whole cycles requested but only 4 fit"));
  options.cycles = -1;
  CHECK_THROWS_WITH(mrid::select_span(x, kFs, 0.25, options, kFile),
                    Contains(kFile) && Contains("cycles -1"));
  options.cycles = 0;
  options.skip_cycles = -1.0;
  CHECK_THROWS_WITH(mrid::select_span(x, kFs, 0.25, options, kFile),
                    Contains(kFile) && Contains("skip_cycles -1"));
  CHECK_THROWS_WITH(mrid::select_span(x, kFs, 0.0, mrid::SpanOptions{}, kFile),
                    Contains(kFile) && Contains("stroke period 0 s"));
}

// ---------------------------------------------------------------- condition_run

TEST_CASE("condition_run default: zero-phase 36 Hz filter, 2nd-order derivatives",
          "[signal][condition]") {
  const mrid::RunTrace run = synthetic_run(2400);  // 3 s, 12 cycles
  const mrid::ConditionedRun c = mrid::condition_run(run, mrid::ConditionOptions{});
  CHECK(c.file == kFile);
  CHECK(c.current_a == 0.7);
  CHECK(c.sample_rate_hz == kFs);
  CHECK(c.zero_phase);
  CHECK(c.stroke_frequency_hz == Approx(kStrokeHz).margin(1e-6));
  CHECK(c.cutoff_hz == Approx(36.0).margin(1e-4));  // 9 × the estimated frequency
  // The automatic span is the steady cycles clear of ceil(2·fs/cutoff) = 45
  // samples at both ends (filter edge transients): the sine crosses its centre
  // upwards every 200 samples, so cycles 200 … 2200 are the 10 whole ones.
  CHECK(c.span_source == mrid::SpanSource::kSteady);
  CHECK(c.span.first == 200);
  CHECK(c.span.cycles == 10);
  CHECK(c.span.count == 2000);
  // The 1 mm LVDT offset is the mean over whole cycles: exact up to rounding.
  CHECK(c.x_offset_mm == Approx(1.0).margin(1e-9));
  CHECK(c.force_raw_n == run.force_n);
  REQUIRE(c.x_mm.size() == 2400);
  REQUIRE(c.v_mm_s.size() == 2400);
  REQUIRE(c.a_mm_s2.size() == 2400);
  REQUIRE(c.force_n.size() == 2400);

  // Away from the edges everything is exact steady state: filtfilt scales the sine
  // by |H|² without phase, central differences by sin(ωh)/(ωh) per derivative.
  const mrid::Biquad f = mrid::design_butterworth_lowpass2(c.cutoff_hz, kFs);
  const double g = std::pow(gain(f, kStrokeHz, kFs), 2);
  const double w = 2 * kPi * kStrokeHz, h = 1.0 / kFs;
  const double dscale = std::sin(w * h) / h;  // replaces ω for a central difference
  double x_err = 0, v_err = 0, a_err = 0;
  for (Eigen::Index k = 200; k < 2200; ++k) {
    const double s = std::sin(w * k * h), co = std::cos(w * k * h);
    x_err = std::max(x_err, std::abs(c.x_mm[k] - g * kAmplitudeMm * s));
    v_err = std::max(v_err, std::abs(c.v_mm_s[k] - g * kAmplitudeMm * dscale * co));
    a_err = std::max(a_err, std::abs(c.a_mm_s2[k] + g * kAmplitudeMm * dscale * dscale * s));
  }
  // Edge transients decay like 0.82^k (< 1e-17 after 200 samples), so only rounding
  // remains: ~1e-14 mm on x, amplified by 1/(2h) = 400 per derivative (measured
  // 5e-14, 2e-12, 8e-10).
  INFO("x error " << x_err << " mm, v error " << v_err << " mm/s, a error " << a_err << " mm/s²");
  CHECK(x_err < 1e-10);
  CHECK(v_err < 1e-8);
  CHECK(a_err < 1e-5);
  // Sampled peaks of a 200-sample cycle miss the true peak by ≤ A(1 − cos(π/200)) ≈ 5e-4 mm.
  CHECK(c.stroke_amplitude_mm == Approx(g * kAmplitudeMm).margin(1e-3));
}

TEST_CASE("condition_run honours an explicit cut-off, causal mode and the cap",
          "[signal][condition]") {
  const mrid::RunTrace run = synthetic_run(2400);
  mrid::ConditionOptions options;
  options.cutoff_hz = 20.0;
  options.zero_phase = false;
  const mrid::ConditionedRun c = mrid::condition_run(run, options);
  CHECK(c.cutoff_hz == 20.0);
  CHECK_FALSE(c.zero_phase);
  const mrid::Biquad f = mrid::design_butterworth_lowpass2(20.0, kFs);
  // Centred on the span's mean, which the offset records.
  const Eigen::VectorXd x_causal = mrid::filter_causal(f, run.displacement_mm);
  CHECK((c.x_mm.array() + c.x_offset_mm - x_causal.array()).cwiseAbs().maxCoeff() < 1e-12);
  CHECK((c.force_n - mrid::filter_causal(f, run.force_n)).cwiseAbs().maxCoeff() == 0.0);
  // v is differentiated before centring: the constant drops out up to
  // rounding of x (1e-15 mm) amplified by 1/(2h) = 400.
  CHECK((c.v_mm_s - mrid::differentiate(c.x_mm, 1.0 / kFs)).cwiseAbs().maxCoeff() < 1e-10);

  // A 40 Hz stroke would ask for 360 Hz; the cap is 0.4 × 800 = 320 Hz.
  const mrid::ConditionedRun fast = mrid::condition_run(synthetic_run(800, 40.0), {});
  CHECK(fast.stroke_frequency_hz == Approx(40.0).margin(1e-6));
  CHECK(fast.cutoff_hz == Approx(320.0).epsilon(1e-12));
}

TEST_CASE("condition_run thesis mode reproduces the seed's procedure", "[signal][condition]") {
  mrid::ConditionOptions options;
  options.thesis = true;
  options.zero_phase = true;  // overridden by thesis mode
  for (const double fs : {800.0, 1600.0}) {
    const mrid::RunTrace run = synthetic_run(static_cast<Eigen::Index>(2 * fs), kStrokeHz, fs);
    const mrid::ConditionedRun c = mrid::condition_run(run, options);
    const double scale = fs / 800.0;
    CHECK_FALSE(c.zero_phase);
    CHECK(c.cutoff_hz == Approx(0.045 * fs).epsilon(1e-15));  // butter(2, 0.09)
    CHECK(c.span.first == std::lround(99 * scale));           // MATLAB 100
    CHECK(c.span.count == std::lround(251 * scale));          // 100:350
    CHECK(c.span.cycles == 0);
    const mrid::Biquad f = mrid::design_butterworth_lowpass2(0.045 * fs, fs);
    // Centred on the span's mean, which the offset records.
  const Eigen::VectorXd x_causal = mrid::filter_causal(f, run.displacement_mm);
  CHECK((c.x_mm.array() + c.x_offset_mm - x_causal.array()).cwiseAbs().maxCoeff() < 1e-12);
    CHECK((c.force_n - mrid::filter_causal(f, run.force_n)).cwiseAbs().maxCoeff() == 0.0);
    // Backward differences, the first sample copied from the second.
    for (Eigen::Index k = 1; k < c.x_mm.size(); ++k) {
      REQUIRE(c.v_mm_s[k] == Approx((c.x_mm[k] - c.x_mm[k - 1]) * fs).epsilon(1e-12));
      REQUIRE(c.a_mm_s2[k] ==
              Approx((c.v_mm_s[k] - c.v_mm_s[k - 1]) * fs).epsilon(1e-12).margin(1e-9));
    }
    CHECK(c.v_mm_s[0] == c.v_mm_s[1]);
    CHECK(c.a_mm_s2[0] == c.a_mm_s2[1]);
    const Eigen::VectorXd xs = c.x_mm.segment(c.span.first, c.span.count);
    CHECK(c.stroke_amplitude_mm == (xs.maxCoeff() - xs.minCoeff()) / 2.0);
  }
  // Exact 800 Hz thesis coefficients, so the first samples match MATLAB filter():
  // y0 = b0·x0, y1 = b0·x1 + b1·x0 − a1·y0.
  const mrid::Biquad seed = mrid::design_butterworth_lowpass2(36.0, 800.0);
  CHECK(seed.a[1] == Approx(-1.60413018).margin(1e-8));
}

TEST_CASE("condition_run thesis mode: record too short for 100:350", "[signal][condition]") {
  mrid::ConditionOptions options;
  options.thesis = true;
  // A 40 Hz stroke has enough cycles in 340 samples but the span needs 350.
  CHECK_THROWS_WITH(mrid::condition_run(synthetic_run(340, 40.0), options),
                    Contains(kFile) && Contains("100:350") && Contains("needs 350 samples") &&
                        Contains("has 340"));
  options.span.first_sample = 10;  // an explicit range still wins in thesis mode
  options.span.last_sample = 300;
  const mrid::ConditionedRun c = mrid::condition_run(synthetic_run(340, 40.0), options);
  CHECK(c.span.first == 10);
  CHECK(c.span.count == 291);
}

TEST_CASE("condition_run validation errors name the file and the detail", "[signal][condition]") {
  mrid::RunTrace run = synthetic_run(1600);
  SECTION("NaN force") {
    run.force_n[1234] = std::nan("");
    CHECK_THROWS_WITH(mrid::condition_run(run, {}),
                      Contains(kFile) && Contains("force sample 1234") && Contains("NaN"));
  }
  SECTION("infinite displacement") {
    run.displacement_mm[7] = INFINITY;
    CHECK_THROWS_WITH(mrid::condition_run(run, {}),
                      Contains(kFile) && Contains("displacement sample 7") && Contains("infinite"));
  }
  SECTION("length mismatch") {
    run.force_n.conservativeResize(1500);
    CHECK_THROWS_WITH(mrid::condition_run(run, {}),
                      Contains(kFile) && Contains("1600 samples") && Contains("force has 1500"));
  }
  SECTION("empty record") {
    run.force_n.resize(0);
    run.displacement_mm.resize(0);
    CHECK_THROWS_WITH(mrid::condition_run(run, {}), Contains(kFile) && Contains("no samples"));
  }
  SECTION("bad sample rate") {
    run.sample_rate_hz = -1.0;
    CHECK_THROWS_WITH(mrid::condition_run(run, {}),
                      Contains(kFile) && Contains("sample rate -1 Hz"));
  }
  SECTION("no excitation") {
    run.displacement_mm.setConstant(2.0);
    CHECK_THROWS_WITH(mrid::condition_run(run, {}), Contains(kFile) && Contains("no excitation"));
  }
  SECTION("less than one cycle") {
    run = synthetic_run(120);
    CHECK_THROWS_WITH(mrid::condition_run(run, {}),
                      Contains(kFile) && Contains("fewer samples than one stroke cycle") &&
                          Contains("120 samples"));
  }
  SECTION("negative cut-off") {
    mrid::ConditionOptions options;
    options.cutoff_hz = -3.0;
    CHECK_THROWS_WITH(mrid::condition_run(run, options),
                      Contains(kFile) && Contains("cut-off -3 Hz"));
  }
  SECTION("cut-off above Nyquist") {
    mrid::ConditionOptions options;
    options.cutoff_hz = 450.0;
    CHECK_THROWS_WITH(mrid::condition_run(run, options),
                      Contains(kFile) && Contains("cut-off 450 Hz") && Contains("Nyquist"));
  }
  SECTION("record shorter than filtfilt's padding") {
    // Alternating samples: two whole (2-sample) cycles in 6 samples, but filtfilt needs 7.
    run.displacement_mm = (Eigen::VectorXd(6) << -1, 1, -1, 1, -1, 1).finished();
    run.force_n = (Eigen::VectorXd(6) << 3, -2, 5, 1, 0, 4).finished();
    CHECK_THROWS_WITH(mrid::condition_run(run, {}),
                      Contains(kFile) && Contains("filtfilt") && Contains("6 samples"));
  }
  SECTION("span does not fit") {
    mrid::ConditionOptions options;
    options.span.cycles = 20;
    CHECK_THROWS_WITH(mrid::condition_run(run, options),
                      Contains(kFile) && Contains("20 whole cycles requested"));
  }
}

TEST_CASE("condition_run detects a force channel clipped at a rail", "[signal][condition]") {
  // A 1000 N, 4 Hz force with 0.5 N noise, through a 16-bit ADC.
  mrid::RunTrace run = synthetic_run(1600);
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.5);
  Eigen::VectorXd clean(1600), noisy(1600);
  for (Eigen::Index k = 0; k < 1600; ++k) {
    clean[k] = quantise(1000.0 * std::sin(2 * kPi * kStrokeHz * k / kFs + 0.3));
    noisy[k] = quantise(1000.0 * std::sin(2 * kPi * kStrokeHz * k / kFs + 0.3) + noise(rng));
  }
  SECTION("noisy quantised force is not clipping") {
    run.force_n = noisy;
    CHECK_NOTHROW(mrid::condition_run(run, {}));
  }
  SECTION("noise-free quantised force: peaks flat for ≤ 3 samples, not clipping") {
    run.force_n = clean;
    CHECK_NOTHROW(mrid::condition_run(run, {}));
  }
  SECTION("upper rail") {
    const double rail = quantise(800.0);
    run.force_n = noisy.cwiseMin(rail);
    CHECK_THROWS_WITH(mrid::condition_run(run, {}),
                      Contains(kFile) && Contains("force channel clipped at 799.") &&
                          Contains("consecutive samples at the rail") && Contains("larger range"));
  }
  SECTION("lower rail") {
    run.force_n = noisy.cwiseMax(quantise(-950.0));
    CHECK_THROWS_WITH(mrid::condition_run(run, {}), Contains(kFile) &&
                                                        Contains("force channel clipped at -950") &&
                                                        Contains("load cell saturated"));
  }
  SECTION("a 4-sample flat extreme is still accepted") {
    run.force_n = noisy;
    Eigen::Index peak;
    const double top = noisy.maxCoeff(&peak);
    const Eigen::Index start = std::min<Eigen::Index>(peak, 1600 - 4);
    run.force_n.segment(start, 4).setConstant(top);
    CHECK_NOTHROW(mrid::condition_run(run, {}));
    run.force_n.segment(std::min<Eigen::Index>(start, 1600 - 5), 5).setConstant(top);
    CHECK_THROWS_WITH(mrid::condition_run(run, {}), Contains("5 consecutive samples"));
  }
  SECTION("constant force channel") {
    run.force_n.setConstant(0.0);
    CHECK_THROWS_WITH(mrid::condition_run(run, {}),
                      Contains(kFile) && Contains("force channel is constant at 0 N") &&
                          Contains("1600 samples"));
  }
}

namespace {

// Displacement through a 16-bit ADC over ±10 V at 1 mm/V (0.3 µm steps).
Eigen::VectorXd quantise_mm(const Eigen::VectorXd& x) {
  const double lsb = 20.0 / 65536.0;
  return (x / lsb).array().round() * lsb;
}

bool warns_of_clipping(const mrid::ConditionedRun& c) {
  for (const std::string& w : c.warnings)
    if (w.find("displacement channel clipped") != std::string::npos) return true;
  return false;
}

}  // namespace

TEST_CASE("condition_run warns of a displacement channel clipped inside the span", "[signal][condition]") {
  mrid::RunTrace run = synthetic_run(2400);  // 1 mm ± 4 mm, 4 Hz, 12 cycles
  const Eigen::VectorXd x = quantise_mm(run.displacement_mm);
  std::mt19937 rng(5);
  std::normal_distribution<double> lsb_noise(0.0, 2.0 * 20.0 / 65536.0);  // 2 ADC steps
  Eigen::VectorXd noisy(x.size());
  for (Eigen::Index k = 0; k < x.size(); ++k) noisy[k] = run.displacement_mm[k] + lsb_noise(rng);
  noisy = quantise_mm(noisy);
  SECTION("quantised, noise-free: flat tops of one or two samples, no clip") {
    run.displacement_mm = x;
    CHECK_FALSE(warns_of_clipping(mrid::condition_run(run, {})));
  }
  SECTION("a slow stroke's long flat tops are entered by one ADC step: no clip") {
    // 0.2 Hz at 800 Hz: the top stays within one 0.3 µm step for ~14 samples.
    run = synthetic_run(16000, 0.2);
    run.displacement_mm = quantise_mm(run.displacement_mm);
    const double top = run.displacement_mm.maxCoeff();
    Eigen::Index flat = 0, longest = 0;
    for (double v : run.displacement_mm) longest = std::max(longest, flat = v == top ? flat + 1 : 0);
    REQUIRE(longest >= 5);  // as long as a clip's run: only the entering step tells them apart
    CHECK_FALSE(warns_of_clipping(mrid::condition_run(run, {})));
  }
  SECTION("4 significant digits: 0.01 mm steps above 10 mm, 0.001 mm below; no clip") {
    run = synthetic_run(16000, 0.5);
    for (Eigen::Index k = 0; k < run.displacement_mm.size(); ++k) {
      char text[32];
      std::snprintf(text, sizeof text, "%.4g", 5.0 + 2.0 * (run.displacement_mm[k] - 1.0));  // 5 ± 8 mm
      run.displacement_mm[k] = std::stod(text);
    }
    CHECK_FALSE(warns_of_clipping(mrid::condition_run(run, {})));
  }
  SECTION("an actuator at rest at the bottom of its travel before and after the test: no clip") {
    // Whole cycles from the bottom (phase −π/2) back to it, the rests at the same ADC code.
    const Eigen::VectorXd cycles = quantise_mm(stroke(2400, kStrokeHz, kFs, 1.0, -kPi / 2));
    Eigen::VectorXd rest = Eigen::VectorXd::Constant(1600, cycles[0]);
    Eigen::VectorXd with_rests(rest.size() * 2 + cycles.size());
    with_rests << rest, cycles, rest;
    run.displacement_mm = with_rests;
    const Eigen::VectorXd force = run.force_n;
    run.force_n.resize(with_rests.size());
    for (Eigen::Index k = 0; k < with_rests.size(); ++k) run.force_n[k] = force[k % force.size()];
    mrid::ConditionOptions all;
    all.span.first_sample = 0;
    CHECK_FALSE(warns_of_clipping(mrid::condition_run(run, all)));
  }
  SECTION("an LVDT at its rails, both ends of the stroke clipped: warned, naming the file and the way out") {
    run.displacement_mm = noisy.cwiseMin(4.0).cwiseMax(-2.0);
    const mrid::ConditionedRun c = mrid::condition_run(run, {});
    REQUIRE(warns_of_clipping(c));
    CHECK_THAT(c.warnings.back(), Contains(kFile) && Contains("window_s"));
  }
  SECTION("one rail, and a record that stops while clipped") {
    run.displacement_mm = noisy.cwiseMin(3.5);
    CHECK(warns_of_clipping(mrid::condition_run(run, {})));
    // Smaller strokes, then a last one to 5 mm clipped at 3.5 mm, the record cut inside the clip.
    Eigen::Index top;
    noisy.tail(200).maxCoeff(&top);
    top += noisy.size() - 200;
    const Eigen::Index n = top + 6;
    run.displacement_mm = quantise_mm(0.6 * noisy.head(n));
    run.displacement_mm.tail(40) = noisy.segment(n - 40, 40).cwiseMin(3.5);
    run.force_n.conservativeResize(n);
    mrid::ConditionOptions all;
    all.span.first_sample = 0;
    CHECK(warns_of_clipping(mrid::condition_run(run, all)));
  }
  SECTION("clips outside an explicit span are not counted") {
    // Strokes to 3.75 mm, then 2 cycles to 5 mm that a rail at 4.5 mm clips.
    run.displacement_mm = quantise_mm(0.75 * noisy);
    run.displacement_mm.tail(400) = noisy.tail(400).cwiseMin(4.5);
    mrid::ConditionOptions before;
    before.span.first_sample = 0;
    before.span.last_sample = 1999;
    CHECK_FALSE(warns_of_clipping(mrid::condition_run(run, before)));
    mrid::ConditionOptions all;
    all.span.first_sample = 0;
    CHECK(warns_of_clipping(mrid::condition_run(run, all)));
  }
}

TEST_CASE("condition_run warns when force and velocity are anti-correlated (a reversed sign)", "[signal][condition]") {
  mrid::RunTrace run = synthetic_run(2400);  // a damper: r(F, v) ≈ 1
  const auto sign_warning = [](const mrid::ConditionedRun& c) {
    for (const std::string& w : c.warnings)
      if (w.find("anti-correlated") != std::string::npos) return w;
    return std::string();
  };
  CHECK(sign_warning(mrid::condition_run(run, {})).empty());
  run.force_n = -run.force_n;  // a load cell read the other way round
  const std::string w = sign_warning(mrid::condition_run(run, {}));
  CHECK_THAT(w, Contains(kFile) && Contains("r = -0.9") && Contains("force_n_per_volt"));
  run.displacement_mm = -run.displacement_mm;  // both reversed: a damper again
  CHECK(sign_warning(mrid::condition_run(run, {})).empty());
}
