// Validation (fit/validate.h): the score definitions in closed form, a fit
// predicting campaigns of known truth to their noise floor, a miscalibrated
// campaign scored as the miscalibration predicts, and the level diagnosis and
// calibration (fit/level.h) recovering a known drift.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "core/error.h"
#include "fit/pipeline.h"
#include "fit/validate.h"
#include "fit/validate_json.h"
#include "fit_test_support.h"

using namespace mrid;
namespace fs = std::filesystem;

namespace {

const fs::path kBench = fs::path(MRID_SOURCE_DIR) / "fixtures" / "bench";
const fs::path kCsv = fs::path(MRID_SOURCE_DIR) / "fixtures" / "csv";

// The fixtures' load-cell noise (truth.json "noise"): 3 N white plus a 2 N
// 50 Hz hum, RMS √(3² + 2²/2) = 3.32 N (the 16-bit ADC adds 0.09 N). A
// perfect model scored against the unfiltered force has exactly this RMSE.
constexpr double kForceNoiseRmsN = 3.317;

const FitRecord& bench_fit() {
  static const FitRecord record = fit_campaign_record(load_campaign(kBench), {}, "test");
  return record;
}

// The model that generated a synthetic_run, as a current-independent CurrentModel.
CurrentModel constant_model(const BoucWenParams& p) {
  CurrentModel m;
  m.shape = shape_of(p);
  m.c0 = p.c0;
  m.f0 = p.f0;
  m.alpha.coefficients = {p.alpha};
  m.k0.coefficients = {p.k0};
  return m;
}

BoucWenParams thesis_like_params() {
  BoucWenParams p;
  p.gamma = 0.6;
  p.beta = 0.4;
  p.A = 1.0;
  p.c0 = 1.2;
  p.k0 = 2.0;
  p.alpha = 150.0;
  p.f0 = -8.0;
  return p;
}

double rms(const Eigen::VectorXd& y) { return std::sqrt(y.squaredNorm() / y.size()); }

}  // namespace

TEST_CASE("scores of a constant force offset, in closed form") {
  // Whole cycles of a sinusoid around a mean: SST = N·amplitude²/2 exactly.
  const Eigen::Index n = 800;
  const double amplitude = 300.0, mean = 20.0, offset = 5.0;
  Eigen::VectorXd measured(n);
  for (Eigen::Index k = 0; k < n; ++k) measured[k] = mean + amplitude * std::sin(2 * M_PI * 4 * k / 800.0);
  const Eigen::VectorXd predicted = measured.array() + offset;

  const PredictionScores s = score_prediction(measured, predicted);
  const double peak = measured.cwiseAbs().maxCoeff();
  CHECK(peak == Approx(mean + amplitude).epsilon(1e-12));
  CHECK(s.samples == n);
  CHECK(s.rmse_n == Approx(offset).epsilon(1e-12));
  CHECK(s.nrmse == Approx(offset / peak).epsilon(1e-12));
  CHECK(s.nrmse_offset_free == Approx(0.0).margin(1e-12));
  CHECK(s.r2 == Approx(1.0 - offset * offset / (amplitude * amplitude / 2)).epsilon(1e-9));
  CHECK(s.nrmse_sd == Approx(offset / (amplitude / std::sqrt(2.0))).epsilon(1e-9));  // SD = amplitude/√2

  // An exact prediction, and a sign flip: R² = 1 − 4·SST/SST = −3.
  CHECK(score_prediction(measured, measured).nrmse == 0.0);
  const Eigen::VectorXd flipped = 2 * mean - measured.array();
  CHECK(score_prediction(measured, flipped).r2 == Approx(-3.0).epsilon(1e-9));
  CHECK(score_prediction(measured, flipped).nrmse_sd == Approx(2.0).epsilon(1e-9));
  CHECK_THROWS_AS(score_prediction(measured, measured.head(10)), mrid::Error);
}

