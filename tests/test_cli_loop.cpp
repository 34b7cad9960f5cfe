// `mrid loop` as a user runs it: on the fit of fixtures/bench, with the
// tables from `mrid tables` or built in memory, the comparison guard
// (--compare, --max-change), the loop manifest, and errors that name what
// is wrong and leave no output.
#include <catch2/catch.hpp>

#include <cmath>
#include <nlohmann/json.hpp>

#include "cli_support.h"

namespace {

using namespace mrid::testing;

// A short run: one harmonic, two controllers.
const std::string kQuick =
    " --controller min --controller skyhook --excitation harmonic:f=4,g=0.12,duration=3,settle=1.5 ";

// The fit of fixtures/bench, once per test executable.
const std::filesystem::path& bench_fit() {
  static TempDir dir;
  static const bool fitted = [] {
    const CommandResult r = run_mrid("fit " + quoted(source_path("fixtures/bench")) + " -o " + quoted(dir / "fit"));
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    return true;
  }();
  (void)fitted;
  static const std::filesystem::path fit = dir / "fit";
  return fit;
}

nlohmann::json read_json(const std::filesystem::path& file) { return nlohmann::json::parse(read_file(file)); }

}  // namespace

TEST_CASE("mrid loop writes loop.json, series CSVs satisfying the equation of motion, and a report page") {
  TempDir out;
  const CommandResult r = run_mrid("loop " + quoted(bench_fit()) + " -o " + quoted(out / "loop") + kQuick);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("skyhook") && Catch::Contains("harmonic:f=4,g=0.12"));
  const nlohmann::json j = read_json(out / "loop" / "loop.json");
  REQUIRE(j["runs"].size() == 2);
  CHECK(j["seat"]["mass_kg"] == 80.0);
  CHECK(j["runs"][0]["metrics"]["aw_rms_m_s2"].get<double>() > 0.0);
  const auto rows = csv_cells(out / "loop" / j["runs"][1]["series_csv"].get<std::string>());
  REQUIRE(rows.size() > 3000);
  CHECK(rows[0] == std::vector<std::string>{"t_s", "y_mm", "x_mm", "xd_mm_s", "xdd_mm_s2", "aw_m_s2",
                                            "demanded_n", "delivered_n", "current_a"});
  // m·ẍ + k·(x − y) + F = 0 in every row, to 1e-6 of the peak force (the
  // CSV's 12 digits carry it to ~1e-10).
  double peak = 0.0, worst = 0.0;
  for (std::size_t k = 1; k < rows.size(); ++k) {
    const double y = std::stod(rows[k][1]), x = std::stod(rows[k][2]), a = std::stod(rows[k][4]);
    const double f = std::stod(rows[k][7]);
    peak = std::max(peak, std::abs(f));
    worst = std::max(worst, std::abs(80.0 * 1e-3 * a + 13.0 * (x - y) + f));
  }
  CHECK(worst <= 1e-6 * peak);
  const std::string html = read_file(out / "loop" / "loop.html");
  CHECK_THAT(html, Catch::Contains("<svg") && Catch::Contains("Force tracking"));
}

TEST_CASE("mrid loop on tables from mrid tables matches the tables built in memory, and --max-change guards a change") {
  TempDir out;
  const CommandResult t = run_mrid("tables " + quoted(bench_fit()) + " -o " + quoted(out / "tables"));
  REQUIRE(t.exit_code == 0);
  const CommandResult a = run_mrid("loop " + quoted(bench_fit()) + " -o " + quoted(out / "a") + kQuick + "--no-report");
  REQUIRE(a.exit_code == 0);
  // Same tables (written and read back) and same plant: no metric moves.
  const CommandResult b = run_mrid("loop " + quoted(bench_fit()) + " --tables " + quoted(out / "tables") + " -o " +
                                   quoted(out / "b") + kQuick + "--no-report --compare " + quoted(out / "a") +
                                   " --max-change 0.01");
  INFO(b.err);
  CHECK(b.exit_code == 0);
  CHECK_THAT(b.out, Catch::Contains("largest change: 0 %"));
  // Other tables (built at another stroke): the skyhook's metrics move.
  const CommandResult c = run_mrid("loop " + quoted(bench_fit()) + " --stroke 2,2 -o " + quoted(out / "c") + kQuick +
                                   "--no-report --compare " + quoted(out / "a") + " --max-change 0.01");
  CHECK(c.exit_code == 1);
  CHECK_THAT(c.err, Catch::Contains("more than --max-change 0.01 %"));
  CHECK(read_json(out / "c" / "loop.json")["compare"].size() > 10);
  const CommandResult d = run_mrid("loop " + quoted(bench_fit()) + " -o " + quoted(out / "d") + " --max-change 5");
  CHECK(d.exit_code == 2);
  CHECK_THAT(d.err, Catch::Contains("--max-change needs --compare"));
}

