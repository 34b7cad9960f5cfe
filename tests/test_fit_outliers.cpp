// Outliers of a fitted run's residual: spikes found with their times, the
// model's own (cycle-repeating) error and a cycle's early reversal not.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "cli_support.h"
#include "fit/outliers.h"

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
  // what the other cycles leave, a 2 N noise's difference to a median of 19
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
  std::string text;
  for (const auto& row : cells) {
    for (std::size_t k = 0; k < row.size(); ++k) text += (k ? "," : "") + row[k];
    text += "\n";
  }
  write_file(file, text);
  const auto r = run_mrid("fit " + quoted(work / "csv") + " -o " + quoted(work / "fit") + " -q --no-report");
  INFO(r.err);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.err, Catch::Contains("mrid: warning: ") && Catch::Contains("run_500mA.csv: 1 sample in 1 burst") &&
                        Catch::Contains("at t = 1.5 s"));
  CHECK_THAT(r.err, !Catch::Contains("run_400mA.csv: "));  // the clean runs stay quiet
  CHECK_THAT(read_file(work / "fit" / "fit.json"), Catch::Contains("at t = 1.5 s"));
}
