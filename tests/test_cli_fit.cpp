// `mrid fit`, `mrid synth` and `mrid compare` end to end on the shipped fixtures.
#include <catch2/catch.hpp>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "cli_support.h"
#include "fit/fit_json.h"
#include "report/truth_compare.h"
#include "synthetic/family_synth.h"
#include "tables/tables.h"
#include <cmath>

using namespace mrid;
using namespace mrid::testing;

TEST_CASE("mrid fit on the bench folder writes fit.json in the documented layout") {
  TempDir out;
  const auto r = run_mrid("fit " + quoted(source_path("fixtures/bench")) + " -o " +
                          quoted(out.path()) + " --no-report");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("1.1A4Hz.mat") && Catch::Contains("joint model"));
  const auto j = nlohmann::json::parse(read_file(out / "fit.json"));
  CHECK(j["tool"]["name"] == "mrid");
  CHECK(j["conditioning"]["zero_phase"] == true);
  CHECK(j["conditioning"]["cutoff_hz"].get<double>() == Approx(36.0).epsilon(1e-3));
  CHECK_THAT(j["gauge"].get<std::string>(), Catch::Contains("A = beta + gamma"));
  CHECK(j["stroke"]["frequency_hz"] == 4.0);
  REQUIRE(j["runs"].size() == 12);
  CHECK(j["runs"][1]["file"] == "0.1A4Hz.mat");
  for (const char* key : {"gamma", "beta", "A", "c0", "k0", "alpha", "f0", "n"}) {
    CHECK(j["runs"][0]["params"].contains(key));
    CHECK(j["runs"][0]["std_error"].contains(key));
  }
  CHECK(j["model"]["alpha_poly"].size() == 4);
  CHECK(j["model"]["k0_poly"].size() == 4);
  CHECK(j["converged"] == true);

  // Fidelity on the shipped noisy fixture: 1 % of peak is the bar.
  const Fidelity f = compare_with_truth(read_fit_json(out / "fit.json"),
                                        read_truth_json(source_path("fixtures/bench/truth.json")));
  CHECK(f.worst_run_loop_error < 0.01);
  CHECK(f.worst_joint_loop_error < 0.01);
  CHECK(f.worst_abs_k0_error < 0.15);
  CHECK(f.worst_abs_amplitude_error < 0.02);
}

TEST_CASE("tables, validate and compare take the fit's output folder for its fit.json") {
  TempDir out;
  const std::string bench = quoted(source_path("fixtures/bench"));
  REQUIRE(run_mrid("fit " + bench + " -o " + quoted(out / "fit") + " --no-report").exit_code == 0);
  const auto tables = run_mrid("tables " + quoted(out / "fit") + " -o " + quoted(out / "tables"));
  INFO(tables.err);
  CHECK(tables.exit_code == 0);
  CHECK(std::filesystem::exists(out / "tables" / "tables.json"));
  const auto validate = run_mrid("validate " + quoted(out / "fit") + " " + bench + " -o " +
                                 quoted(out / "val") + " -q");
  INFO(validate.err);
  CHECK(validate.exit_code == 0);
  const auto compare = run_mrid("compare " + quoted(out / "fit") + " " +
                                quoted(source_path("fixtures/bench/truth.json")));
  CHECK(compare.exit_code == 0);
  // A folder without a fit.json is named, and nothing is written.
  std::filesystem::create_directories(out / "empty");
  const auto empty = run_mrid("tables " + quoted(out / "empty") + " -o " + quoted(out / "t2"));
  CHECK(empty.exit_code != 0);
  CHECK_THAT(empty.err, Catch::Contains((out / "empty").string()) && Catch::Contains("without fit.json"));
  CHECK_FALSE(std::filesystem::exists(out / "t2"));
}

