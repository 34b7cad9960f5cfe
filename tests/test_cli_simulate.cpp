// `mrid simulate` end to end: driven by the displacement, velocity and
// current `mrid validate --traces` drove the model with, it reproduces
// validate's predicted force; its signal options and its errors.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "cli_support.h"
#include "io/csv.h"

using namespace mrid::testing;
namespace fs = std::filesystem;

namespace {

void fit_real(const fs::path& out, const std::string& model) {
  const auto r = run_mrid("fit " + quoted(source_path("fixtures/real/campaign.toml")) + " -o " + quoted(out) +
                          " --no-report -q" + (model.empty() ? "" : " --model " + model));
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
}

// max |F_simulate − F_validate| / peak |F_validate| over every trace of a validation.
double worst_disagreement(const fs::path& fit_dir, const fs::path& work) {
  const auto v = run_mrid("validate " + quoted(fit_dir / "fit.json") + " " +
                          quoted(source_path("fixtures/real/campaign.toml")) + " -o " + quoted(work / "val") +
                          " --traces -q");
  INFO(v.err);
  REQUIRE(v.exit_code == 0);
  double worst = 0.0;
  int traces = 0;
  for (const auto& e : fs::directory_iterator(work / "val" / "traces")) {
    const fs::path sim = work / ("sim_" + e.path().filename().string());
    const auto r = run_mrid("simulate " + quoted(fit_dir / "fit.json") + " " + quoted(e.path()) + " -o " +
                            quoted(sim) + " -q");
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    const mrid::CsvTable trace = mrid::read_csv(e.path()), out = mrid::read_csv(sim);
    const Eigen::VectorXd& predicted = trace.column("force_predicted_n", e.path());
    const Eigen::VectorXd& simulated = out.column("force_n", sim);
    REQUIRE(simulated.size() == predicted.size());
    CHECK(out.column("x_mm", sim) == trace.column("x_mm", e.path()));  // taken as given: no centring
    worst = std::max(worst, (simulated - predicted).cwiseAbs().maxCoeff() / predicted.cwiseAbs().maxCoeff());
    ++traces;
  }
  CHECK(traces == 15);
  return worst;
}

}  // namespace

TEST_CASE("mrid simulate on fixtures/real's runs reproduces mrid validate --traces (thesis model)") {
  TempDir fit, work;
  fit_real(fit.path(), "");
  // The traces' numbers are written to the shortest round-trip digits, the
  // simulation's to 17: what is left is the time step (k/rate differenced
  // against 1/rate) and the order of rounding, near 1e-15 of peak.
  CHECK(worst_disagreement(fit.path(), work.path()) <= 1e-9);
}

TEST_CASE("mrid simulate on fixtures/real's runs reproduces mrid validate --traces (spencer)") {
  TempDir fit, work;
  fit_real(fit.path(), "spencer");
  CHECK(worst_disagreement(fit.path(), work.path()) <= 1e-9);
  // The output names the family's states.
  const auto r = run_mrid("simulate " + quoted(fit / "fit.json") + " --stroke 2,10 --current 0.5 --rate 500 -o " +
                          quoted(work / "sine.csv"));
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("spencer"));
  const mrid::CsvTable t = mrid::read_csv(work / "sine.csv");
  CHECK(t.header == std::vector<std::string>{"t_s", "x_mm", "v_mm_s", "current_a", "coil_current_a", "force_n",
                                            "u_mm", "z"});
  CHECK(t.columns[0].size() == 5 * 250 + 1);
}

