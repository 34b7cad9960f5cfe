// What real rigs add around the steady stroke — an LVDT offset, seconds at
// rest, amplitude ramps, pauses, several acquisitions per DAQ export — each
// generated with a known truth (model/synth.h RigProfile, CVODE truth force)
// and checked against it: the window found, the offset removed, the fit.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "fit/fit.h"
#include "fit/pipeline.h"
#include "io/campaign.h"
#include "model/synth.h"
#include "report/truth_compare.h"
#include "signal/condition.h"
#include "test_io_support.h"
#include "fit/fit_json.h"

namespace {

constexpr double kFs = 800.0;
const mrid::Stroke kStroke{4.0, 4.0};

// 2 s at rest, 3 ramp cycles up, 12 held, 3 down, 1 s at rest, 30 mm below zero.
mrid::SynthOptions rig_options(double current_a) {
  mrid::SynthOptions o;
  o.stroke = kStroke;
  o.sample_rate_hz = kFs;
  o.currents_a = {current_a};
  o.profile.offset_mm = -30.0;
  o.profile.lead_in_s = 2.0;
  o.profile.ramp_up_cycles = 3.0;
  o.profile.hold_cycles = 12.0;
  o.profile.ramp_down_cycles = 3.0;
  o.duration_s = 2.0 + 18.0 / kStroke.frequency_hz + 1.0;
  // 16-bit over ±10 V at 10 mm/V (a −30 mm offset needs the range): 3 µm steps.
  o.mm_per_volt = 10.0;
  return o;
}

mrid::RunTrace trace_of(const mrid::SynthRun& r, const mrid::SynthOptions& o) {
  mrid::RunTrace t;
  t.current_a = r.current_a;
  t.file = "synthetic_rig.csv";
  t.sample_rate_hz = o.sample_rate_hz;
  t.displacement_mm = r.C1V * o.mm_per_volt;
  t.force_n = r.C2V * o.newton_per_volt;
  return t;
}

double fitted_loop_error(const mrid::ConditionedRun& run, const mrid::SynthRun& truth) {
  const mrid::RunFit fit = mrid::fit_run(run, {});
  REQUIRE(fit.converged);
  return mrid::loop_error_fraction(truth.truth, fit.params.value, kStroke);
}

}  // namespace

TEST_CASE("synthetic rig: the window is the held cycles, without lead-in or ramps, and the "
          "offset is removed", "[real][signal]") {
  const mrid::SynthOptions o = rig_options(0.6);
  const mrid::SynthRun truth = mrid::generate_synthetic_campaign(o).front();
  const mrid::ConditionedRun run = mrid::condition_run(trace_of(truth, o), {});
  CHECK(run.span_source == mrid::SpanSource::kSteady);
  // The hold starts at 2.75 s (sample 2200) with an upward centre crossing and
  // lasts exactly 12 cycles (200 samples each); the ramp cycles on either side
  // miss the held extremes by ≥ 8 % and the 2 % tolerance leaves them out.
  CHECK(run.span.cycles == 12);
  CHECK(std::abs(run.span.first - 2200) <= 1);
  CHECK(std::abs(run.span.first + run.span.count - 4600) <= 1);
  // The offset is the mean over whole held cycles: exact but for the 5 µm LVDT
  // noise averaged over 2400 samples (0.1 µm) and the 3 µm ADC step.
  CHECK(run.x_offset_mm == Approx(-30.0).margin(5e-3));
  CHECK(run.warnings.empty());
  // With the offset gone, k0·x and f0 are separate and the fit recovers the
  // truth's loop; the noise (3 N + 2 N hum on ≈ 200 N) gives ≈ 0.06 % on the
  // bench fixture: allow 0.5 %.
  CHECK(fitted_loop_error(run, truth) < 0.005);
}