TEST_CASE("validate_run predicts from z = 0 at the first sample and scores only the window") {
  const BoucWenParams p = thesis_like_params();
  // Noise-free record simulated from z = 0 at t = 0: the prediction repeats it exactly.
  ConditionedRun run = testing::synthetic_run(p, 0.5, 0.0, 1);
  const double offset = 7.0;
  run.force_raw_n.array() += offset;  // the load cell's zero moved
  run.force_raw_n.head(run.span.first).array() += 1000.0;  // outside the window: not scored
  const RunValidation v = validate_run(constant_model(p), run);

  const Eigen::VectorXd window = run.force_raw_n.segment(run.span.first, run.span.count);
  REQUIRE(v.predicted_n.size() == run.x_mm.size());
  CHECK(v.scores.samples == run.span.count);
  CHECK(v.window.first == run.span.first);
  CHECK(v.scores.rmse_n == Approx(offset).epsilon(1e-9));
  CHECK(v.scores.nrmse == Approx(offset / window.cwiseAbs().maxCoeff()).epsilon(1e-9));
  CHECK(v.scores.nrmse_offset_free < 1e-9);
  CHECK(v.predicted_n[0] == Approx(p.c0 * run.v_mm_s[0] + p.k0 * run.x_mm[0] + p.f0));  // z(0) = 0
}

TEST_CASE("a fit predicts its own campaign and another rig of the same truth to the noise floor") {
  const FitRecord& fit = bench_fit();
  for (const fs::path& source : {kBench, kCsv}) {
    INFO(source.string());
    const ValidationSummary s = validate_campaign(fit.summary.joint, load_campaign(source), {});
    REQUIRE(s.runs.size() == 12);
    for (const RunValidation& r : s.runs) {
      INFO(r.file << ": rmse " << r.scores.rmse_n << " N, nrmse " << r.scores.nrmse);
      // The joint model is within 0.05 % of peak of the truth (README), far
      // below the noise: the RMSE is the noise RMS, 25 % margin for the finite
      // window's spread; peaks of ~455–520 N make that nrmse < 0.91 %.
      CHECK(r.scores.rmse_n < 1.25 * kForceNoiseRmsN);
      CHECK(r.scores.rmse_n > 0.8 * kForceNoiseRmsN);  // scored against the unfiltered force
      CHECK(r.scores.nrmse < 1.25 * kForceNoiseRmsN / 450.0);
      CHECK(r.scores.nrmse_offset_free <= r.scores.nrmse);
      CHECK(r.scores.r2 > 0.999);
      CHECK(r.window_source == SpanSource::kSteady);
    }
    CHECK(s.worst_nrmse() < 0.01);
  }
  // On its own campaign the windows are the fit's spans and z forgets its
  // start within the lead-in, so the pooled RMSE is the joint fit's own.
  const ValidationSummary own = validate_campaign(fit.summary.joint, load_campaign(kBench), {});
  double sse = 0.0, n = 0.0;
  for (const RunValidation& r : own.runs) {
    sse += r.scores.rmse_n * r.scores.rmse_n * r.scores.samples;
    n += r.scores.samples;
  }
  CHECK(std::sqrt(sse / n) == Approx(fit.summary.joint.rmse_n).epsilon(1e-6));
}

TEST_CASE("a campaign whose force reads 10 % high scores the expected nrmse") {
  const FitRecord& fit = bench_fit();
  Campaign scaled = load_campaign(kBench);
  for (RunTrace& t : scaled.runs) t.force_n *= 1.1;
  const ValidationSummary s = validate_campaign(fit.summary.joint, scaled, {});
  const ValidationSummary truth = validate_campaign(fit.summary.joint, load_campaign(kBench), {});
  REQUIRE(s.runs.size() == truth.runs.size());
  for (std::size_t i = 0; i < s.runs.size(); ++i) {
    // Prediction ≈ the true force m, measured 1.1·m: error ≈ −0.1·m, peak
    // 1.1·peak|m|, so nrmse ≈ (0.1/1.1)·rms(m)/peak|m| over the window. The
    // noise (3.3 N against 0.1·rms(m) ≈ 25 N) moves it by ≈ 1 %.
    const ConditionedRun& run = truth.conditioned[i];
    const Eigen::VectorXd m = run.force_raw_n.segment(run.span.first, run.span.count);
    const double expected = 0.1 / 1.1 * rms(m) / m.cwiseAbs().maxCoeff();
    INFO(s.runs[i].file << ": nrmse " << s.runs[i].scores.nrmse << ", expected " << expected);
    CHECK(s.runs[i].scores.nrmse == Approx(expected).epsilon(0.03));
    CHECK(s.runs[i].scores.nrmse > 5 * truth.runs[i].scores.nrmse);
  }
}