TEST_CASE("mrid loop reads a loop manifest and names a misspelt key with its file and line") {
  TempDir dir;
  write_file(dir / "loop.toml",
             "rate_hz = 500\nsubsteps = 20\ncontrollers = [\"max\"]\n"
             "excitations = [\"harmonic:f=5,mm=1,duration=3,settle=1.5\"]\n[seat]\nmass_kg = 60\nstiffness_n_mm = 10\n");
  const CommandResult r = run_mrid("loop " + quoted(bench_fit()) + " --manifest " + quoted(dir / "loop.toml") +
                                   " -o " + quoted(dir / "out") + " --no-report");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const nlohmann::json j = read_json(dir / "out" / "loop.json");
  CHECK(j["seat"]["mass_kg"] == 60.0);
  CHECK(j["controller_rate_hz"] == 500.0);
  CHECK(j["step_s"].get<double>() == Approx(1e-4));
  CHECK(j["runs"].size() == 1);

  write_file(dir / "bad.toml", "rate_hz = 1000\n[seat]\nmass_kgs = 80\n");
  const CommandResult bad = run_mrid("loop " + quoted(bench_fit()) + " --manifest " + quoted(dir / "bad.toml") +
                                     " -o " + quoted(dir / "bad"));
  CHECK(bad.exit_code == 2);
  CHECK_THAT(bad.err, Catch::Contains("bad.toml:3") && Catch::Contains("unknown key 'seat.mass_kgs'") &&
                          Catch::Contains("did you mean 'seat.mass_kg'"));
  CHECK_FALSE(std::filesystem::exists(dir / "bad"));
}

TEST_CASE("mrid loop refuses a misspelt controller or excitation before writing anything") {
  TempDir dir;
  const CommandResult c = run_mrid("loop " + quoted(bench_fit()) + " -o " + quoted(dir / "o") + " --controller skyhok");
  CHECK(c.exit_code == 2);
  CHECK_THAT(c.err, Catch::Contains("controller 'skyhok'"));
  const CommandResult e =
      run_mrid("loop " + quoted(bench_fit()) + " -o " + quoted(dir / "o") + " --excitation harmonic:f=4,gg=1");
  CHECK(e.exit_code == 2);
  CHECK_THAT(e.err, Catch::Contains("unknown key 'gg'"));
  const CommandResult rec = run_mrid("loop " + quoted(bench_fit()) + " -o " + quoted(dir / "o") +
                                     " --excitation record:file=" + (dir / "missing.csv").string());
  CHECK(rec.exit_code == 2);
  CHECK_THAT(rec.err, Catch::Contains("missing.csv"));
  CHECK_FALSE(std::filesystem::exists(dir / "o"));
}

TEST_CASE("mrid loop sweeps for transmissibility and replays a recorded floor acceleration") {
  TempDir dir;
  // A 4 Hz, 0.12 g floor record at 500 Hz (as an accelerometer logs it).
  std::string csv = "t_s,a_m_s2\n";
  for (int k = 0; k <= 2000; ++k) {
    const double t = k / 500.0;
    csv += std::to_string(t) + "," + std::to_string(0.12 * 9.80665 * std::sin(2.0 * M_PI * 4.0 * t)) + "\n";
  }
  write_file(dir / "floor.csv", csv);
  const CommandResult r = run_mrid("loop " + quoted(bench_fit()) + " -o " + quoted(dir / "o") +
                                   " --controller min --excitation sweep:f0=1,f1=8,points=4,g=0.12,duration=3,settle=1.5"
                                   " --excitation record:file=" + (dir / "floor.csv").string() + ",settle=1 --no-report");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const nlohmann::json j = read_json(dir / "o" / "loop.json");
  REQUIRE(j["runs"].size() == 2);
  const nlohmann::json& sweep = j["runs"][0]["transmissibility"];
  REQUIRE(sweep.size() == 4);
  CHECK(sweep[0]["frequency_hz"] == Approx(1.0));
  CHECK(sweep[3]["frequency_hz"] == Approx(8.0));
  // At 1 Hz, below the seat's 2 Hz, the seat follows the base (|T| ≈ 1).
  CHECK(sweep[0]["transmissibility"].get<double>() == Approx(1.0).margin(0.1));
  CHECK(std::filesystem::exists(dir / "o" / "transmissibility_min_sweep_f0_1_f1_8_points_4_g_0.12_duration_3_settle_1.5.csv"));
  // The record replays the harmonic: the same seat acceleration as the
  // harmonic excitation gives, within the record's resampling (≤ 1 %).
  const double record_aw = j["runs"][1]["metrics"]["aw_rms_m_s2"].get<double>();
  const CommandResult h = run_mrid("loop " + quoted(bench_fit()) + " -o " + quoted(dir / "h") +
                                   " --controller min --excitation harmonic:f=4,g=0.12,duration=4,settle=1 --no-report");
  REQUIRE(h.exit_code == 0);
  CHECK(record_aw == Approx(read_json(dir / "h" / "loop.json")["runs"][0]["metrics"]["aw_rms_m_s2"].get<double>())
                         .epsilon(0.01));
}
