// `mrid validate` end to end: exit codes, the files it writes, and that a
// failure names its input and leaves the output folder as it was.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <random>
#include <sstream>

#include "cli_support.h"
#include "model/boucwen/family.h"
#include "model/family/family.h"
#include "synthetic/family_synth.h"

using namespace mrid::testing;
namespace fs = std::filesystem;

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
  // The same stroke as the fit's: no extrapolation to warn of.
  CHECK_THAT(r.err, !Catch::Contains("beyond the motion"));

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

// A run beyond the fitted currents is predicted by extrapolating the
// current polynomials; like `mrid tables`, validate must say so.
TEST_CASE("mrid validate warns about runs beyond the fitted currents, and refuses a file as its folder") {
  TempDir fit, work;
  fit_bench(fit);  // 0 … 1.1 A
  const fs::path campaign = work / "campaign";
  fs::copy(source_path("fixtures/csv"), campaign, fs::copy_options::recursive);
  std::string manifest = read_file(campaign / "campaign.toml");
  const std::string run = "file = \"run_500mA.csv\"\ncurrent_a = 0.5\n";
  REQUIRE(manifest.find(run) != std::string::npos);
  manifest.replace(manifest.find(run), run.size(), "file = \"run_500mA.csv\"\ncurrent_a = 1.6\n");
  write_file(campaign / "campaign.toml", manifest);
  const auto r = run_mrid("validate " + quoted(fit / "fit.json") + " " + quoted(campaign) + " -o " +
                          quoted(work / "val") + " -q");
  INFO(r.err);
  CHECK(r.exit_code == 0);
  CHECK(count(r.err, "beyond the fitted runs' currents") == 1);
  CHECK_THAT(r.err, Catch::Contains("run_500mA.csv") && Catch::Contains("1.6 … 1.6 A") &&
                        Catch::Contains("(0 … 1.1 A)"));
  CHECK(count(read_file(work / "val" / "validation.json"), "beyond the fitted runs' currents") == 1);

  write_file(work / "a-file", "x");
  const auto refused = run_mrid("validate " + quoted(fit / "fit.json") + " " +
                                quoted(source_path("fixtures/bench")) + " -o " + quoted(work / "a-file"));
  CHECK(refused.exit_code == 2);
  CHECK_THAT(refused.err, Catch::StartsWith("mrid: error: ") && Catch::Contains("a-file") &&
                              Catch::Contains("is a file"));
  CHECK(read_file(work / "a-file") == "x");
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

TEST_CASE("a white-noise test with a current channel: synth, fit, report, tables with --stroke, validate") {
  TempDir dir;
  // 4 s at 3 kHz: fit 0–2 s, validate 2–4 s (the full-size check is in test_varying_current).
  auto r = run_mrid("synth --model boucwen --white-noise --duration 4 -o " + quoted(dir.path()));
  REQUIRE(r.exit_code == 0);
  const auto campaign = dir / "boucwen-white-noise";
  r = run_mrid("fit " + quoted(campaign / "campaign.toml") + " -o " + quoted(dir / "fit"));
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("current lag: eta") && Catch::Contains("joint model only"));
  const auto record = nlohmann::json::parse(read_file(dir / "fit" / "fit.json"));
  CHECK(record["model_family"] == "boucwen");
  CHECK(record["runs"].empty());
  REQUIRE(record["varying_current_runs"].size() == 1);
  CHECK(record["varying_current_runs"][0]["file"] == "white-noise.csv");
  CHECK(record["varying_current_runs"][0]["stroke"].is_null());
  CHECK(record["stroke"].is_null());
  CHECK(record["model"]["current_lag"]["fixed"] == false);
  CHECK(read_file(dir / "fit" / "report.html").find("no periodic stroke") != std::string::npos);

  r = run_mrid("tables " + quoted(dir / "fit" / "fit.json") + " -o " + quoted(dir / "tables"));
  CHECK(r.exit_code != 0);
  CHECK_THAT(r.err, Catch::Contains("fit.json") && Catch::Contains("no periodic stroke") && Catch::Contains("--stroke"));
  CHECK_FALSE(std::filesystem::exists(dir / "tables" / "tables.json"));
  r = run_mrid("tables " + quoted(dir / "fit" / "fit.json") + " --stroke 4,4 -o " + quoted(dir / "tables"));
  CHECK(r.exit_code == 0);
  CHECK(std::filesystem::exists(dir / "tables" / "tables.json"));

  r = run_mrid("validate " + quoted(dir / "fit" / "fit.json") + " " + quoted(campaign / "validate.toml") +
               " -o " + quoted(dir / "val"));
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto v = nlohmann::json::parse(read_file(dir / "val" / "validation.json"));
  REQUIRE(v["runs"].size() == 1);
  // A 2 s fit predicts the next 2 s within 1 % of peak (the 10 s one within 0.5 %).
  CHECK(v["runs"][0]["nrmse"].get<double>() < 0.01);

  // A fixed lag is taken as given.
  r = run_mrid("fit " + quoted(campaign / "campaign.toml") + " --current-lag-hz 25 --no-report -o " +
               quoted(dir / "fixed"));
  REQUIRE(r.exit_code == 0);
  const auto fixed = nlohmann::json::parse(read_file(dir / "fixed" / "fit.json"));
  CHECK(fixed["model"]["current_lag"]["fixed"] == true);
  CHECK(fixed["model"]["current_lag"]["corner_hz"].get<double>() == Approx(25.0).epsilon(1e-12));
}