TEST_CASE("validation.json records the run, its window and the model as fit.json does") {
  const FitRecord& fit = bench_fit();
  ValidationSummary s = validate_campaign(fit.summary.joint, load_campaign(kBench), {});
  s.tool_version = "test";
  s.fit_json = "out/fit.json";
  s.runs[3].segment = 2;
  const nlohmann::json j = to_json(s);
  CHECK(j["tool"]["version"] == "test");
  CHECK(j["fit_json"] == "out/fit.json");
  CHECK(j["campaign"]["name"] == "bench");
  CHECK(j["model"] == to_json(fit).at("model"));
  REQUIRE(j["runs"].size() == 12);
  const nlohmann::json& r = j["runs"][0];
  CHECK(r["file"] == "0A4Hz.mat");
  for (const char* key : {"current_a", "rmse_n", "nrmse", "nrmse_offset_free", "r2", "samples",
                          "x_offset_mm"})
    CHECK(r[key].is_number());
  CHECK(r["window"]["first_sample"] == s.runs[0].window.first);
  CHECK(r["window"]["count"] == s.runs[0].window.count);
  CHECK(r["window"]["t0_s"].get<double>() == Approx(s.runs[0].window.first / 800.0));
  CHECK(r["window"]["source"] == "steady cycles");
  CHECK(r["stroke"]["frequency_hz"].get<double>() == Approx(4.0).epsilon(1e-3));
  CHECK(!r.contains("segment"));
  CHECK(j["runs"][3]["segment"] == 2);
  CHECK(j["worst_nrmse"].get<double>() == Approx(s.worst_nrmse()));
}

TEST_CASE("fit_level: gain and offset of an exact scaling, and the shape score's invariance") {
  const Eigen::Index n = 2000;
  Eigen::VectorXd predicted(n), wobble(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const double phase = 2 * M_PI * static_cast<double>(k) / 250.0;
    predicted[k] = -10.0 + 400.0 * std::sin(phase) + 60.0 * std::cos(3 * phase);
    wobble[k] = 8.0 * std::sin(5 * phase + 0.3);  // an error in shape, repeating every cycle
  }
  const LevelFit exact = fit_level((1.12 * predicted.array() + 40.0).matrix(), predicted, 250);
  CHECK(exact.gain == Approx(1.12).epsilon(1e-12));
  CHECK(exact.offset_n == Approx(40.0).epsilon(1e-12));
  CHECK(exact.nrmse_shape < 1e-12);
  CHECK(exact.gain_se < 1e-12);
  CHECK(exact.samples == n);

  // a·measured + c: gain a·g, offset a·b + c and the same shape score (to rounding).
  const Eigen::VectorXd measured = predicted + wobble;
  const LevelFit base = fit_level(measured, predicted, 250);
  const LevelFit moved = fit_level((0.8 * measured.array() - 35.0).matrix(), predicted, 250);
  CHECK(moved.gain == Approx(0.8 * base.gain).epsilon(1e-12));
  CHECK(moved.offset_n == Approx(0.8 * base.offset_n - 35.0).epsilon(1e-12));
  CHECK(moved.nrmse_shape == Approx(base.nrmse_shape).epsilon(1e-12));
  // The 5th harmonic is orthogonal to the prediction over whole cycles: the
  // level is untouched and the shape score is the wobble's RMS over the peak.
  CHECK(base.gain == Approx(1.0).epsilon(1e-12));
  CHECK(base.nrmse_shape ==
        Approx(8.0 / std::sqrt(2.0) / (measured.array() - base.offset_n).abs().maxCoeff()).epsilon(1e-9));

  const LevelFit flat = fit_level(measured, Eigen::VectorXd::Constant(n, 3.0));
  CHECK(!flat.defined());
  CHECK(!level_drifted(flat));
  CHECK_THROWS_AS(fit_level(measured, predicted.head(10)), mrid::Error);
}