TEST_CASE("synthetic rig: a pause inside the record splits it, the longer hold is fitted",
          "[real][signal]") {
  mrid::SynthOptions o = rig_options(0.3);
  o.profile.hold_cycles = 5.0;
  o.profile.pause_s = 1.0;
  o.profile.hold2_cycles = 9.0;
  o.duration_s = 2.0 + (3.0 + 5.0 + 9.0 + 3.0) / kStroke.frequency_hz + 1.0 + 1.0;
  const mrid::SynthRun truth = mrid::generate_synthetic_campaign(o).front();
  const mrid::ConditionedRun run = mrid::condition_run(trace_of(truth, o), {});
  // Second hold: from 2 + 8/4 + 1 = 5 s (sample 4000) for 9 cycles. The stroke
  // resumes upwards from rest at its centre, where no crossing is armed (that
  // takes a dip 10 % of the amplitude below the centre): the first cycle after
  // the pause is not counted, so the window is cycles 2–9 of the hold.
  CHECK(run.span.cycles == 8);
  CHECK(std::abs(run.span.first - 4200) <= 1);
  CHECK(std::abs(run.span.first + run.span.count - 5800) <= 1);
  CHECK(run.x_offset_mm == Approx(-30.0).margin(5e-3));
  CHECK(fitted_loop_error(run, truth) < 0.005);
}

TEST_CASE("synthetic rig: fewer than 3 steady cycles is a warning, no steady part falls back",
          "[real][signal]") {
  mrid::SynthOptions o = rig_options(0.3);
  o.profile.hold_cycles = 2.0;
  o.duration_s = 2.0 + 8.0 / kStroke.frequency_hz + 1.0;
  const mrid::SynthRun truth = mrid::generate_synthetic_campaign(o).front();
  const mrid::ConditionedRun few = mrid::condition_run(trace_of(truth, o), {});
  CHECK(few.span.cycles == 2);
  REQUIRE(few.warnings.size() == 1);
  CHECK_THAT(few.warnings.front(), Catch::Matchers::Contains("only 2 steady stroke cycle"));

  // A ramp up straight into a ramp down: no two cycles share an amplitude.
  o.profile.hold_cycles = 0.0;
  o.profile.ramp_up_cycles = 6.0;
  o.profile.ramp_down_cycles = 6.0;
  o.duration_s = 2.0 + 12.0 / kStroke.frequency_hz + 1.0;
  const mrid::SynthRun ramp = mrid::generate_synthetic_campaign(o).front();
  const mrid::ConditionedRun none = mrid::condition_run(trace_of(ramp, o), {});
  // The cycles near the top differ by 1/6 of the amplitude from one to the
  // next, so none is within 2 % of the held (median) extremes: no steady part,
  // a warning, and the pre-window behaviour (skip one cycle, keep the rest).
  CHECK(none.span_source == mrid::SpanSource::kSkip);
  REQUIRE(none.warnings.size() == 1);
  CHECK_THAT(none.warnings.front(), Catch::Matchers::Contains("no steady part found"));
}

namespace {

// A DAQ export as the UTFSM rig writes it: 7-line preamble, sample number,
// date/time, two channels, an events column on the first and last row of each
// acquisition; acquisitions one after another.
void write_daq_export(const std::filesystem::path& file, const std::vector<mrid::SynthRun>& runs,
                      const mrid::SynthOptions& o) {
  std::ofstream out(file, std::ios::binary);
  out << "Header Size:  7\r\nVersion:  2\r\nSampling Interval:  0.00125\r\n"
      << "Sampling Rate:  800\r\nSample Count:  0\r\nDevice Serial Number:  0\r\n"
      << "Sample Number, Date/Time, CHANNEL0, CHANNEL1, Events\r\n";
  long number = 1;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const Eigen::Index n = runs[r].C1V.size();
    for (Eigen::Index k = 0; k < n; ++k, ++number) {
      char line[160];
      std::snprintf(line, sizeof line, "%10ld,   05/13/2022 05:00:29.714 PM, %.6f, %.6f", number,
                    runs[r].C1V[k], runs[r].C2V[k]);
      out << line;
      if (k == 0) out << (r == 0 ? ", DAQ Start" : ", DAQ Resume");
      if (k == n - 1) out << ", DAQ Pause";
      out << "\r\n";
    }
  }
  (void)o;
}

}  // namespace