namespace {

// A chirp record as a rig's sweep test writes it: x = 2 mm·sin φ(t), the
// frequency rising linearly 0 → 15 Hz over 10 s and falling back, 1 kHz,
// the force of `theta` (the boucwen family) plus 3 N white load-cell noise.
void write_chirp_csv(const std::filesystem::path& file, const std::vector<double>& theta, unsigned seed) {
  const double fs = 1000.0, half = 10.0, f_max = 15.0, amplitude = 2.0;
  // The sweep at time t, evaluated wherever it is needed (no interpolation).
  auto at = [&](double t, double& x, double& v) {
    const double u = t - half;
    const double f = t <= half ? f_max * t / half : f_max * (1 - u / half);
    const double phase = 2 * M_PI * (t <= half ? f_max * t * t / (2 * half)
                                               : f_max * half / 2 + f_max * u - f_max * u * u / (2 * half));
    x = amplitude * std::sin(phase);
    v = amplitude * 2 * M_PI * f * std::cos(phase);
  };
  // Simulated 20× finer than it is sampled (the sweep itself at every fine
  // time): the record does not share the predictor's 1 kHz path.
  const int fine = 20;
  const Eigen::Index n = static_cast<Eigen::Index>(2 * half * fs), nf = (n - 1) * fine + 1;
  Eigen::VectorXd xf(nf), vf(nf);
  for (Eigen::Index k = 0; k < nf; ++k) at(static_cast<double>(k) / (fine * fs), xf[k], vf[k]);
  const mrid::Family& family = mrid::boucwen_family();
  const Eigen::VectorXd force = mrid::simulate_force(family, theta, {xf.data(), vf.data(), nf, 0, 1.0 / (fine * fs)});
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 3.0);
  std::ofstream out(file);
  out << "time_s,x_mm,force_n\n" << std::setprecision(10);
  for (Eigen::Index k = 0; k < n; ++k)
    out << k / fs << "," << xf[k * fine] << "," << force[k * fine] + noise(rng) << "\n";
}

}  // namespace