TEST_CASE("fit_level's standard errors hold for correlated noise, where iid errors do not") {
  // Noise correlated over 25 samples (a moving average of white noise) on a
  // prediction of 250-sample cycles: the gain's spread over 400 records
  // against the standard errors reported. iid errors understate it ≈ √25 = 5×.
  const Eigen::Index n = 4000, width = 25;
  Eigen::VectorXd predicted(n);
  for (Eigen::Index k = 0; k < n; ++k) predicted[k] = 300.0 * std::sin(2 * M_PI * static_cast<double>(k) / 250.0);
  std::mt19937 rng(7);
  std::normal_distribution<double> white(0.0, 10.0);
  const int records = 400;
  std::vector<double> gains, ses;
  double iid_se_sum = 0.0;
  for (int i = 0; i < records; ++i) {
    Eigen::VectorXd w(n + width), noise(n);
    for (double& e : w) e = white(rng);
    for (Eigen::Index k = 0; k < n; ++k) noise[k] = w.segment(k, width).mean();
    const LevelFit f = fit_level(predicted + noise, predicted, 250);
    gains.push_back(f.gain);
    ses.push_back(f.gain_se);
    const Eigen::VectorXd r = (predicted + noise).array() - f.gain * predicted.array() - f.offset_n;
    iid_se_sum += std::sqrt(r.squaredNorm() / (n - 2) / (predicted.array() - predicted.mean()).square().sum());
  }
  double mean = 0.0, var = 0.0;
  for (double g : gains) mean += g / records;
  for (double g : gains) var += (g - mean) * (g - mean) / (records - 1);
  std::sort(ses.begin(), ses.end());
  const double spread = std::sqrt(var), reported = ses[records / 2];
  INFO("spread " << spread << ", median HAC SE " << reported << ", mean iid SE " << iid_se_sum / records);
  // 400 records estimate the spread to ≈ 3.5 % (1/√(2·400)); the Bartlett
  // kernel's bias at this bandwidth is a few per cent more: 20 %.
  CHECK(reported == Approx(spread).epsilon(0.2));
  CHECK(iid_se_sum / records < 0.5 * spread);
  CHECK(std::abs(mean - 1.0) < 4 * spread / std::sqrt(records));
}

namespace {

// fixtures/csv with run `index`'s force 12 % stronger and 40 N higher: a
// record of the fitted damper from another session.
constexpr double kDriftGain = 1.12, kDriftOffsetN = 40.0;

Campaign drifted_csv(std::size_t index) {
  Campaign c = load_campaign(kCsv);
  c.runs.at(index).force_n = (kDriftGain * c.runs[index].force_n.array() + kDriftOffsetN).matrix();
  return c;
}

std::size_t count_containing(const std::vector<std::string>& lines, const std::string& what) {
  return static_cast<std::size_t>(
      std::count_if(lines.begin(), lines.end(), [&](const std::string& l) { return l.find(what) != std::string::npos; }));
}

}  // namespace

