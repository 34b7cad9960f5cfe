// The real recordings in fixtures/real (UTFSM MR damper, three sine strokes ×
// five currents, DAQ exports as recorded): mrid must fit them as they are.
// The numbers checked here are the targets; what the data allow is
// explained where the bound is set.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "fit/folds.h"
#include "fit/pipeline.h"
#include "fit/validate.h"
#include "signal/steady.h"
#include "tables/tables.h"

namespace {

const std::filesystem::path kReal = std::filesystem::path(MRID_SOURCE_DIR) / "fixtures" / "real";

struct RealFit {
  mrid::Campaign campaign;
  std::vector<mrid::ConditionedRun> runs;
  mrid::FitSummary summary;
};

const RealFit& real_fit() {
  static const RealFit fit = [] {
    RealFit f;
    f.campaign = mrid::load_campaign(kReal);
    f.runs = mrid::condition_campaign(f.campaign, mrid::condition_options({}));
    f.summary = mrid::fit_campaign(f.runs, {});
    return f;
  }();
  return fit;
}

bool is_file(const mrid::ConditionedRun& run, const char* name) {
  return std::filesystem::path(run.file).filename() == name;
}

}  // namespace

TEST_CASE("real sine recordings: every run converges from automatic starts", "[real][fit]") {
  const RealFit& f = real_fit();
  REQUIRE(f.summary.runs.size() == 15);
  for (const mrid::RunFit& r : f.summary.runs) {
    INFO(r.file << " segment " << r.segment.value_or(-1) << ": " << r.termination);
    CHECK(r.converged);
    CHECK(r.r2 > 0.95);
  }
  CHECK(f.summary.joint.converged);
}

TEST_CASE("real sine recordings: the window holds only full-amplitude cycles, after the "
          "lead-in and ramp", "[real][signal]") {
  const RealFit& f = real_fit();
  for (const mrid::ConditionedRun& run : f.runs) {
    INFO(run.file << " segment " << run.segment.value_or(-1));
    CHECK(run.span_source == mrid::SpanSource::kSteady);
    // Each acquisition holds 4 (25 mm, 4 s cycles) or 9–10 steady cycles.
    CHECK(run.span.cycles >= (is_file(run, "raw_sine_ME25mm0x25Hz.txt") ? 4 : 8));
    // The LVDT sits near −30 mm (README of the recordings).
    CHECK(run.x_offset_mm == Approx(-30.0).margin(0.3));
    // Independently of the detector's tolerance: every cycle in the window
    // reaches 99 % of the record's largest amplitude at both extremes, and
    // the record before the window starts at rest (the lead-in).
    const Eigen::VectorXd window = run.x_mm.segment(run.span.first, run.span.count);
    const double largest = 0.5 * (run.x_mm.maxCoeff() - run.x_mm.minCoeff());
    for (const mrid::StrokeCycle& c : mrid::stroke_cycles(window)) {
      CHECK(c.high_mm > 0.99 * largest - 1e-3);
      CHECK(c.low_mm < -0.99 * largest + 1e-3);
    }
    const Eigen::VectorXd lead = run.x_mm.head(run.span.first / 4);
    CHECK(lead.maxCoeff() - lead.minCoeff() < 0.05 * largest);
  }
}

TEST_CASE("real sine recordings: per-run error of the thesis model", "[real][fit]") {
  const RealFit& f = real_fit();
  for (std::size_t i = 0; i < f.runs.size(); ++i) {
    const mrid::RunFit& r = f.summary.runs[i];
    INFO(r.file << " segment " << r.segment.value_or(-1) << ": nrmse " << 100 * r.nrmse << " %");
    if (is_file(f.runs[i], "raw_sine_ME10mm2Hz.txt")) {
      CHECK(r.nrmse <= 0.045);  // issue target; hand-cropped and centred gives 3.6–4.0 %
    } else if (is_file(f.runs[i], "raw_sine_ME25mm0x25Hz.txt")) {
      CHECK(r.nrmse <= 0.07);   // issue target at 200 Hz
    } else {
      // 2 mm at 5 Hz, 40 samples per cycle: the measured loop has a notch at
      // ±400 N on each reversal (lost motion) that no Bouc-Wen loop follows;
      // mrid reaches 4.9–6.6 % here (hand-cropped, mrid 0.1.0: 6–18 %).
      CHECK(r.nrmse <= 0.10);
    }
  }
}