TEST_CASE("mrid validate predicts a chirp record (no stroke) over the whole record") {
  TempDir fit, data, out;
  fit_bench(fit);
  const mrid::FamilyModel truth = mrid::default_family_truth(mrid::boucwen_family());  // fixtures/bench's
  std::ofstream toml(data / "campaign.toml");
  toml << "name = \"chirp\"\nsample_rate_hz = 1000.0\n"
          "[calibration]\ndisplacement_mm_per_volt = 1.0\nforce_n_per_volt = 1.0\n"
          "[columns]\ntime = \"time_s\"\ndisplacement = \"x_mm\"\nforce = \"force_n\"\n";
  for (double I : {0.0, 0.5, 1.0}) {
    const std::string name = "chirp_" + std::to_string(static_cast<int>(I * 1000)) + "mA.csv";
    write_chirp_csv(data / name, truth.at(I), static_cast<unsigned>(1 + 10 * I));
    toml << "[[run]]\nfile = \"" << name << "\"\ncurrent_a = " << I << "\n";
  }
  toml.close();
  const auto r = run_mrid("validate " + quoted(fit / "fit.json") + " " + quoted(data.path()) + " -o " +
                          quoted(out / "val") + " -q");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  // 2 mm at up to 15 Hz is 188 mm/s; the bench fit's stroke (4 mm, 4 Hz)
  // reached 100 mm/s: each run is said to extrapolate in speed, none in
  // displacement.
  CHECK(count(r.err, "extrapolates the model beyond the motion it was fitted to") == 3);
  CHECK(count(r.err, "1.9× the fastest fitted stroke's 100") == 3);  // 187.9 / 100.6 (as measured)
  CHECK_THAT(r.err, !Catch::Contains("displacement ±"));
  const auto j = nlohmann::json::parse(read_file(out / "val" / "validation.json"));
  REQUIRE(j["runs"].size() == 3);
  CHECK(j["warnings"].size() >= 3);
  for (const auto& run : j["runs"]) {
    INFO(run.dump());
    CHECK(run["peak_speed_mm_s"].get<double>() == Approx(2 * M_PI * 15 * 2).epsilon(0.02));
    CHECK(run["reach_mm"].get<double>() == Approx(2.0).epsilon(0.02));
    // Not a stroke: no frequency invented, the whole record scored (minus
    // the filter-edge margins, a few tens of samples of 20 000).
    CHECK(run["stroke"].is_null());
    CHECK(run["window"]["source"] == "whole record");
    CHECK(run["window"]["count"].get<int>() > 19800);
    // 3 N of noise on a 400–800 N peak is 0.4–0.8 %; the bench fit's joint
    // model is within 0.05 % of the truth's loops. At 15 Hz (188 mm/s, far
    // beyond the 4 Hz bench stroke's 100 mm/s) the model extrapolates in
    // velocity exactly, so 1.5 % bounds it with room for that noise.
    CHECK(run["nrmse"].get<double>() < 0.015);
  }
}

TEST_CASE("mrid validate --traces writes each run's measured and predicted force, scored where the score was") {
  TempDir fit, out;
  fit_bench(fit);
  const auto r = run_mrid("validate " + quoted(fit / "fit.json") + " " + quoted(source_path("fixtures/csv")) +
                          " -o " + quoted(out / "val") + " --traces");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("12 traces in"));
  const auto j = nlohmann::json::parse(read_file(out / "val" / "validation.json"));
  REQUIRE(j["runs"].size() == 12);
  const std::vector<std::string> names = files_in(out / "val" / "traces");
  REQUIRE(names.size() == 12);
  CHECK(names.front() == "01_" + fs::path(j["runs"][0]["file"].get<std::string>()).stem().string() + ".csv");
  for (std::size_t i = 0; i < names.size(); ++i) {
    const auto& run = j["runs"][i];
    INFO(names[i]);
    const auto rows = csv_cells(out / "val" / "traces" / names[i]);
    REQUIRE(rows.size() > 1);
    CHECK(rows[0] == std::vector<std::string>{"t_s", "x_mm", "v_mm_s", "current_a", "force_measured_n",
                                              "force_predicted_n", "scored"});
    // The score recomputed from the trace's scored rows is validation.json's.
    double ss = 0.0, peak = 0.0;
    long scored = 0, first = -1, other_current = 0, short_rows = 0;
    for (std::size_t k = 1; k < rows.size(); ++k) {
      if (rows[k].size() != 7) {
        ++short_rows;
        continue;
      }
      other_current += std::stod(rows[k][3]) != run["current_a"].get<double>();
      if (rows[k][6] != "1") continue;
      if (first < 0) first = static_cast<long>(k) - 1;
      const double measured = std::stod(rows[k][4]), predicted = std::stod(rows[k][5]);
      ss += (predicted - measured) * (predicted - measured);
      peak = std::max(peak, std::abs(measured));
      ++scored;
    }
    CHECK(short_rows == 0);
    CHECK(other_current == 0);
    // t = k / fs; x is the centred stroke the model was driven with.
    const double fs_hz = run["sample_rate_hz"].get<double>();
    const std::size_t last = rows.size() - 1;
    CHECK(std::stod(rows[1][0]) == 0.0);
    CHECK(std::stod(rows[last][0]) == Approx(static_cast<double>(last - 1) / fs_hz).epsilon(1e-12));
    double x_sum = 0.0, x_peak = 0.0;
    for (std::size_t k = 1; k < rows.size(); ++k)
      if (rows[k].size() == 7 && rows[k][6] == "1") {
        x_sum += std::stod(rows[k][1]);
        x_peak = std::max(x_peak, std::abs(std::stod(rows[k][1])));
      }
    CHECK(std::abs(x_sum / static_cast<double>(scored)) < 0.01 * x_peak);
    CHECK(x_peak == Approx(run["stroke"]["amplitude_mm"].get<double>()).epsilon(0.02));
    CHECK(scored == run["samples"].get<long>());
    CHECK(first == run["window"]["first_sample"].get<long>());
    // Shortest round-trip text: the recomputation agrees to rounding.
    CHECK(std::sqrt(ss / static_cast<double>(scored)) / peak == Approx(run["nrmse"].get<double>()).epsilon(1e-9));
  }
}