TEST_CASE("a record 12 % stronger and 40 N higher than the fitted damper: gain and offset recovered, shape kept") {
  const FitRecord& fit = bench_fit();
  const std::size_t drifted_run = 5;  // run_500mA.csv
  const ValidationSummary plain = validate_campaign(fit.summary.joint, load_campaign(kCsv), {});
  const ValidationSummary s = validate_campaign(fit.summary.joint, drifted_csv(drifted_run), {});
  REQUIRE(s.runs.size() == plain.runs.size());
  for (std::size_t i = 0; i < s.runs.size(); ++i) {
    const RunValidation &r = s.runs[i], &p = plain.runs[i];
    INFO(r.file << ": gain " << r.level.gain << " ± " << r.level.gain_se << ", offset " << r.level.offset_n
                << " N, shape " << r.level.nrmse_shape << ", plain nrmse " << p.scores.nrmse);
    const bool drifted = i == drifted_run;
    // Same truth, other rig: the joint model is within 0.05 % of peak of the
    // truth and the 3.3 N noise on ≈ 300 N RMS over ≈ 2000 correlated
    // samples moves the gain by ≈ 1e-4; 0.5 % is far beyond either.
    CHECK(p.level.gain == Approx(1.0).margin(0.005));
    CHECK(std::abs(p.level.offset_n) < 1.0);
    CHECK(!level_drifted(p.level));
    CHECK(p.level.gain_se > 0);
    CHECK(p.level.gain_se < 0.005);
    // An offset and a gain remove at least what the offset alone does; the
    // shape score's peak is the record's moved by the offset.
    const ConditionedRun& run = plain.conditioned[i];
    const double peak = run.force_raw_n.segment(p.window.first, p.window.count).cwiseAbs().maxCoeff();
    CHECK(p.level.nrmse_shape <=
          p.scores.nrmse_offset_free * peak / (peak - std::abs(p.level.offset_n)) * (1 + 1e-12));
    if (!drifted) {
      CHECK(r.level.gain == p.level.gain);
      continue;
    }
    CHECK(r.level.gain == Approx(kDriftGain).epsilon(0.01));
    CHECK(r.level.offset_n == Approx(kDriftOffsetN).margin(2.0));
    CHECK(level_drifted(r.level));
    CHECK(r.scores.nrmse > 5 * p.scores.nrmse);
    // Scaling and shifting the measurement leaves the shape score as it was
    // (fit/level.h), to rounding; …
    CHECK(r.level.nrmse_shape == Approx(p.level.nrmse_shape).epsilon(1e-9));
    // … and on the undrifted record removing a gain and offset the model does
    // not need removes only what fitting two numbers to noise does: the
    // model's error (< 0.05 % of peak) against the noise (≈ 0.7 %) changes
    // the RMS by < 0.3 %, the peak moves by |offset| < 1 N of ≈ 450 N: 1 %.
    CHECK(r.level.nrmse_shape == Approx(p.scores.nrmse).epsilon(0.01));
  }
  CHECK(count_containing(s.warnings, "than the fitted damper") == 1);
  CHECK(count_containing(s.warnings, "run_500mA.csv (0.5 A): the record is 12.0 % stronger") == 1);
  CHECK(count_containing(plain.warnings, "than the fitted damper") == 0);
  CHECK(s.worst_nrmse_shape() == Approx(plain.worst_nrmse_shape()).epsilon(1e-9));

  const nlohmann::json j = to_json(s);
  const nlohmann::json& level = j["runs"][drifted_run]["level"];
  CHECK(level["gain"].get<double>() == Approx(s.runs[drifted_run].level.gain));
  CHECK(level["offset_n"].get<double>() == Approx(s.runs[drifted_run].level.offset_n));
  CHECK(level["gain_se"].get<double>() > 0);
  CHECK(level["nrmse_shape"].get<double>() == Approx(s.runs[drifted_run].level.nrmse_shape));
  CHECK(level["drifted"] == true);
  CHECK(j["runs"][0]["level"]["drifted"] == false);
  CHECK(j["runs"][0]["calibration"].is_null());
  CHECK(j["calibrate_level_s"].is_null());
}