TEST_CASE("real sine recordings: three strokes in one campaign, tables need --stroke",
          "[real][tables]") {
  const RealFit& f = real_fit();
  const std::vector<mrid::Stroke> strokes = mrid::distinct_strokes(f.runs);
  REQUIRE(strokes.size() == 3);
  // Nominal 10 mm / 2 Hz, 25 mm / 0.25 Hz, 2 mm / 5 Hz (the amplitudes the
  // rig reached: 9.63, 24.85, 1.64 mm; the periods: 492, 784 and 39 samples).
  CHECK(strokes[0].frequency_hz == Approx(2.03).margin(0.01));
  CHECK(strokes[0].amplitude_mm == Approx(9.63).margin(0.05));
  CHECK(strokes[1].frequency_hz == Approx(0.255).margin(0.002));
  CHECK(strokes[1].amplitude_mm == Approx(24.85).margin(0.1));
  CHECK(strokes[2].frequency_hz == Approx(5.1).margin(0.05));
  CHECK(strokes[2].amplitude_mm == Approx(1.64).margin(0.02));

  mrid::FitRecord record;
  record.strokes = strokes;
  record.summary = f.summary;
  CHECK_FALSE(record.has_single_stroke());
  mrid::TableOptions options;
  CHECK_THROWS_WITH(mrid::table_stroke(record, options, "fit.json"),
                    Catch::Matchers::Contains("fit.json") &&
                        Catch::Matchers::Contains("holds 3 strokes") &&
                        Catch::Matchers::Contains("--stroke F,X"));
  options.stroke = strokes[0];
  const mrid::TableSet tables = mrid::build_tables(f.summary.joint.model, *options.stroke, options);
  CHECK(tables.peak_velocity_mm_s == Approx(strokes[0].peak_velocity_mm_s()));
}

TEST_CASE("real sine recordings: the joint model predicts every run of the campaign",
          "[real][validate]") {
  const RealFit& f = real_fit();
  // One joint model for all three strokes (A, c0, α, k0 varying with current).
  // The 10 mm runs: the 7 %. The 25 mm runs: one parameter set fitted
  // to only the two runs of a current at 10 mm and 25 mm already leaves
  // 7.4 % (0 A), 8.5 % (0.5 A) and 9.0 % (1 A) on the 25 mm one — the thesis
  // model's post-yield force rises linearly with velocity, the damper's does
  // not — so no stroke-independent thesis model reaches 7 % there; mrid's
  // joint model reaches 6.6–9.1 %: allow 10 %. The 2 mm runs (their own
  // notch, see above): 8.3–10 %, allow 11 %.
  for (const mrid::ConditionedRun& run : f.runs) {
    const mrid::RunValidation v = mrid::validate_run(f.summary.joint.model, run);
    INFO(run.file << " " << run.current_a << " A: nrmse " << 100 * v.scores.nrmse << " %");
    const double bound = is_file(run, "raw_sine_ME10mm2Hz.txt")      ? 0.07
                         : is_file(run, "raw_sine_ME25mm0x25Hz.txt") ? 0.10
                                                                     : 0.11;
    CHECK(v.scores.nrmse <= bound);
  }
}