TEST_CASE("a fit with a run without a stroke records no motion range: validate does not warn of extrapolation") {
  // fit.json's runs without a stroke (white noise, chirps) say "stroke":
  // null; their motion is not summarised, so no range is claimed.
  TempDir fit, data, out;
  fit_bench(fit);
  auto j = nlohmann::json::parse(read_file(fit / "fit.json"));
  j["runs"][3]["stroke"] = nullptr;
  write_file(fit / "edited.json", j.dump());
  std::ofstream toml(data / "campaign.toml");
  toml << "name = \"chirp\"\nsample_rate_hz = 1000.0\n"
          "[calibration]\ndisplacement_mm_per_volt = 1.0\nforce_n_per_volt = 1.0\n"
          "[columns]\ntime = \"time_s\"\ndisplacement = \"x_mm\"\nforce = \"force_n\"\n"
          "[[run]]\nfile = \"chirp.csv\"\ncurrent_a = 0.5\n";
  toml.close();
  write_chirp_csv(data / "chirp.csv", mrid::default_family_truth(mrid::boucwen_family()).at(0.5), 7);
  for (const char* record : {"fit.json", "edited.json"}) {
    INFO(record);
    const auto r = run_mrid("validate " + quoted(fit / record) + " " + quoted(data.path()) + " -o " +
                            quoted(out / record) + " -q");
    REQUIRE(r.exit_code == 0);
    CHECK(count(r.err, "beyond the motion it was fitted to") == (std::string(record) == "fit.json" ? 1 : 0));
  }
}

TEST_CASE("mrid validate --traces replaces an earlier set whole, and a run without it removes the set") {
  TempDir fit, out;
  fit_bench(fit);
  fs::create_directories(out / "val" / "traces");
  write_file(out / "val" / "traces" / "99_stale.csv", "t_s\n");
  const std::string cmd = "validate " + quoted(fit / "fit.json") + " " + quoted(source_path("fixtures/csv")) +
                          " -o " + quoted(out / "val") + " -q";
  auto r = run_mrid(cmd + " --traces");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  std::vector<std::string> names = files_in(out / "val" / "traces");
  CHECK(names.size() == 12);
  CHECK(std::find(names.begin(), names.end(), "99_stale.csv") == names.end());
  CHECK(files_in(out / "val") == std::vector<std::string>{"traces", "validation.html", "validation.json"});
  r = run_mrid(cmd);
  REQUIRE(r.exit_code == 0);
  CHECK(!fs::exists(out / "val" / "traces"));
  // A traces folder holding a user's own file is not touched, and nothing is written.
  fs::create_directories(out / "mine" / "traces");
  write_file(out / "mine" / "traces" / "notes.txt", "mine");
  r = run_mrid("validate " + quoted(fit / "fit.json") + " " + quoted(source_path("fixtures/csv")) + " -o " +
               quoted(out / "mine") + " -q --traces");
  CHECK(r.exit_code != 0);
  CHECK_THAT(r.err, Catch::Contains("traces") && Catch::Contains("holds other files"));
  CHECK(files_in(out / "mine") == std::vector<std::string>{"traces"});
  CHECK(files_in(out / "mine" / "traces") == std::vector<std::string>{"notes.txt"});
}