TEST_CASE("tables of a stroke beyond the fitted ones say they extrapolate, the fitted stroke's do not") {
  TempDir out;
  REQUIRE(run_mrid("fit " + quoted(source_path("fixtures/bench")) + " -o " + quoted(out / "fit") + " --no-report -q")
              .exit_code == 0);
  const auto own = run_mrid("tables " + quoted(out / "fit") + " -o " + quoted(out / "t1"));
  REQUIRE(own.exit_code == 0);
  CHECK_THAT(own.err, !Catch::Contains("extrapolate the model"));
  // The bench's stroke is 4 mm at 4 Hz (100.5 mm/s): 8 Hz is twice as fast, 10 mm is larger.
  const auto fast = run_mrid("tables " + quoted(out / "fit") + " -o " + quoted(out / "t2") + " --stroke 8,4");
  REQUIRE(fast.exit_code == 0);
  CHECK_THAT(fast.err, Catch::Contains("is faster than any fitted stroke") && Catch::Contains("extrapolate the model"));
  const auto large = run_mrid("tables " + quoted(out / "fit") + " -o " + quoted(out / "t3") + " --stroke 1,10");
  REQUIRE(large.exit_code == 0);
  CHECK_THAT(large.err, Catch::Contains("is larger than any fitted stroke"));
  const auto j = nlohmann::json::parse(read_file(out / "t2" / "tables.json"));
  bool listed = false;
  for (const auto& w : j["warnings"]) listed = listed || w.get<std::string>().find("faster than any fitted") != std::string::npos;
  CHECK(listed);
}

TEST_CASE("mrid fit reads a campaign.toml with its own calibration and rate") {
  TempDir out;
  const auto r = run_mrid("fit " + quoted(source_path("fixtures/csv/campaign.toml")) + " -o " +
                          quoted(out.path()) + " --no-report -q");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const Fidelity f = compare_with_truth(read_fit_json(out / "fit.json"),
                                        read_truth_json(source_path("fixtures/csv/truth.json")));
  CHECK(f.worst_joint_loop_error < 0.01);
}

TEST_CASE("an unconverged fit is recorded, reported and exits non-zero unless allowed") {
  TempDir out;
  const std::string base = "fit " + quoted(source_path("fixtures/bench")) + " -o " +
                           quoted(out.path()) + " --no-report -q --max-iterations 1";
  const auto r = run_mrid(base);
  CHECK(r.exit_code == 4);
  CHECK_THAT(r.err, Catch::Contains("did not converge") && Catch::Contains("--allow-unconverged"));
  const auto j = nlohmann::json::parse(read_file(out / "fit.json"));
  CHECK(j["converged"] == false);
  CHECK(run_mrid(base + " --allow-unconverged").exit_code == 0);
}

TEST_CASE("a failed fit names the input and leaves a previous fit.json untouched") {
  TempDir out;
  write_file(out / "fit.json", "previous good result");
  const auto r = run_mrid("fit " + quoted(out / "no-such-campaign") + " -o " + quoted(out.path()));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("no-such-campaign"));
  CHECK(read_file(out / "fit.json") == "previous good result");
  CHECK(files_below(out.path()) == std::vector<std::string>{"fit.json"});
}

TEST_CASE("mrid synth regenerates the shipped fixtures byte for byte") {
  TempDir out;
  const auto r = run_mrid("synth -o " + quoted(out.path()));
  REQUIRE(r.exit_code == 0);
  // fixtures/real/ holds bench recordings, not generated data.
  auto names = files_below(source_path("fixtures"));
  names.erase(std::remove_if(names.begin(), names.end(),
                             [](const std::string& n) { return n.rfind("real/", 0) == 0; }),
              names.end());
  REQUIRE(names.size() >= 26);
  CHECK(files_below(out.path()) == names);
  for (const std::string& name : names) {
    INFO(name);
    CHECK(read_file(out / name) == read_file(source_path("fixtures") / name));
  }
}

TEST_CASE("mrid compare scores a fit against truth and can gate on it") {
  TempDir out;
  REQUIRE(run_mrid("fit " + quoted(source_path("fixtures/bench")) + " -o " + quoted(out.path()) +
                   " --no-report -q")
              .exit_code == 0);
  const std::string cmp = "compare " + quoted(out / "fit.json") + " " +
                          quoted(source_path("fixtures/bench/truth.json"));
  const auto ok = run_mrid(cmp + " --max-loop-error 1");
  CHECK(ok.exit_code == 0);
  CHECK_THAT(ok.out, Catch::Contains("worst"));
  CHECK(run_mrid(cmp + " --max-loop-error 0.000001").exit_code == 5);
}

