// Outliers of a fitted run's residual: spikes found with their times, the
// model's own (cycle-repeating) error and a cycle's early reversal not.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "cli_support.h"
#include "fit/outliers.h"

#include <nlohmann/json.hpp>

using namespace mrid;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRate = 1000.0, kStroke = 4.0;  // 250 samples a cycle
constexpr Eigen::Index kSamples = 5000;          // 20 cycles

// A steep loop (the force reverses within a few samples, as an MR damper's
// does) with a model error that repeats every cycle and 2 N of noise.
struct Record {
  Eigen::VectorXd measured, model;
  Eigen::VectorXd residual() const { return model - measured; }
};

Record record() {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 2.0);
  Record r{Eigen::VectorXd(kSamples), Eigen::VectorXd(kSamples)};
  for (Eigen::Index i = 0; i < kSamples; ++i) {
    const double phase = 2 * kPi * kStroke * static_cast<double>(i) / kRate;
    r.model[i] = 1000.0 * std::tanh(20.0 * std::cos(phase));
    r.measured[i] = r.model[i] + 30.0 * std::sin(3 * phase) + noise(rng);
  }
  return r;
}

}  // namespace

TEST_CASE("a fit's residual without spikes has no outliers, with 2 N noise and 30 N of repeating model error") {
  const Record r = record();
  const Outliers o = find_outliers(r.residual(), r.measured, 0, kRate, kStroke);
  CHECK(o.samples == 0);
  // The threshold follows the noise, not the model error: 6 robust SDs of
  // what the other cycles leave, a 2 N noise's difference to a median of ~19
  // others (~2.1 N) → about 13 N.
  CHECK(o.threshold_n == Approx(6 * 2.0 * std::sqrt(1 + 1.0 / 19 * kPi / 2)).epsilon(0.15));
  CHECK_FALSE(outlier_warning("run.csv", o));
}

TEST_CASE("a force spike is found with its time and its share of the squared residual") {
  Record r = record();
  r.measured[1234] += 400.0;  // one sample: a load-cell glitch
  r.measured[3000] -= 250.0;  // and a two-sample dropout
  r.measured[3001] -= 250.0;
  const long first = 500;     // the span starts 0.5 s into the record
  const Outliers o = find_outliers(r.residual(), r.measured, first, kRate, kStroke);
  CHECK(o.samples == 3);
  CHECK(o.bursts == 2);
  REQUIRE(o.times_s.size() == 2);
  CHECK(o.times_s[0] == Approx((first + 1234) / kRate));
  CHECK(o.times_s[1] == Approx((first + 3000) / kRate));
  // Their part of the sum of squares: about a ninth here (30/√2 N of model
  // error over 5000 samples against 400² + 2·250²), exactly these three samples'.
  const Eigen::VectorXd e = r.residual();
  CHECK(o.share == Approx((e[1234] * e[1234] + e[3000] * e[3000] + e[3001] * e[3001]) / e.squaredNorm()));
  CHECK(o.share == Approx(0.11).margin(0.02));
  const auto w = outlier_warning("run.csv", o);
  REQUIRE(w);
  CHECK_THAT(*w, Catch::Contains("run.csv: 3 samples in 2 bursts") && Catch::Contains("t = 1.734 s, 3.5 s"));
}

TEST_CASE("a reversal one sample early in one cycle is not a spike") {
  Record r = record();
  // Cycle 7's reversal (the force falls through zero at a quarter period)
  // comes a sample early: the residual there is as large as a spike's, but
  // the measured force runs monotonically through it.
  const Eigen::Index at = 7 * 250 + 62;
  for (Eigen::Index i = at - 5; i <= at + 5; ++i) r.measured[i] = r.measured[i + 1];
  REQUIRE((r.residual().segment(at - 5, 11).cwiseAbs().maxCoeff()) > 100.0);
  CHECK(find_outliers(r.residual(), r.measured, 0, kRate, kStroke).samples == 0);
}