// Holding runs out without editing the campaign: fit some, predict the rest.
TEST_CASE("run selection: a fit of some runs, its report and tables, and validate of the held-out run") {
  TempDir work;
  const std::string bench = quoted(source_path("fixtures/bench"));
  // Runs 1-6 are 0 … 0.5 A; 0.3 A (run 4, 0.3A4Hz.mat) is held out.
  const auto fit = run_mrid("fit " + bench + " --runs 1-6 --exclude 0.3A4Hz.mat -o " + quoted(work / "fit"));
  INFO(fit.err);
  REQUIRE(fit.exit_code == 0);
  CHECK_THAT(fit.out, Catch::Contains("(5 of 12 runs"));
  const auto j = nlohmann::json::parse(read_file(work / "fit" / "fit.json"));
  std::vector<std::string> files;
  for (const auto& run : j["runs"]) files.push_back(run["file"]);
  CHECK(files == std::vector<std::string>{"0A4Hz.mat", "0.1A4Hz.mat", "0.2A4Hz.mat", "0.4A4Hz.mat", "0.5A4Hz.mat"});
  // The record still names the whole campaign: report and tables reload it and find the fitted runs.
  CHECK(j["campaign"]["source"] == fs::weakly_canonical(source_path("fixtures/bench")).string());
  const std::string report = read_file(work / "fit" / "report.html");
  CHECK(count(report, "0.3A4Hz.mat") == 0);
  CHECK(count(report, "0.4A4Hz.mat") >= 1);
  CHECK(count(report, "<td>Runs</td><td>5 of the campaign's 12 (selected by --runs / --exclude)</td>") == 1);
  const auto tables = run_mrid("tables " + quoted(work / "fit") + " -o " + quoted(work / "fit"));
  INFO(tables.err);
  CHECK(tables.exit_code == 0);
  const auto redrawn = run_mrid("report " + quoted(work / "fit"));
  INFO(redrawn.err);
  CHECK(redrawn.exit_code == 0);
  CHECK_THAT(redrawn.err, !Catch::Contains("differ from the fit's"));
  CHECK(read_file(work / "fit" / "report.html").find("5 of the campaign's 12") != std::string::npos);

  const auto held_out = run_mrid("validate " + quoted(work / "fit") + " " + bench +
                                 " --runs 0.3A4Hz.mat -o " + quoted(work / "val") + " -q");
  INFO(held_out.err);
  REQUIRE(held_out.exit_code == 0);
  CHECK_THAT(held_out.err, !Catch::Contains("beyond the fitted runs' currents"));  // 0.3 A lies inside
  const auto v = nlohmann::json::parse(read_file(work / "val" / "validation.json"));
  REQUIRE(v["runs"].size() == 1);
  CHECK(v["runs"][0]["file"] == "0.3A4Hz.mat");
  CHECK(v["runs"][0]["current_a"] == 0.3);
  // The same truth throughout: an unfitted current inside the range is predicted near the noise floor.
  CHECK(v["runs"][0]["nrmse"].get<double>() < 0.02);

  // A selector that matches nothing is named, and nothing is written.
  const auto typo = run_mrid("validate " + quoted(work / "fit") + " " + bench + " --runs 0.3A4Hz.mat,13 -o " +
                             quoted(work / "val2"));
  CHECK(typo.exit_code == 2);
  CHECK_THAT(typo.err, Catch::Contains("mrid: error: --runs '13'") && Catch::Contains("has 12 runs"));
  // Each flag takes one value: the campaign may follow it.
  const auto none = run_mrid("fit --runs 0.3A --exclude 4 " + bench + " -o " + quoted(work / "fit2"));
  CHECK(none.exit_code == 2);
  CHECK_THAT(none.err, Catch::Contains("mrid: error: ") && Catch::Contains("leave none of its 12 runs"));
  CHECK(files_below(work / "val2").empty());
  CHECK(files_below(work / "fit2").empty());
}

namespace {

// fixtures/csv copied to `folder` with run_500mA.csv's load cell reading 12 %
// more and 40 N higher (force = volts × 500 N/V: +0.08 V), as a record of the
// same damper from another session would.
void write_drifted_csv_campaign(const fs::path& folder) {
  fs::copy(source_path("fixtures/csv"), folder, fs::copy_options::recursive);
  const auto rows = csv_cells(folder / "run_500mA.csv");
  REQUIRE(rows.size() > 1);
  REQUIRE(rows[0].at(2) == "loadcell_V");
  std::ostringstream o;
  o << "time_s,lvdt_V,loadcell_V\n" << std::setprecision(17);
  for (std::size_t k = 1; k < rows.size(); ++k)
    o << rows[k].at(0) << ',' << rows[k].at(1) << ',' << 1.12 * std::stod(rows[k].at(2)) + 40.0 / 500.0 << '\n';
  write_file(folder / "run_500mA.csv", o.str());
}

}  // namespace