TEST_CASE("synthetic rig: a DAQ export with two acquisitions is read and fitted per segment",
          "[real][io][fit]") {
  mrid::testing::TempDir dir;
  std::vector<mrid::SynthRun> runs;
  const mrid::SynthOptions o = rig_options(0.2);
  for (double current : {0.2, 0.9}) {
    mrid::SynthOptions oi = rig_options(current);
    oi.seed = current > 0.5 ? 7 : 3;
    runs.push_back(mrid::generate_synthetic_campaign(oi).front());
  }
  write_daq_export(dir / "export.txt", runs, o);
  mrid::testing::write_file(dir / "campaign.toml",
                            "sample_rate_hz = 800\n"
                            "[calibration]\ndisplacement_mm_per_volt = 10.0\nforce_n_per_volt = 1000.0\n"
                            "[columns]\ndisplacement = \"CHANNEL0\"\nforce = \"CHANNEL1\"\n"
                            "events = \"Events\"\n"
                            "[[run]]\nfile = \"export.txt\"\nsegment = 1\ncurrent_a = 0.9\n"
                            "[[run]]\nfile = \"export.txt\"\nsegment = 0\ncurrent_a = 0.2\n");
  const mrid::Campaign campaign = mrid::load_campaign(dir.path());
  REQUIRE(campaign.runs.size() == 2);
  const std::vector<mrid::ConditionedRun> conditioned =
      mrid::condition_campaign(campaign, mrid::condition_options({}));
  const mrid::FitSummary summary = mrid::fit_campaign(conditioned, {});
  for (std::size_t i = 0; i < 2; ++i) {
    const mrid::SynthRun& truth = runs[i];  // sorted by current: segment 0 (0.2 A) first
    INFO("segment " << i);
    CHECK(conditioned[i].segment == static_cast<int>(i));
    CHECK(conditioned[i].current_a == truth.current_a);
    // The export's 6 decimals in volts are 10 µm at 10 mm/V and 1 mN at 1000 N/V:
    // below the noise, so the same window and accuracy as the in-memory run.
    CHECK(conditioned[i].span.cycles == 12);
    CHECK(std::abs(conditioned[i].span.first - 2200) <= 1);
    CHECK(conditioned[i].x_offset_mm == Approx(-30.0).margin(5e-3));
    REQUIRE(summary.runs[i].converged);
    CHECK(mrid::loop_error_fraction(truth.truth, summary.runs[i].params.value, kStroke) < 0.005);
  }
}

TEST_CASE("synthetic campaign of two strokes: repeated currents, two sample rates, one joint "
          "model that matches the truth at both strokes", "[real][fit]") {
  mrid::Campaign campaign;
  campaign.source = "two-strokes";
  const std::vector<double> currents{0.0, 0.4, 0.8, 1.1};
  struct Condition {
    mrid::Stroke stroke;
    double fs;
  };
  const Condition conditions[] = {{{4.0, 4.0}, 800.0}, {{1.0, 10.0}, 400.0}};
  for (const Condition& c : conditions) {
    mrid::SynthOptions o = rig_options(0.0);
    o.stroke = c.stroke;
    o.sample_rate_hz = c.fs;
    o.currents_a = currents;
    o.duration_s = 2.0 + 18.0 / c.stroke.frequency_hz + 1.0;
    for (const mrid::SynthRun& r : mrid::generate_synthetic_campaign(o)) {
      campaign.runs.push_back(trace_of(r, o));
      campaign.runs.back().file = "stroke_" + std::to_string(c.stroke.frequency_hz) + ".csv";
    }
  }
  const mrid::FitRecord record = mrid::fit_campaign_record(campaign, {}, "test");
  REQUIRE(record.summary.runs.size() == 8);
  REQUIRE(record.strokes.size() == 2);
  CHECK_FALSE(record.has_single_stroke());
  CHECK(record.summary.all_converged());
  const mrid::SynthTruth truth;
  for (const Condition& c : conditions) {
    for (double current : currents) {
      INFO(c.stroke.frequency_hz << " Hz, " << current << " A");
      // Both strokes' steady loops from one joint model: the per-run
      // accuracy on the bench fixture is 0.06 %, the joint 0.02 %; allow 0.5 %.
      CHECK(mrid::loop_error_fraction(truth.at(current), record.summary.joint.model.at(current),
                                      c.stroke) < 0.005);
    }
  }
  // The α(I) polynomial goes through all eight per-run values: four
  // currents, each twice, still give the full cubic.
  CHECK(record.summary.alpha_poly.residuals.size() == 8);
}