TEST_CASE("mrid compare scores a family's fit against its synthetic truth") {
  TempDir dir;
  REQUIRE(run_mrid("synth --model tanh --currents 0 0.5 1 -o " + quoted(dir.path())).exit_code == 0);
  const auto fit = run_mrid("fit " + quoted(dir / "tanh") + " --model tanh -o " + quoted(dir / "fit") +
                            " --no-report -q");
  INFO(fit.err);
  REQUIRE(fit.exit_code == 0);
  const std::string cmp = "compare " + quoted(dir / "fit" / "fit.json") + " " + quoted(dir / "tanh" / "truth.json");
  // Bench noise (3 N white, 2 N hum) on a ~300 N loop: a few hundredths of a
  // percent of peak (measured 0.02–0.07 %); 0.5 % is the bar.
  const auto ok = run_mrid(cmp + " --max-loop-error 0.5");
  INFO(ok.out << ok.err);
  CHECK(ok.exit_code == 0);
  CHECK_THAT(ok.out, Catch::Contains("  0.500 "));
  CHECK(run_mrid(cmp + " --max-loop-error 0.000001").exit_code == 5);
  // Before, a family fit.json compared no runs and printed a worst of 0.
  const Fidelity f = compare_with_truth(read_fit_json(dir / "fit" / "fit.json"), read_truth_json(dir / "tanh" / "truth.json"));
  CHECK(f.runs.size() == 3);
  CHECK(f.worst_joint_loop_error > 0.0);
  CHECK(f.worst_joint_loop_error < 0.005);
}

TEST_CASE("compare's loop error of a family model is exact for a force offset") {
  // A model that differs from the truth by a constant force ΔF has a loop
  // error of exactly ΔF / peak |F_truth| (RMS of a constant).
  const Family& family = *find_family("tanh");
  const FamilyModel truth = default_family_truth(family);
  FitRecord fit;
  fit.stroke = {4.0, 4.0};
  fit.family = FamilyFitSummary{};
  fit.family->family = &family;
  fit.family->joint.model = truth;
  const int f0 = family.index_of("f0");
  REQUIRE(f0 >= 0);
  fit.family->joint.model.coefficients[static_cast<std::size_t>(f0)][0] += 10.0;
  std::vector<TruthRun> runs;
  for (double I : {0.0, 1.0}) {
    FamilyRunFit r;
    r.current_a = I;
    r.value = truth.at(I);
    fit.family->runs.push_back(r);
    runs.push_back({I, {}, &family, truth.at(I)});
  }
  const Fidelity f = compare_with_truth(fit, runs);
  REQUIRE(f.runs.size() == 2);
  for (const RunFidelity& r : f.runs) {
    const double peak = family_steady_loop(family, truth.at(r.current_a), fit.stroke, 4000).cwiseAbs().maxCoeff();
    CHECK(r.run_loop_error == Approx(0.0).margin(1e-12));
    CHECK(r.joint_loop_error == Approx(10.0 / peak).epsilon(1e-9));
    CHECK(std::isnan(r.k0_error));
  }
}

TEST_CASE("model auto keeps the thesis model's family fit when it lowers its degrees") {
  TempDir out;
  const std::string bench = quoted(source_path("fixtures/bench"));
  const auto r = run_mrid("fit " + bench + " --model auto -o " + quoted(out / "auto") + " --no-report -q");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const FitRecord rec = read_fit_json(out / "auto" / "fit.json");
  REQUIRE(rec.selection);
  REQUIRE(rec.selection->degrees);
  CHECK(rec.selection->chosen == "boucwen");
  CHECK(rec.selection->degrees->changed());  // measured: k0 1, α 2 (9 coefficients for 18)
  REQUIRE(rec.family);
  CHECK(rec.family->joint.model.coefficient_count() == rec.selection->degrees->coefficients);
  // The lowered model against the fixture's truth (cubic α, k0): the 1 %
  // bar of the thesis fit's own test, measured 0.025 %.
  const Fidelity f = compare_with_truth(rec, read_truth_json(source_path("fixtures/bench/truth.json")));
  CHECK(f.runs.size() == 12);
  CHECK(f.worst_joint_loop_error < 0.01);

  // Multistart is the thesis fitter's: its own degrees stand, and fit.json says why.
  const auto m = run_mrid("fit " + bench + " --model auto --multistart 2 -o " + quoted(out / "ms") + " --no-report -q");
  INFO(m.err);
  REQUIRE(m.exit_code == 0);
  const FitRecord ms = read_fit_json(out / "ms" / "fit.json");
  REQUIRE(ms.selection);
  CHECK_FALSE(ms.family);
  CHECK_FALSE(ms.selection->degrees->changed());
  CHECK_THAT(ms.selection->degrees->note, Catch::Contains("multistart"));
}