TEST_CASE("mrid validate diagnoses a record's level: gain, offset and shape error in the table, json and page") {
  TempDir fit, work;
  fit_bench(fit);
  write_drifted_csv_campaign(work / "campaign");
  const auto r = run_mrid("validate " + quoted(fit / "fit.json") + " " + quoted(work / "campaign") + " -o " +
                          quoted(work / "val"));
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("shape%") && Catch::Contains("gain") && Catch::Contains("offset N"));
  CHECK(count(r.err, "than the fitted damper") == 1);
  CHECK_THAT(r.err, Catch::Contains("run_500mA.csv (0.5 A): the record is 12.0 % stronger") &&
                        Catch::Contains("the load cell's gain"));
  const auto j = nlohmann::json::parse(read_file(work / "val" / "validation.json"));
  REQUIRE(j["runs"].size() == 12);
  for (const auto& run : j["runs"]) {
    INFO(run["file"]);
    const auto& level = run["level"];
    const bool drifted = run["file"] == "run_500mA.csv";
    // Truth: 12 % and 40 N; the fit is within 0.05 % of peak of the truth.
    CHECK(level["gain"].get<double>() == Approx(drifted ? 1.12 : 1.0).epsilon(0.01));
    CHECK(level["offset_n"].get<double>() == Approx(drifted ? 40.0 : 0.0).margin(2.0));
    CHECK(level["drifted"] == drifted);
    // The shape error is the undrifted record's plain error (test_validate: within 1 %).
    CHECK(level["nrmse_shape"].get<double>() < 1.25 * 3.317 / 450.0);
  }
  CHECK(j["worst_nrmse_shape"].get<double>() < 0.01);
  CHECK(j["worst_nrmse"].get<double>() > 0.05);
  const std::string html = read_file(work / "val" / "validation.html");
  CHECK_THAT(html, Catch::Contains("shape NRMSE [%]") && Catch::Contains("<td class=\"bad\">1.1"));
}

TEST_CASE("mrid validate --calibrate-level fits the level on each record's first seconds and scores the rest") {
  TempDir fit, work;
  fit_bench(fit);
  write_drifted_csv_campaign(work / "campaign");
  const std::string base = "validate " + quoted(fit / "fit.json") + " " + quoted(work / "campaign");
  const auto r = run_mrid(base + " -o " + quoted(work / "val") + " --calibrate-level 0.5 --traces");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("uncal%") && Catch::Contains("first 0.5 s of each window"));
  CHECK_THAT(r.err, Catch::Contains("run_500mA.csv (0.5 A): the record is 12.0 % stronger"));
  const auto j = nlohmann::json::parse(read_file(work / "val" / "validation.json"));
  CHECK(j["calibrate_level_s"] == 0.5);
  for (const auto& run : j["runs"]) {
    INFO(run["file"]);
    const auto& cal = run["calibration"];
    const bool drifted = run["file"] == "run_500mA.csv";
    CHECK(cal["window"]["count"] == 500);
    CHECK(run["window"]["first_sample"] == cal["window"]["first_sample"].get<long>() + 500);
    CHECK(cal["gain"].get<double>() == Approx(drifted ? 1.12 : 1.0).epsilon(0.01));
    CHECK(cal["offset_n"].get<double>() == Approx(drifted ? 40.0 : 0.0).margin(2.0));
    // Calibrated, every run is at the noise floor again (3.3 N on peaks ≥ 450 N).
    CHECK(run["nrmse"].get<double>() < 1.25 * 3.317 / 450.0);
  }
  // The traces hold the calibrated prediction and mark only the rest as scored.
  const auto rows = csv_cells(work / "val" / "traces" / "06_run_500mA.csv");
  const auto& run = j["runs"][5];
  long scored = 0;
  for (std::size_t k = 1; k < rows.size(); ++k) scored += rows[k].at(6) == "1";
  CHECK(scored == run["samples"].get<long>());

  // Too long for the shortest record: named, exit 2, nothing written.
  const auto refused = run_mrid(base + " -o " + quoted(work / "refused") + " --calibrate-level 2.4");
  CHECK(refused.exit_code == 2);
  CHECK_THAT(refused.err, Catch::Contains("run_0mA.csv") && Catch::Contains("--calibrate-level 2.4") &&
                              Catch::Contains("less than one stroke cycle"));
  CHECK(!fs::exists(work / "refused"));
  for (const char* bad : {"0", "-1", "x"}) {
    const auto flag = run_mrid(base + " -o " + quoted(work / "refused") + " --calibrate-level " + bad);
    CHECK(flag.exit_code == 2);
    CHECK_THAT(flag.err, Catch::Contains("--calibrate-level"));
  }
  CHECK(!fs::exists(work / "refused"));
}
