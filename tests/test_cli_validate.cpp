// `mrid validate` end to end: exit codes, the files it writes, and that a
// failure names its input and leaves the output folder as it was.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "cli_support.h"

using namespace mrid::testing;

namespace {

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

// Fits fixtures/bench into `out` (fit.json only).
void fit_bench(const TempDir& out) {
  const auto r = run_mrid("fit " + quoted(source_path("fixtures/bench")) + " -o " +
                          quoted(out.path()) + " --no-report -q");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
}

}  // namespace

TEST_CASE("mrid validate writes validation.json and a self-contained validation.html") {
  TempDir fit, out;
  fit_bench(fit);
  const auto r = run_mrid("validate " + quoted(fit / "fit.json") + " " +
                          quoted(source_path("fixtures/csv")) + " -o " + quoted(out / "val"));
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("run_1100mA.csv") && Catch::Contains("nrmse%") &&
                        Catch::Contains("worst nrmse"));
  CHECK(files_below(out / "val") ==
        std::vector<std::string>{"validation.html", "validation.json"});

  const auto j = nlohmann::json::parse(read_file(out / "val" / "validation.json"));
  CHECK(j["tool"]["name"] == "mrid");
  CHECK(j["fit_json"] == (fit / "fit.json").string());
  CHECK(j["campaign"]["name"] == "synthetic-csv");
  CHECK(j["model"].contains("alpha_poly"));
  REQUIRE(j["runs"].size() == 12);
  for (const auto& run : j["runs"]) {
    for (const char* key : {"file", "current_a", "rmse_n", "nrmse", "nrmse_offset_free", "r2",
                            "samples", "window", "x_offset_mm", "stroke"})
      CHECK(run.contains(key));
    CHECK(run["samples"] == run["window"]["count"]);
  }
  CHECK(j["runs"][0]["file"] == "run_0mA.csv");
  CHECK(j["worst_nrmse"].get<double>() < 0.01);  // same truth, other rig: noise floor

  const std::string html = read_file(out / "val" / "validation.html");
  CHECK(count(html, "<svg") == 12 * 3);  // per run: force over time, F–x, F–v
  CHECK(count(html, "</svg>") == count(html, "<svg"));
  CHECK(count(html, "http://") == 0);
  CHECK(count(html, "<script") == 0);
  CHECK(count(html, "run_1100mA.csv") >= 2);  // table and section
}

TEST_CASE("mrid validate takes the fit's conditioning flags and an explicit span is the window") {
  TempDir fit, out;
  fit_bench(fit);
  const auto r = run_mrid("validate " + quoted(fit / "fit.json") + " " +
                          quoted(source_path("fixtures/bench")) + " -o " + quoted(out.path()) +
                          " --first-sample 400 --last-sample 1599 --cutoff-hz 30 -q");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.empty());
  const auto j = nlohmann::json::parse(read_file(out / "validation.json"));
  const auto& w = j["runs"][0]["window"];
  CHECK(w["first_sample"] == 400);
  CHECK(w["count"] == 1200);
  CHECK(w["source"] == "explicit");
  CHECK(w["t0_s"].get<double>() == Approx(0.5));
  CHECK(w["t1_s"].get<double>() == Approx(2.0));
}

TEST_CASE("mrid validate names a missing campaign or fit record and writes nothing") {
  TempDir fit, out;
  fit_bench(fit);
  const std::string dest = " -o " + quoted(out / "val");

  const auto no_campaign =
      run_mrid("validate " + quoted(fit / "fit.json") + " " + quoted(out / "no-such-campaign") + dest);
  CHECK(no_campaign.exit_code == 2);
  CHECK_THAT(no_campaign.err, Catch::Contains("no-such-campaign"));

  const auto no_fit = run_mrid("validate " + quoted(out / "nofit.json") + " " +
                               quoted(source_path("fixtures/bench")) + dest);
  CHECK(no_fit.exit_code == 2);
  CHECK_THAT(no_fit.err, Catch::Contains("nofit.json"));

  write_file(out / "bad.json", "{\"tool\": {\"version\": \"x\"}}");
  const auto bad_fit = run_mrid("validate " + quoted(out / "bad.json") + " " +
                                quoted(source_path("fixtures/bench")) + dest);
  CHECK(bad_fit.exit_code == 2);
  CHECK_THAT(bad_fit.err, Catch::Contains("bad.json"));

  CHECK(files_below(out.path()) == std::vector<std::string>{"bad.json"});
  CHECK(run_mrid("validate " + quoted(fit / "fit.json")).exit_code != 0);  // usage error
}

TEST_CASE("a failing gnuplot leaves a previous validation as it was") {
  TempDir fit, out;
  fit_bench(fit);
  write_file(out / "validation.json", "previous");
  const auto r = run_mrid("validate " + quoted(fit / "fit.json") + " " +
                          quoted(source_path("fixtures/bench")) + " -o " + quoted(out.path()) +
                          " --gnuplot /nonexistent/gnuplot");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("gnuplot not found"));
  CHECK(read_file(out / "validation.json") == "previous");
  CHECK(files_below(out.path()) == std::vector<std::string>{"validation.json"});
}