TEST_CASE("mrid simulate: a sine, a derived velocity, --centre and a constant --current") {
  TempDir fit, work;
  fit_real(fit.path(), "");
  auto r = run_mrid("simulate " + quoted(fit.path()) + " --stroke 2,10 --current 0.5 --cycles 2 -o " +
                    quoted(work / "sine.csv") + " -q");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const mrid::CsvTable sine = mrid::read_csv(work / "sine.csv");
  CHECK(sine.header == std::vector<std::string>{"t_s", "x_mm", "v_mm_s", "current_a", "coil_current_a", "force_n", "z"});
  const Eigen::VectorXd& t = sine.column("t_s", "sine");
  REQUIRE(t.size() == 1001);
  CHECK(sine.column("x_mm", "sine")[125] == Approx(10.0));  // a quarter period of 2 Hz at 1 kHz
  CHECK(sine.column("v_mm_s", "sine")[0] == Approx(2 * M_PI * 2 * 10));  // exact velocity
  const Eigen::VectorXd& z = sine.column("z", "sine");
  CHECK(z[0] == 0.0);  // from rest
  CHECK(z.cwiseAbs().maxCoeff() > 0.5);

  // The same sine as a user's CSV: time, displacement shifted by 3 mm and no
  // velocity or current column. --centre takes the shift off; the velocity
  // is the 3-point derivative, close to the exact one.
  {
    std::ofstream csv(work / "mine.csv");
    csv << "time,pos\n";
    for (Eigen::Index k = 0; k < t.size(); ++k)
      csv << std::setprecision(17) << t[k] << "," << sine.column("x_mm", "sine")[k] + 3.0 << "\n";
  }
  r = run_mrid("simulate " + quoted(fit.path()) + " " + quoted(work / "mine.csv") +
               " --time-column time --x-column pos --current 0.5 --centre -o " + quoted(work / "mine_out.csv") + " -q");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const mrid::CsvTable mine = mrid::read_csv(work / "mine_out.csv");
  const Eigen::VectorXd& x = mine.column("x_mm", "mine");
  // One whole number of cycles plus a sample: the mean is the first sample's share.
  CHECK(std::abs(x[0]) < 0.02);
  const Eigen::VectorXd dv = mine.column("v_mm_s", "mine") - sine.column("v_mm_s", "sine");
  CHECK(dv.cwiseAbs().maxCoeff() < 0.01 * 2 * M_PI * 2 * 10);
  const Eigen::VectorXd df = mine.column("force_n", "mine") - sine.column("force_n", "sine");
  CHECK(df.cwiseAbs().maxCoeff() < 0.02 * sine.column("force_n", "sine").cwiseAbs().maxCoeff());
}

TEST_CASE("mrid simulate refuses bad input naming the file, column or flag, and writes nothing") {
  TempDir fit, work;
  fit_real(fit.path(), "tanh");
  const fs::path out = work / "out.csv";
  const auto expect_error = [&](const std::string& args, const std::string& says) {
    const auto r = run_mrid("simulate " + quoted(fit / "fit.json") + " " + args + " -o " + quoted(out));
    INFO(args);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.err, Catch::Contains(says));
    CHECK(!fs::exists(out));
    CHECK(files_below(work.path()).size() == 3);  // the three inputs below, nothing else
  };
  {
    std::ofstream(work / "no_current.csv") << "t_s,x_mm\n0,0\n0.001,0.1\n0.002,0.2\n";
    std::ofstream(work / "backwards.csv") << "t_s,x_mm,current_a\n0,0,0\n0.002,0.1,0\n0.001,0.2,0\n";
    std::ofstream(work / "text.csv") << "t_s,x_mm,current_a\n0,0,0\n0.001,abc,0\n";
  }
  expect_error(quoted(work / "no_current.csv"), "no current column 'current_a'");
  expect_error(quoted(work / "backwards.csv"), "backwards.csv:4: column 't_s': time must increase");
  expect_error(quoted(work / "text.csv"), "text.csv");
  expect_error(quoted(work / "no_current.csv") + " --current 0.5 --v-column vel", "no velocity column 'vel'");
  expect_error(quoted(work / "no_current.csv") + " --current 0.5 --x-column pos", "'pos'");
  expect_error(quoted(work / "missing.csv") + " --current 0.5", "missing.csv");
  expect_error("--stroke 2,10", "--stroke needs --current");
  expect_error("--stroke 2 --current 1", "--stroke '2'");
  expect_error(quoted(work / "no_current.csv") + " --stroke 2,10 --current 1", "alternatives");
  const auto r = run_mrid("simulate " + quoted(work / "nofit.json") + " --stroke 2,10 --current 1 -o " + quoted(out));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("nofit.json"));
}