TEST_CASE("a level calibration: the drifted record, calibrated on its first second, scores as the undrifted one") {
  const FitRecord& fit = bench_fit();
  const std::size_t drifted_run = 5;
  const double seconds = 1.0;
  const ValidationSummary plain = validate_campaign(fit.summary.joint, load_campaign(kCsv), {});
  const ValidationSummary s = validate_campaign(fit.summary.joint, drifted_csv(drifted_run), {}, seconds);
  const ValidationSummary undrifted = validate_campaign(fit.summary.joint, load_campaign(kCsv), {}, seconds);
  REQUIRE(s.runs.size() == plain.runs.size());
  CHECK(s.calibrate_level_s == seconds);
  for (std::size_t i = 0; i < s.runs.size(); ++i) {
    const RunValidation &r = s.runs[i], &p = plain.runs[i];
    REQUIRE(r.calibration);
    const LevelCalibration& c = *r.calibration;
    INFO(r.file << ": calibration gain " << c.fit.gain << ", offset " << c.fit.offset_n << " N; calibrated rmse "
                << r.scores.rmse_n << " N, uncalibrated " << c.uncalibrated.rmse_n << " N");
    const auto k = static_cast<Eigen::Index>(std::lround(seconds * r.sample_rate_hz));
    CHECK(c.window.first == p.window.first);
    CHECK(c.window.count == k);
    CHECK(r.window.first == p.window.first + k);
    CHECK(r.window.count == p.window.count - k);
    CHECK(r.scores.samples == r.window.count);
    // The undrifted prediction over the scored rest, as `plain` predicted it.
    const ConditionedRun& run = plain.conditioned[i];
    const PredictionScores rest = score_prediction(run.force_raw_n.segment(r.window.first, r.window.count),
                                                   p.predicted_n.segment(r.window.first, r.window.count));
    // The calibration of 4 cycles fits gain and offset to ≈ 3e-4 and 0.1 N
    // (3.3 N noise on ≈ 300 N RMS, ≈ 1000 samples): against 3.3 N of noise
    // that adds < 1 % to the RMSE. In the model's scale (÷ gain) the
    // calibrated error is then the undrifted prediction's within 2 %.
    const bool drifted = i == drifted_run;
    CHECK(c.fit.gain == Approx(drifted ? kDriftGain : 1.0).epsilon(0.01));
    CHECK(c.fit.offset_n == Approx(drifted ? kDriftOffsetN : 0.0).margin(2.0));
    CHECK(r.scores.rmse_n / c.fit.gain == Approx(rest.rmse_n).epsilon(0.02));
    if (drifted) {
      CHECK(c.uncalibrated.nrmse > 5 * r.scores.nrmse);
      // Scaled and shifted, the record calibrates to the scaled gain and
      // offset and leaves the scaled error: in the model's scale the same.
      const RunValidation& u = undrifted.runs[i];
      CHECK(r.scores.rmse_n / c.fit.gain == Approx(u.scores.rmse_n / u.calibration->fit.gain).epsilon(1e-9));
    } else {
      CHECK(c.uncalibrated.rmse_n == Approx(rest.rmse_n).epsilon(1e-12));
    }
    // Applied, the calibration leaves the rest at the model's level.
    CHECK(r.level.gain == Approx(1.0).margin(0.005));
    // The prediction kept is the one scored.
    CHECK(r.predicted_n[0] == Approx(c.fit.gain * p.predicted_n[0] + c.fit.offset_n));
  }
  CHECK(count_containing(s.warnings, "calibrated on the window's first seconds") == 1);

  const nlohmann::json j = to_json(s);
  CHECK(j["calibrate_level_s"] == seconds);
  const nlohmann::json& cal = j["runs"][drifted_run]["calibration"];
  CHECK(cal["seconds"] == seconds);
  CHECK(cal["window"]["first_sample"] == s.runs[drifted_run].calibration->window.first);
  CHECK(cal["window"]["count"] == 1000);
  CHECK(cal["window"]["t1_s"].get<double>() ==
        Approx(cal["window"]["t0_s"].get<double>() + seconds).epsilon(1e-12));
  CHECK(cal["gain"].get<double>() == Approx(s.runs[drifted_run].calibration->fit.gain));
  CHECK(cal["offset_n"].get<double>() == Approx(s.runs[drifted_run].calibration->fit.offset_n));
  CHECK(cal["uncalibrated"]["nrmse"].get<double>() > 5 * j["runs"][drifted_run]["nrmse"].get<double>());
  CHECK(j["runs"][drifted_run]["window"]["first_sample"] ==
        s.runs[drifted_run].calibration->window.first + 1000);
}

TEST_CASE("a level calibration refuses a calibration that leaves less than a stroke cycle to score, naming the run") {
  const FitRecord& fit = bench_fit();
  const ValidationSummary plain = validate_campaign(fit.summary.joint, load_campaign(kCsv), {});
  const RunValidation& first = plain.runs[0];
  // Leave half a cycle (4 Hz at 1 kHz: 250 samples) of the first run's window.
  const double seconds = (static_cast<double>(first.window.count) - 125) / first.sample_rate_hz;
  try {
    validate_campaign(fit.summary.joint, load_campaign(kCsv), {}, seconds);
    FAIL("no error");
  } catch (const mrid::Error& e) {
    CHECK_THAT(e.what(), Catch::Contains("run_0mA.csv") && Catch::Contains("--calibrate-level") &&
                             Catch::Contains("less than one stroke cycle (0.25 s)"));
  }
  // One cycle left exactly is enough.
  const double enough = (static_cast<double>(first.window.count) - 250) / first.sample_rate_hz;
  Campaign one = load_campaign(kCsv);
  one.runs.resize(1);
  CHECK(validate_campaign(fit.summary.joint, one, {}, enough).runs[0].window.count == 250);
  CHECK_THROWS_WITH(validate_campaign(fit.summary.joint, one, {}, 0.001),
                    Catch::Contains("run_0mA.csv") && Catch::Contains("at least 3"));
  CHECK_THROWS_WITH(validate_campaign(fit.summary.joint, one, {}, -1.0), Catch::Contains("--calibrate-level"));
}