TEST_CASE("real sine recordings: a shear-thinning viscous term predicts the fastest stroke from the slower ones",
          "[real][validate]") {
  // Fitted to the 25 mm / 0.25 Hz and 2 mm / 5 Hz strokes (up to 53 mm/s as measured; 63 nominal),
  // each family's joint model (its default degrees) predicts the 10 mm / 2 Hz
  // stroke (123 mm/s). boucwen-tanh's post-yield force rises linearly with
  // speed, at the slope of the slow strokes: at 1 A it overshoots (measured
  // 21.0 % of peak). boucwen-power's c0·ẋ·(ẋ²+v0²)^((m−1)/2) bends it
  // (m = 0.32 fitted): 9.2 % at 1 A, 10.2 % at worst (0.25 A). The bounds sit
  // 2–3 points from both, far enough for other machines' rounding and too
  // close for a linear slope to pass.
  const RealFit& f = real_fit();
  const std::vector<mrid::Fold> folds = mrid::stroke_folds(f.runs);
  const auto fast = std::find_if(folds.begin(), folds.end(), [](const mrid::Fold& fold) {
    return is_file(fold.test.front(), "raw_sine_ME10mm2Hz.txt");
  });
  REQUIRE(fast != folds.end());
  REQUIRE(fast->test.size() == 5);
  const mrid::Family& linear = *mrid::find_family("boucwen-tanh");
  const mrid::Family& thinning = *mrid::find_family("boucwen-power");
  const mrid::FamilyFitOptions o;
  std::vector<mrid::FamilyRunFit> linear_fits, thinning_fits;
  for (const mrid::ConditionedRun& run : fast->train) {
    linear_fits.push_back(mrid::fit_family_run(linear, run, o));
    thinning_fits.push_back(mrid::fit_family_run(thinning, run, o, &linear_fits.back()));
  }
  const mrid::FoldResult tanh = mrid::fit_fold(linear, *fast, linear_fits, o, nullptr);
  const mrid::FoldResult power = mrid::fit_fold(thinning, *fast, thinning_fits, o, &tanh.model);
  REQUIRE(tanh.converged);
  REQUIRE(power.converged);
  const double m = power.model.at(1.0)[3];
  INFO("boucwen-tanh at 1 A " << 100 * tanh.nrmse.back() << " %; boucwen-power at 1 A "
                              << 100 * power.nrmse.back() << " %, worst " << 100 * mrid::worst_of(power.nrmse)
                              << " %, m = " << m);
  CHECK(fast->test.back().current_a == 1.0);
  CHECK(tanh.nrmse.back() > 0.18);
  CHECK(power.nrmse.back() < 0.12);
  CHECK(mrid::worst_of(power.nrmse) < 0.13);
  CHECK(m < 0.8);  // shear thinning, not the linear slope (m = 1) it started from
}

TEST_CASE("real sine recordings: the default table axes hold every velocity and force of the joint model",
          "[real][tables]") {
  const RealFit& f = real_fit();
  mrid::FitRecord record;
  record.strokes = mrid::distinct_strokes(f.runs);
  record.summary = f.summary;
  REQUIRE(record.strokes.size() == 3);
  const mrid::CurrentModel& m = f.summary.joint.model;
  for (const mrid::Stroke& stroke : record.strokes) {
    INFO("stroke " << stroke.frequency_hz << " Hz, " << stroke.amplitude_mm << " mm");
    mrid::TableOptions options;
    options.stroke = stroke;
    mrid::resolve_table_axes(record, stroke, {}, options);
    const mrid::TableSet t = mrid::build_tables(record, options);
    // The fitted currents, 0 … 1 A, and nothing beyond them.
    CHECK(t.current_a.front() == 0.0);
    CHECK(t.current_a.back() == 1.0);
    // Independent of the tables' own sampling: the steady loop at 4096
    // phases per cycle, at every 0.05 A of the fitted range.
    double f_lo = 1e300, f_hi = -1e300, v_peak = 0;
    for (int k = 0; k <= 20; ++k) {
      const mrid::SteadyLoop loop = mrid::steady_state_loop(m.at(0.05 * k), stroke, 4096);
      f_lo = std::min(f_lo, loop.force_n.minCoeff());
      f_hi = std::max(f_hi, loop.force_n.maxCoeff());
      v_peak = std::max(v_peak, loop.v_mm_s.cwiseAbs().maxCoeff());
    }
    INFO("loop: |v| <= " << v_peak << " mm/s, F in " << f_lo << " … " << f_hi << " N; axes "
                         << t.velocity_mm_s.front() << " … " << t.velocity_mm_s.back() << " mm/s, "
                         << t.force_n.front() << " … " << t.force_n.back() << " N");
    CHECK(t.velocity_mm_s.front() <= -v_peak);
    CHECK(t.velocity_mm_s.back() >= v_peak);
    CHECK(t.force_n.front() <= f_lo);
    CHECK(t.force_n.back() >= f_hi);
    // Round steps, and not so coarse that the axes are a handful of cells.
    CHECK(t.velocity_mm_s.size() > 100);
    CHECK(t.force_n.size() > 100);
    CHECK(t.warnings.empty());  // nothing beyond the axes, nothing beyond the fitted currents
    WARN("stroke " << stroke.frequency_hz << " Hz, " << stroke.amplitude_mm << " mm: axes "
                   << t.velocity_mm_s.front() << " … " << t.velocity_mm_s.back() << " mm/s ("
                   << t.velocity_mm_s.size() << "), " << t.current_a.front() << " … " << t.current_a.back()
                   << " A (" << t.current_a.size() << "), " << t.force_n.front() << " … " << t.force_n.back()
                   << " N (" << t.force_n.size() << "); saturated inverse cells "
                   << 100 * mrid::saturated_fraction(t) << " %");
  }
}