TEST_CASE("mrid fit warns of a spike in the fitted window, naming the run and the time") {
  using namespace mrid::testing;
  TempDir work;
  std::filesystem::copy(source_path("fixtures/csv"), work / "csv");
  const auto file = work / "csv" / "run_500mA.csv";
  auto cells = csv_cells(file);
  // Row 1501 is t = 1.5 s; +2 V is +1000 N at the fixture's 500 N/V.
  REQUIRE(cells[1501][0] == "1.5");
  cells[1501][2] = std::to_string(std::stod(cells[1501][2]) + 2.0);
  write_csv_cells(file, cells);
  const auto r = run_mrid("fit " + quoted(work / "csv") + " -o " + quoted(work / "fit") + " -q --no-report");
  INFO(r.err);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.err, Catch::Contains("mrid: warning: ") && Catch::Contains("run_500mA.csv: 1 sample in 1 burst") &&
                        Catch::Contains("at t = 1.5 s"));
  CHECK_THAT(r.err, !Catch::Contains("run_400mA.csv: "));  // the clean runs stay quiet
  CHECK_THAT(read_file(work / "fit" / "fit.json"), Catch::Contains("at t = 1.5 s"));
}

namespace {

// fixtures/csv's 0.5 A run with 30 load-cell spikes of +1000 N (+2 V at 500 N/V)
// in its fitted span, every 47th sample from t = 0.6 s to 1.963 s (47 does not
// divide the 250-sample cycle: no two spikes share a phase, as real spikes do not).
std::filesystem::path spiked_campaign(const mrid::testing::TempDir& work) {
  using namespace mrid::testing;
  std::filesystem::copy(source_path("fixtures/csv"), work / "csv");
  const auto file = work / "csv" / "run_500mA.csv";
  auto cells = csv_cells(file);
  for (int k = 0; k < 30; ++k) {
    auto& cell = cells[601 + 47 * k][2];
    cell = std::to_string(std::stod(cell) + 2.0);
  }
  write_csv_cells(file, cells);
  return work / "csv";
}

nlohmann::json run_at(const std::filesystem::path& fit_json, double current_a) {
  const auto j = nlohmann::json::parse(mrid::testing::read_file(fit_json));
  for (const auto& r : j["runs"])
    if (std::abs(r["current_a"].get<double>() - current_a) < 1e-9) return r["params"];
  return {};
}

}  // namespace

// The clean record's least-squares fit is the reference: the same samples
// without the spikes. Huber's loss at c = 1.345 costs a few per cent of
// efficiency at Gaussian noise, so the robust fit of the spiked record lands
// within the clean fit's scatter (k0, the least determined parameter, to
// 5 %; alpha and c0 to 0.5 %, f0 to 0.5 N), while least squares moves f0
// by the spikes' mean, about 15 N.
TEST_CASE("mrid fit --robust recovers the clean fit of a run with 30 spikes, which least squares does not") {
  using namespace mrid::testing;
  TempDir work;
  const auto spiked = spiked_campaign(work);
  const auto fit = [&](const std::filesystem::path& campaign, const std::string& name, const std::string& flags) {
    const auto r = run_mrid("fit " + quoted(campaign) + " -o " + quoted(work / name) + " -q --no-report" + flags);
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    return r;
  };
  fit(source_path("fixtures/csv"), "clean", "");
  fit(spiked, "ls", "");
  const auto robust = fit(spiked, "robust", " --robust");
  // The spikes are still told of, as least squares met them.
  CHECK_THAT(robust.err, Catch::Contains("run_500mA.csv: 30 samples in 30 bursts") &&
                             Catch::Contains("--robust fitted them with a Huber loss"));
  const auto clean = run_at(work / "clean" / "fit.json", 0.5);
  const auto ls = run_at(work / "ls" / "fit.json", 0.5);
  const auto huber = run_at(work / "robust" / "fit.json", 0.5);
  CHECK(std::abs(ls["f0"].get<double>() - clean["f0"].get<double>()) > 10.0);  // 30 kN·sample over ~2000 samples
  CHECK(huber["f0"].get<double>() == Approx(clean["f0"].get<double>()).margin(0.5));
  CHECK(huber["k0"].get<double>() == Approx(clean["k0"].get<double>()).epsilon(0.05));
  CHECK(huber["alpha"].get<double>() == Approx(clean["alpha"].get<double>()).epsilon(0.005));
  CHECK(huber["c0"].get<double>() == Approx(clean["c0"].get<double>()).epsilon(0.005));
  const auto j = nlohmann::json::parse(read_file(work / "robust" / "fit.json"));
  CHECK(j["conditioning"]["robust"] == "huber");
  // The other runs have no spikes: the Huber fit stays near least squares.
  CHECK(run_at(work / "robust" / "fit.json", 0.2)["alpha"].get<double>() ==
        Approx(run_at(work / "clean" / "fit.json", 0.2)["alpha"].get<double>()).epsilon(0.005));
}
