// Validation (fit/validate.h): the score definitions in closed form, a fit
// predicting campaigns of known truth to their noise floor, and a miscalibrated
// campaign scored as the miscalibration predicts.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>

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
