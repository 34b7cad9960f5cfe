// Campaign loading: bench file names, bench folders, manifests with CSV and
// MAT runs, calibration, sample-rate detection and per-run validation.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <functional>
#include <map>

#include "io/campaign.h"
#include "io/csv.h"
#include "io/mat.h"
#include "test_io_support.h"

using Catch::Matchers::Contains;
using mrid::testing::error_of;
using mrid::testing::TempDir;
using mrid::testing::write_file;
namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Bench-like channels in volts: 4 Hz, 4 mm stroke, a force proportional to
// velocity plus the current (so each run is recognisable), sampled at `rate`.
struct Volts {
  Eigen::VectorXd time_s, c1v, c2v;
};

Volts synthetic_volts(double current_a, double rate_hz, Eigen::Index n = 400) {
  Volts v;
  v.time_s = Eigen::VectorXd::LinSpaced(n, 0.0, static_cast<double>(n - 1) / rate_hz);
  v.c1v = (2 * kPi * 4.0 * v.time_s.array()).sin() * 4.0;
  v.c2v = (2 * kPi * 4.0 * v.time_s.array()).cos() * 0.5 + current_a;
  return v;
}

void write_bench_file(const fs::path& folder, double current_a, double frequency_hz = 4.0) {
  const auto v = synthetic_volts(current_a, mrid::kBenchSampleRateHz);
  mrid::write_mat(folder / mrid::bench_file_name(current_a, frequency_hz),
                  {{"C1V", v.c1v.transpose()}, {"C2V", v.c2v.transpose()}});
}

}  // namespace

TEST_CASE("bench file names follow MATLAB num2str for 0:0.1:1.1 A", "[io][campaign]") {
  const std::vector<std::string> expected = {
      "0A4Hz.mat",   "0.1A4Hz.mat", "0.2A4Hz.mat", "0.3A4Hz.mat", "0.4A4Hz.mat", "0.5A4Hz.mat",
      "0.6A4Hz.mat", "0.7A4Hz.mat", "0.8A4Hz.mat", "0.9A4Hz.mat", "1A4Hz.mat",   "1.1A4Hz.mat"};
  // Both ways a script produces the currents: k * 0.1 and repeated addition
  // (which gives 0.30000000000000004, 0.7999999999999999, ...).
  double summed = 0.0;
  for (size_t k = 0; k < expected.size(); ++k) {
    CHECK(mrid::bench_file_name(static_cast<double>(k) * 0.1, 4.0) == expected[k]);
    CHECK(mrid::bench_file_name(summed, 4) == expected[k]);
    summed += 0.1;
    const auto parsed = mrid::parse_bench_file_name(expected[k]);
    REQUIRE(parsed);
    // strtod of "0.3" is the double nearest 3/10, as is 3.0 / 10.
    CHECK(parsed->current_a == static_cast<double>(k) / 10.0);
    CHECK(parsed->frequency_hz == 4.0);
  }
  CHECK(mrid::bench_file_name(0.25, 2.5) == "0.25A2.5Hz.mat");
  CHECK(mrid::bench_file_name(2, 10) == "2A10Hz.mat");
  CHECK(mrid::bench_file_name(-0.0, 4) == "0A4Hz.mat");
  CHECK_THAT(error_of([] { mrid::bench_file_name(-0.1, 4); }), Contains("-0.1"));
  CHECK_THAT(error_of([] { mrid::bench_file_name(0.1, 0); }), Contains("frequency"));
}

TEST_CASE("names that are not bench files are not parsed", "[io][campaign]") {
  for (const char* name : {"A4Hz.mat", "1.A4Hz.mat", "-1A4Hz.mat", "1A4Hz.mat.bak", "1A4hz.mat",
                           "1A4Hz.MAT", "1A4Hz.csv", "1.1A.mat", "x1A4Hz.mat", "DataLookup.mat",
                           "1e1A4Hz.mat", ""}) {
    INFO(name);
    CHECK_FALSE(mrid::parse_bench_file_name(name));
  }
  const auto parsed = mrid::parse_bench_file_name("12.75A0.5Hz.mat");
  REQUIRE(parsed);
  CHECK(parsed->current_a == 12.75);
  CHECK(parsed->frequency_hz == 0.5);
}

TEST_CASE("a bench folder loads with the bench defaults, sorted by current", "[io][campaign]") {
  TempDir dir;
  const fs::path folder = dir / "rd1005";
  fs::create_directory(folder);
  for (double current : {1.0, 0.0, 0.5}) write_bench_file(folder, current);
  mrid::write_mat(folder / "DataLookup.mat", {{"Fqa", Eigen::MatrixXd::Zero(2, 2)}});

  const auto campaign = mrid::load_campaign(folder);
  CHECK(campaign.name == "rd1005");
  CHECK(campaign.source == folder);
  CHECK(campaign.stroke_frequency_hz == 4.0);
  CHECK_FALSE(campaign.stroke_amplitude_mm);
  REQUIRE(campaign.runs.size() == 3);
  CHECK(campaign.runs[0].current_a == 0.0);
  CHECK(campaign.runs[1].current_a == 0.5);
  CHECK(campaign.runs[2].current_a == 1.0);
  for (const auto& run : campaign.runs) {
    const auto volts = synthetic_volts(run.current_a, 800);
    CHECK(run.file == folder / mrid::bench_file_name(run.current_a, 4));
    CHECK(run.sample_rate_hz == 800.0);
    // Calibration is a multiplication by 1 and by 1000, exact up to one rounding.
    CHECK(run.displacement_mm.isApprox(volts.c1v * 1.0, 1e-15));
    CHECK(run.force_n.isApprox(volts.c2v * 1000.0, 1e-15));
  }
  REQUIRE(campaign.warnings.size() == 1);
  CHECK_THAT(campaign.warnings[0], Contains("DataLookup.mat") && Contains("ignored"));
}

TEST_CASE("bench folders with inconsistent names are rejected", "[io][campaign]") {
  TempDir dir;
  std::vector<std::string> expected;
  SECTION("two frequencies") {
    write_bench_file(dir.path(), 0.0, 4.0);
    write_bench_file(dir.path(), 0.1, 2.0);
    expected = {"0A4Hz.mat", "0.1A2Hz.mat", "stroke frequency"};
  }
  SECTION("one current spelt two ways") {
    write_bench_file(dir.path(), 0.1);
    fs::copy_file(dir / "0.1A4Hz.mat", dir / "0.10A4Hz.mat");
    expected = {"0.1A4Hz.mat", "0.10A4Hz.mat", "0.1 A"};
  }
  SECTION("neither a manifest nor bench files") {
    write_file(dir / "notes.txt", "hello");
    expected = {"campaign.toml", "A<frequency>Hz.mat"};
  }
  SECTION("C2V missing") {
    mrid::write_mat(dir / "0A4Hz.mat", {{"C1V", Eigen::VectorXd::Zero(10)}});
    expected = {"0A4Hz.mat", "no variable 'C2V'", "C1V"};
  }
  SECTION("channels of different lengths") {
    mrid::write_mat(dir / "0A4Hz.mat",
                    {{"C1V", Eigen::VectorXd::Zero(10)}, {"C2V", Eigen::VectorXd::Zero(9)}});
    expected = {"0A4Hz.mat", "'C1V' has 10 samples", "'C2V' has 9"};
  }
  SECTION("a single sample") {
    mrid::write_mat(dir / "0A4Hz.mat",
                    {{"C1V", Eigen::VectorXd::Zero(1)}, {"C2V", Eigen::VectorXd::Zero(1)}});
    expected = {"0A4Hz.mat", "1 samples; at least 2"};
  }
  SECTION("a NaN sample") {
    Eigen::VectorXd force = Eigen::VectorXd::Zero(10);
    force[7] = std::numeric_limits<double>::quiet_NaN();
    mrid::write_mat(dir / "0A4Hz.mat", {{"C1V", Eigen::VectorXd::Zero(10)}, {"C2V", force}});
    expected = {"0A4Hz.mat", "variable 'C2V'", "sample 7 (0-based)", "nan"};
  }
  const auto message = error_of([&] { mrid::load_campaign(dir.path()); });
  CHECK_THAT(message, Contains(dir.path().string()));
  for (const auto& part : expected) CHECK_THAT(message, Contains(part));
}

TEST_CASE("a missing path or an unsupported file is reported", "[io][campaign]") {
  TempDir dir;
  CHECK_THAT(error_of([&] { mrid::load_campaign(dir / "nowhere"); }),
             Contains("nowhere") && Contains("no such file or folder"));
  write_file(dir / "0A4Hz.csv", "a\n1\n");
  CHECK_THAT(error_of([&] { mrid::load_campaign(dir / "0A4Hz.csv"); }),
             Contains("0A4Hz.csv") && Contains("expected a folder"));
}

TEST_CASE("a manifest campaign of CSV runs derives the sample rate from time", "[io][campaign]") {
  TempDir dir;
  for (double current : {0.8, 0.2}) {
    const auto v = synthetic_volts(current, 1000.0);
    mrid::write_csv(dir / ("run_" + std::to_string(static_cast<int>(current * 10)) + ".csv"),
                    {"t", "x_volts", "f_volts"}, {v.time_s, v.c1v, v.c2v}, 17);
  }
  write_file(dir / "campaign.toml", R"(
name = "rig B"
[calibration]
displacement_mm_per_volt = 2.0
force_n_per_volt = -250.0
[columns]
displacement = "x_volts"
force = "f_volts"
time = "t"
[stroke]
frequency_hz = 4
amplitude_mm = 8
[filter]
cutoff_hz = 20
[span]
cycles = 1
[fit]
multistart = 3
[junk]
[[run]]
file = "run_8.csv"
current_a = 0.8
[[run]]
file = "run_2.csv"
current_a = 0.2
)");
  // Both the folder and the manifest itself are accepted.
  const bool via_folder = GENERATE(true, false);
  const auto source = via_folder ? dir.path() : dir / "campaign.toml";
  CHECK_THROWS_WITH(mrid::load_campaign(source), Contains("unknown key 'junk'"));
  const auto campaign = mrid::load_campaign(source, {.lenient = true});
  CHECK(campaign.source == dir / "campaign.toml");
  CHECK(campaign.name == "rig B");
  CHECK(campaign.stroke_frequency_hz == 4.0);
  CHECK(campaign.stroke_amplitude_mm == 8.0);
  CHECK(campaign.filter.cutoff_hz == 20.0);
  CHECK(campaign.span.cycles == 1);
  CHECK(campaign.fit.multistart == 3);
  REQUIRE(campaign.warnings.size() == 1);
  CHECK_THAT(campaign.warnings[0], Contains("'junk'"));
  REQUIRE(campaign.runs.size() == 2);
  CHECK(campaign.runs[0].current_a == 0.2);
  CHECK(campaign.runs[1].current_a == 0.8);
  for (const auto& run : campaign.runs) {
    const auto v = synthetic_volts(run.current_a, 1000.0);
    // The time column spans 399 steps of 1 ms written with 17 digits, so the
    // mean step is 1 ms to within a few ulps.
    CHECK(run.sample_rate_hz == Approx(1000.0).epsilon(1e-12));
    CHECK(run.displacement_mm.isApprox(v.c1v * 2.0, 1e-15));
    CHECK(run.force_n.isApprox(v.c2v * -250.0, 1e-15));
  }
}

// A white-noise rig's export as distributed: time, acceleration,
// displacement in cm, the driver's command voltage, an fs column empty after
// its first row, velocity, force; a trailing comma on every line.
void write_rig_export(const std::filesystem::path& file, const std::function<double(int)>& volts) {
  std::string text = "time,acc,disp_cm,voltage,fs,vel,force,\n";
  for (int k = 0; k < 3000; ++k) {
    const double t = k / 1000.0, x = 0.4 * std::sin(2 * M_PI * 2.0 * t);
    char row[256];
    std::snprintf(row, sizeof row, "%.4f,%.5f,%.6f,%.5f,%s,%.5f,%.4f,\n", t, -x * 158.0, x, volts(k),
                  k == 0 ? "1000" : "", x * 12.6, 300.0 * std::cos(2 * M_PI * 2.0 * t));
    text += row;
  }
  write_file(file, text);
}

std::string rig_manifest(const std::string& runs) {
  return R"(
[calibration]
displacement_mm_per_volt = 10.0   # the column is in cm
force_n_per_volt = 1.0
current_a_per_volt = 0.4          # the current driver's gain
[columns]
time = "time"
displacement = "disp_cm"
force = "force"
current = "voltage"
)" + runs;
}

TEST_CASE("a current channel gives the run's current", "[io][campaign]") {
  TempDir dir;
  // 1.25 V ± 5 mV of ripple → 0.5 A, rounded to 1 mA.
  write_rig_export(dir / "steady.csv", [](int k) { return 1.25 + 0.005 * std::sin(0.7 * k); });
  write_file(dir / "campaign.toml", rig_manifest("[[run]]\nfile = \"steady.csv\"\n"));
  const auto campaign = mrid::load_campaign(dir.path());
  REQUIRE(campaign.runs.size() == 1);
  CHECK(campaign.runs[0].current_a == 0.5);
  CHECK(campaign.runs[0].sample_rate_hz == Approx(1000.0).epsilon(1e-9));
  CHECK(campaign.runs[0].displacement_mm.maxCoeff() == Approx(4.0).epsilon(1e-4));  // 0.4 cm
  CHECK(campaign.warnings.empty());

  // The manifest's current_a wins over the channel, with a warning when they disagree.
  write_file(dir / "campaign.toml", rig_manifest("[[run]]\nfile = \"steady.csv\"\ncurrent_a = 0.75\n"));
  const auto stated = mrid::load_campaign(dir.path());
  CHECK(stated.runs[0].current_a == 0.75);
  REQUIRE(stated.warnings.size() == 1);
  CHECK_THAT(stated.warnings[0], Contains("steady.csv") && Contains("reads 0.5 A") && Contains("using current_a"));
}

TEST_CASE("a current that switches within a run is kept sample by sample", "[io][campaign]") {
  TempDir dir;
  // The command switches between 0 and 2.25 V every 0.25 s, as a white-noise test's does.
  const auto volts = [](int k) { return (k / 250) % 2 ? 2.25 : 0.0; };
  write_rig_export(dir / "switching.csv", volts);
  write_file(dir / "campaign.toml", rig_manifest("[[run]]\nfile = \"switching.csv\"\n"));
  const auto campaign = mrid::load_campaign(dir.path());
  REQUIRE(campaign.runs.size() == 1);
  const auto& run = campaign.runs[0];
  REQUIRE(run.current_series_a.size() == run.displacement_mm.size());
  // × the driver's gain of rig_manifest (0.4 A/V): 0 and 0.9 A, exactly.
  for (Eigen::Index k = 0; k < run.current_series_a.size(); ++k)
    REQUIRE(run.current_series_a[k] == Approx(0.4 * volts(static_cast<int>(k))).margin(1e-12));
  CHECK(run.current_a == Approx(run.current_series_a.mean()).margin(5e-4));  // rounded to 1 mA

  // A stated constant current contradicts the channel: which one is meant is the user's call.
  write_file(dir / "campaign.toml", rig_manifest("[[run]]\nfile = \"switching.csv\"\ncurrent_a = 0.5\n"));
  CHECK_THROWS_WITH(mrid::load_campaign(dir.path()),
                    Contains("switching.csv") && Contains("column 'voltage'") && Contains("varies from 0 to 0.9 A") &&
                        Contains("remove current_a"));
}

// An MR damper coil takes 0 to 3 A: 400 A/V instead of 0.4 A/V makes every
// current a thousand times too large, which must not be fitted as is.
TEST_CASE("a current calibration giving kiloamperes names the run, the column and the key", "[io][campaign]") {
  TempDir dir;
  std::string manifest = rig_manifest("[[run]]\nfile = \"steady.csv\"\n");
  manifest.replace(manifest.find("current_a_per_volt = 0.4"), 24, "current_a_per_volt = 400");
  SECTION("a constant current") {
    write_rig_export(dir / "steady.csv", [](int k) { return 1.25 + 0.005 * std::sin(0.7 * k); });
  }
  SECTION("a switching current") {
    write_rig_export(dir / "steady.csv", [](int k) { return (k / 250) % 2 ? 1.25 : 0.0; });
  }
  write_file(dir / "campaign.toml", manifest);
  CHECK_THAT(error_of([&] { mrid::load_campaign(dir.path()); }),
             Contains((dir / "steady.csv").string() + ": column 'voltage' (current) reads 50") &&
                 Contains("calibration.current_a_per_volt = 400") && Contains("campaign.toml"));
}

TEST_CASE("a .mat run's current variable is held to the same bound", "[io][campaign]") {
  TempDir dir;
  const auto v = synthetic_volts(0.0, 800.0);
  mrid::write_mat(dir / "r.mat", {{"C1V", v.c1v}, {"C2V", v.c2v}, {"I", Eigen::VectorXd::Constant(v.c1v.size(), 2.0)}});
  const std::string head = "sample_rate_hz = 800\n[columns]\ncurrent = \"I\"\n[calibration]\n";
  write_file(dir / "campaign.toml", head + "current_a_per_volt = 0.5\n[[run]]\nfile = \"r.mat\"\n");
  CHECK(mrid::load_campaign(dir.path()).runs.at(0).current_a == 1.0);
  write_file(dir / "campaign.toml", head + "current_a_per_volt = 500\n[[run]]\nfile = \"r.mat\"\n");
  CHECK_THAT(error_of([&] { mrid::load_campaign(dir.path()); }),
             Contains((dir / "r.mat").string() + ": variable 'I' (current) reads 1000 A") &&
                 Contains("calibration.current_a_per_volt"));
}

TEST_CASE("a run without current_a needs a current channel", "[io][campaign]") {
  TempDir dir;
  write_rig_export(dir / "steady.csv", [](int) { return 1.0; });
  write_file(dir / "campaign.toml", "sample_rate_hz = 1000\n[columns]\ndisplacement = \"disp_cm\"\n"
                                    "force = \"force\"\n[[run]]\nfile = \"steady.csv\"\n");
  CHECK_THROWS_WITH(mrid::load_campaign(dir.path()),
                    Contains("campaign.toml") && Contains("current_a") && Contains("[columns] current"));
}

TEST_CASE("a manifest campaign of MAT runs uses the named variables", "[io][campaign]") {
  TempDir dir;
  const auto v = synthetic_volts(0.3, 500.0);
  mrid::write_mat(dir / "r.mat", {{"lvdt", v.c1v}, {"cell", v.c2v}, {"tt", v.time_s}},
                  mrid::MatVersion::v73);
  write_file(dir / "campaign.toml", R"(
sample_rate_hz = 500
[columns]
displacement = "lvdt"
force = "cell"
[[run]]
file = "r.mat"
current_a = 0.3
)");
  const auto campaign = mrid::load_campaign(dir.path());
  CHECK(campaign.name == dir.path().filename().string());
  REQUIRE(campaign.runs.size() == 1);
  CHECK(campaign.runs[0].sample_rate_hz == 500.0);
  CHECK(campaign.runs[0].force_n.isApprox(v.c2v * 1000.0, 1e-15));
  CHECK_FALSE(campaign.stroke_frequency_hz);
}

TEST_CASE("bad runs in a manifest campaign are reported naming the run file", "[io][campaign]") {
  TempDir dir;
  const auto run_file = dir / "r.csv";
  std::string manifest_extra;
  std::vector<std::string> expected;
  const auto v = synthetic_volts(0.0, 1000.0, 10);
  SECTION("a gap in the time column") {
    Eigen::VectorXd t = v.time_s;
    t.tail(5).array() += 0.0005;  // the step into row 6 is 1.5 ms, not 1 ms
    mrid::write_csv(run_file, {"t", "C1V", "C2V"}, {t, v.c1v, v.c2v}, 17);
    manifest_extra = "[columns]\ntime = \"t\"\n";
    expected = {run_file.string() + ":7: time step 0.0015", "1 %"};
  }
  SECTION("time running backwards") {
    Eigen::VectorXd t = v.time_s.reverse();
    mrid::write_csv(run_file, {"t", "C1V", "C2V"}, {t, v.c1v, v.c2v}, 17);
    manifest_extra = "[columns]\ntime = \"t\"\n";
    expected = {run_file.string(), "time channel does not increase"};
  }
  SECTION("time disagreeing with sample_rate_hz") {
    mrid::write_csv(run_file, {"t", "C1V", "C2V"}, {v.time_s, v.c1v, v.c2v}, 17);
    manifest_extra = "sample_rate_hz = 800\n[columns]\ntime = \"t\"\n";
    expected = {run_file.string(), "gives 1000 Hz", "sample_rate_hz = 800"};
  }
  SECTION("a column missing") {
    mrid::write_csv(run_file, {"C1V", "force"}, {v.c1v, v.c2v});
    manifest_extra = "sample_rate_hz = 1000\n";
    expected = {run_file.string(), "no column 'C2V'", "'C1V', 'force'"};
  }
  SECTION("a NaN cell") {
    write_file(run_file, "C1V,C2V\n0,0\n1,nan\n");
    manifest_extra = "sample_rate_hz = 1000\n";
    expected = {run_file.string() + ":3:3: non-finite value 'nan' in column 'C2V'"};
  }
  SECTION("a single row") {
    write_file(run_file, "C1V,C2V\n0,0\n");
    manifest_extra = "sample_rate_hz = 1000\n";
    expected = {run_file.string(), "1 samples; at least 2"};
  }
  write_file(dir / "campaign.toml",
             manifest_extra + "[[run]]\nfile = \"r.csv\"\ncurrent_a = 0\n");
  const auto message = error_of([&] { mrid::load_campaign(dir.path()); });
  for (const auto& part : expected) CHECK_THAT(message, Contains(part));
}

TEST_CASE("a time column printed to 0.1 ms gives a 3 kHz record's rate, and a dropped sample is still found", "[io][campaign]") {
  // 0.3 or 0.4 ms between rows: the steps differ from the median by one unit
  // of the printed resolution, which is rounding, not a gap.
  TempDir dir;
  const auto v = synthetic_volts(0.0, 3000.0, 9000);
  const auto write = [&](const Eigen::VectorXd& t, const Eigen::VectorXd& x, const Eigen::VectorXd& f) {
    std::string text = "time,C1V,C2V\n";
    for (Eigen::Index k = 0; k < t.size(); ++k) {
      char row[96];
      std::snprintf(row, sizeof row, "%.4f,%.6f,%.6f\n", t[k], x[k], f[k]);
      text += row;
    }
    write_file(dir / "r.csv", text);
    write_file(dir / "campaign.toml", "[columns]\ntime = \"time\"\n[[run]]\nfile = \"r.csv\"\ncurrent_a = 0\n");
  };
  write(v.time_s, v.c1v, v.c2v);
  const auto campaign = mrid::load_campaign(dir.path());
  // The endpoints' rounding (±0.05 ms over 3 s) bounds the rate's error: 2e-5.
  CHECK(campaign.runs.at(0).sample_rate_hz == Approx(3000.0).epsilon(2e-5));
  // Sample 4000 dropped: one step of 0.7 ms among 0.3 and 0.4 ms.
  Eigen::VectorXd t(8999), x(8999), f(8999);
  t << v.time_s.head(4000), v.time_s.tail(4999);
  x << v.c1v.head(4000), v.c1v.tail(4999);
  f << v.c2v.head(4000), v.c2v.tail(4999);
  write(t, x, f);
  CHECK_THAT(error_of([&] { mrid::load_campaign(dir.path()); }),
             Contains("r.csv:4002: time step 0.0007") && Contains("printed resolution 0.0001"));
}

TEST_CASE("a MAT run's time variable is checked like a CSV time column", "[io][campaign]") {
  TempDir dir;
  const auto v = synthetic_volts(0.0, 1000.0, 10);
  Eigen::VectorXd t = v.time_s;
  t[4] += 0.0003;
  mrid::write_mat(dir / "r.mat", {{"C1V", v.c1v}, {"C2V", v.c2v}, {"time", t}});
  write_file(dir / "campaign.toml",
             "[columns]\ntime = \"time\"\n[[run]]\nfile = \"r.mat\"\ncurrent_a = 0\n");
  const auto message = error_of([&] { mrid::load_campaign(dir.path()); });
  CHECK_THAT(message, Contains((dir / "r.mat").string()) && Contains("variable 'time' sample 4") &&
                          Contains("1 %"));
}

TEST_CASE("a run file of an unknown type is reported", "[io][campaign]") {
  TempDir dir;
  write_file(dir / "r.dat", "1 2\n");
  write_file(dir / "campaign.toml",
             "sample_rate_hz = 800\n[[run]]\nfile = \"r.dat\"\ncurrent_a = 0\n");
  CHECK_THAT(error_of([&] { mrid::load_campaign(dir.path()); }),
             Contains("r.dat") && Contains("expected .csv or .mat") && Contains("campaign.toml"));
}

// ---- DAQ exports: acquisitions split at pause/resume events ----

namespace {

std::vector<std::pair<size_t, size_t>> rows_of(const std::vector<std::string>& events) {
  std::vector<std::pair<size_t, size_t>> out;
  for (const auto& a : mrid::split_acquisitions(events)) out.emplace_back(a.begin, a.end);
  return out;
}

// A DAQ-style export: preamble, header, rows numbered from 1 whose CHANNEL0 is
// the row number / 1000 V and CHANNEL1 minus it; `events` by row (1-based).
std::string daq_export(size_t rows, const std::map<size_t, std::string>& events, int rate_hz = 200) {
  std::string out = "Header Size:  7\r\nVersion:  2\r\nSampling Interval:  " + std::to_string(1.0 / rate_hz) +
                    "\r\nSampling Rate:  " + std::to_string(rate_hz) + "\r\nSample Count:  " + std::to_string(rows) +
                    "\r\nDevice Serial Number:  0\r\n"
                    "Sample Number, Date/Time, CHANNEL0, CHANNEL1, Events\r\n";
  for (size_t r = 1; r <= rows; ++r) {
    out += std::to_string(r) + ",   04/29/2022 12:11:14.596 PM, " + std::to_string(r / 1000.0) +
           ", " + std::to_string(-(r / 1000.0));
    if (const auto it = events.find(r); it != events.end()) out += ", " + it->second;
    out += "\r\n";
  }
  return out;
}

const std::string kDaqManifestHead = R"(sample_rate_hz = 200
[calibration]
displacement_mm_per_volt = 10.0
force_n_per_volt = 1000.0
[columns]
displacement = "CHANNEL0"
force = "CHANNEL1"
events = "Events"
)";

std::string daq_run(const std::string& file, int segment, double current) {
  return "[[run]]\nfile = \"" + file + "\"\nsegment = " + std::to_string(segment) +
         "\ncurrent_a = " + std::to_string(current) + "\n";
}

}  // namespace

TEST_CASE("acquisitions are split at pause/stop and start at resume/start", "[io][campaign]") {
  using Rows = std::vector<std::pair<size_t, size_t>>;
  // The DAQ's own pattern: start, pause (inclusive), resume on the next row.
  CHECK(rows_of({"DAQ Start", "", "DAQ Pause", "DAQ Resume", "", "DAQ Pause"}) ==
        Rows{{0, 3}, {3, 6}});
  // Rows between a pause and the next resume were recorded while paused.
  CHECK(rows_of({"", "daq pause", "", "", "DAQ RESUME", "", ""}) == Rows{{0, 2}, {4, 7}});
  // A pause without a resume: the next acquisition starts on the row after it.
  CHECK(rows_of({"", "Pause", "", "", "Stop", ""}) == Rows{{0, 2}, {2, 5}, {5, 6}});
  // A resume after the next pause does not count for this acquisition.
  CHECK(rows_of({"", "pause", "", "pause", "resume", ""}) == Rows{{0, 2}, {2, 4}, {4, 6}});
  // A pause on the last row leaves no empty acquisition; none at all: one.
  CHECK(rows_of({"", "", "DAQ Pause"}) == Rows{{0, 3}});
  CHECK(rows_of({"", "", ""}) == Rows{{0, 3}});
  CHECK(rows_of({"note", "", "trigger"}) == Rows{{0, 3}});
  CHECK(rows_of({}).empty());
  // Rows before the first start were not part of it either.
  CHECK(rows_of({"", "", "DAQ Start", ""}) == Rows{{2, 4}});
  CHECK(rows_of({"DAQ Pause", "DAQ Pause"}) == Rows{{0, 1}, {1, 2}});
}

TEST_CASE("a manifest's segments are the acquisitions of a DAQ export", "[io][campaign]") {
  TempDir dir;
  // Acquisitions: rows 1-4 (pause), 6-9 (resume at 6, row 5 recorded while paused),
  // 10-12 (pause without resume before it), and a pause on the last row.
  write_file(dir / "raw.txt", daq_export(12, {{1, "DAQ Start"},
                                              {4, "DAQ Pause"},
                                              {6, "DAQ Resume"},
                                              {9, "DAQ Pause"},
                                              {12, "DAQ Pause"}}));
  write_file(dir / "campaign.toml", kDaqManifestHead + daq_run("raw.txt", 2, 1.0) +
                                        daq_run("raw.txt", 0, 0.0) + daq_run("raw.txt", 1, 0.5) +
                                        "window_s = [0.005, 0.015]\n");
  const auto campaign = mrid::load_campaign(dir.path());
  REQUIRE(campaign.runs.size() == 3);
  const auto rows = [](std::initializer_list<double> numbers) {
    Eigen::VectorXd v(static_cast<Eigen::Index>(numbers.size()));
    Eigen::Index i = 0;
    for (double n : numbers) v[i++] = n / 1000.0;
    return v;
  };
  CHECK(campaign.runs[0].segment == 0);
  CHECK(campaign.runs[0].displacement_mm.isApprox(rows({1, 2, 3, 4}) * 10.0, 1e-12));
  CHECK(campaign.runs[0].force_n.isApprox(rows({1, 2, 3, 4}) * -1000.0, 1e-12));
  CHECK_FALSE(campaign.runs[0].window_s);
  CHECK(campaign.runs[1].segment == 1);
  CHECK(campaign.runs[1].displacement_mm.isApprox(rows({6, 7, 8, 9}) * 10.0, 1e-12));
  REQUIRE(campaign.runs[1].window_s);
  CHECK(*campaign.runs[1].window_s == std::array<double, 2>{0.005, 0.015});
  CHECK(campaign.runs[2].segment == 2);
  CHECK(campaign.runs[2].displacement_mm.isApprox(rows({10, 11, 12}) * 10.0, 1e-12));
  for (const auto& run : campaign.runs) CHECK(run.sample_rate_hz == 200.0);
}

// The export states its rate above the header; a manifest that says
// otherwise would scale every frequency and velocity by the ratio.
TEST_CASE("a sample rate that contradicts the DAQ preamble names the line and both rates", "[io][campaign]") {
  TempDir dir;
  write_file(dir / "raw.txt", daq_export(12, {}));  // "Sampling Rate:  200" on line 4
  std::string head = kDaqManifestHead;
  head.replace(head.find("sample_rate_hz = 200"), 20, "sample_rate_hz = 100");
  write_file(dir / "campaign.toml", head + daq_run("raw.txt", 0, 0.0));
  CHECK_THROWS_WITH(mrid::load_campaign(dir.path()),
                    Catch::Contains("raw.txt:4: the file states 200 Hz") &&
                        Catch::Contains("sets sample_rate_hz = 100: one of them is wrong"));
  write_file(dir / "campaign.toml", head + daq_run("raw.txt", 0, 0.0) + "sample_rate_hz = 200\n");
  CHECK(mrid::load_campaign(dir.path()).runs.at(0).sample_rate_hz == 200.0);  // the run's own rate agrees
  // A rate in other units is not read as a number of Hz ("1 kHz" is not 1 Hz).
  std::string export_text = daq_export(12, {});
  export_text.replace(export_text.find("Sampling Rate:  200"), 19, "Sampling Rate:  0.2 kHz");
  write_file(dir / "raw.txt", export_text);
  write_file(dir / "campaign.toml", kDaqManifestHead + daq_run("raw.txt", 0, 0.0));
  CHECK(mrid::load_campaign(dir.path()).runs.at(0).sample_rate_hz == 200.0);
}

TEST_CASE("a segment that does not exist names the file and its acquisitions", "[io][campaign]") {
  TempDir dir;
  std::map<size_t, std::string> events = {{1, "DAQ Start"}};
  for (size_t k = 1; k <= 5; ++k) events[4 * k] = "DAQ Pause";
  for (size_t k = 1; k < 5; ++k) events[4 * k + 1] = "DAQ Resume";
  write_file(dir / "raw.txt", daq_export(20, events));
  write_file(dir / "campaign.toml", kDaqManifestHead + daq_run("raw.txt", 4, 0.0));
  CHECK(mrid::load_campaign(dir.path()).runs.at(0).displacement_mm.size() == 4);
  write_file(dir / "campaign.toml", kDaqManifestHead + daq_run("raw.txt", 5, 0.0));
  CHECK_THAT(error_of([&] { mrid::load_campaign(dir.path()); }),
             Contains((dir / "raw.txt").string() + ": segment 5 does not exist: the file holds 5 "
                                                   "acquisitions (segments 0 to 4)") &&
                 Contains("column 'Events'"));
}

TEST_CASE("errors in a segment name the file and the segment", "[io][campaign]") {
  TempDir dir;
  // Segment 1 is the single row 3: too short to fit.
  write_file(dir / "raw.txt", daq_export(5, {{2, "DAQ Pause"}, {3, "DAQ Pause"}}));
  write_file(dir / "campaign.toml", kDaqManifestHead + daq_run("raw.txt", 1, 0.0));
  CHECK_THAT(error_of([&] { mrid::load_campaign(dir.path()); }),
             Contains((dir / "raw.txt").string() + " (segment 1): column 'CHANNEL0' has 1 samples"));
  // A segment on a .mat run cannot be honoured.
  const auto v = synthetic_volts(0.0, 200.0, 10);
  mrid::write_mat(dir / "r.mat", {{"CHANNEL0", v.c1v}, {"CHANNEL1", v.c2v}});
  write_file(dir / "campaign.toml", kDaqManifestHead + daq_run("r.mat", 0, 0.0));
  CHECK_THAT(error_of([&] { mrid::load_campaign(dir.path()); }),
             Contains("r.mat: segment 0") && Contains("only CSV/text exports"));
}

TEST_CASE("per-run columns and sample rates, equal currents keep manifest order", "[io][campaign]") {
  TempDir dir;
  write_file(dir / "fast.txt", daq_export(6, {{3, "DAQ Pause"}, {4, "DAQ Resume"}}, 1000));
  // The slow file wires the channels the other way round, has a time column, a
  // trailing separator and no events (it is one acquisition: no segment).
  write_file(dir / "slow.csv", "time,force_v,disp_v,\n0,-0.001,0.001,\n0.005,-0.002,0.002,\n"
                               "0.010,-0.003,0.003,\n");
  const std::string runs = R"(
[[run]]
file = "slow.csv"
current_a = 0.5
columns = { displacement = "disp_v", force = "force_v", time = "time" }
[[run]]
file = "fast.txt"
segment = 1
current_a = 0.5
sample_rate_hz = 1000
[[run]]
file = "fast.txt"
segment = 0
current_a = 0.25
sample_rate_hz = 1000
)";
  write_file(dir / "campaign.toml", kDaqManifestHead + runs);
  const auto campaign = mrid::load_campaign(dir.path());
  REQUIRE(campaign.runs.size() == 3);
  CHECK(campaign.runs[0].current_a == 0.25);
  CHECK(campaign.runs[0].segment == 0);
  // Equal currents: slow.csv before fast.txt segment 1, as listed.
  CHECK(campaign.runs[1].file == dir / "slow.csv");
  CHECK_FALSE(campaign.runs[1].segment);
  CHECK(campaign.runs[2].file == dir / "fast.txt");
  CHECK(campaign.runs[2].segment == 1);
  CHECK(campaign.runs[0].sample_rate_hz == 1000.0);
  CHECK(campaign.runs[1].sample_rate_hz == Approx(200.0).epsilon(1e-12));
  CHECK(campaign.runs[1].displacement_mm.isApprox(Eigen::Vector3d(0.01, 0.02, 0.03), 1e-12));
  CHECK(campaign.runs[1].force_n.isApprox(Eigen::Vector3d(-1, -2, -3), 1e-12));
  CHECK(campaign.runs[2].displacement_mm.isApprox(Eigen::Vector3d(0.04, 0.05, 0.06), 1e-12));

  // A misspelt per-run name: the header is not found, naming what was looked for.
  auto manifest = kDaqManifestHead + runs;
  manifest.replace(manifest.find("\"disp_v\""), 8, "\"disp_V\"");
  write_file(dir / "campaign.toml", manifest);
  CHECK_THAT(error_of([&] { mrid::load_campaign(dir.path()); }),
             Contains((dir / "slow.csv").string()) && Contains("'disp_V', 'force_v', 'time'") &&
                 Contains("no column 'disp_V'"));
}

TEST_CASE("the shipped real DAQ exports load as 15 acquisitions", "[io][campaign][real]") {
  const fs::path manifest = fs::path(MRID_SOURCE_DIR) / "fixtures" / "real" / "campaign.toml";
  const auto campaign = mrid::load_campaign(manifest);
  CHECK(campaign.warnings.empty());
  CHECK_FALSE(campaign.stroke_frequency_hz);
  REQUIRE(campaign.runs.size() == 15);
  struct Expected {
    std::string file;
    double rate;
    std::vector<Eigen::Index> samples;
  };
  const std::vector<Expected> files = {
      {"raw_sine_ME10mm2Hz.txt", 1000, {11900, 10100, 9100, 9400, 11200}},
      {"raw_sine_ME25mm0x25Hz.txt", 200, {6000, 6140, 6180, 6480, 6400}},
      {"raw_sine_ME2mm5Hz.txt", 200, {1860, 1200, 1120, 1260, 1980}}};
  const std::vector<double> currents = {0.0, 0.25, 0.5, 0.75, 1.0};
  // Sorted by current, each current in manifest (file) order.
  for (size_t k = 0; k < currents.size(); ++k) {
    for (size_t f = 0; f < files.size(); ++f) {
      const auto& run = campaign.runs[k * files.size() + f];
      INFO(files[f].file << " segment " << k);
      CHECK(run.file.filename() == files[f].file);
      CHECK(run.segment == static_cast<int>(k));
      CHECK(run.current_a == currents[k]);
      CHECK(run.sample_rate_hz == files[f].rate);
      CHECK(run.displacement_mm.size() == files[f].samples[k]);
      // The LVDT sits near -3 V: about -30 mm once calibrated, whichever the channel.
      CHECK(run.displacement_mm.mean() == Approx(-30.0).margin(3.0));
    }
  }
  // The force amplitude grows with the current in every file (peak to peak:
  // about 450 N at 0 A to 2.7-3.2 kN at 1 A; the RMS is not monotonic, as the
  // lead-in at rest differs between acquisitions).
  for (size_t f = 0; f < files.size(); ++f) {
    double previous = 0.0;
    for (size_t k = 0; k < currents.size(); ++k) {
      const auto& force = campaign.runs[k * files.size() + f].force_n;
      const double peak_to_peak = force.maxCoeff() - force.minCoeff();
      INFO(files[f].file << " segment " << k << ": force peak to peak " << peak_to_peak << " N");
      CHECK(peak_to_peak > 1.1 * previous);
      CHECK(peak_to_peak > 300.0);
      previous = peak_to_peak;
    }
  }
}

// [[file]] is short for one [[run]] per acquisition of a DAQ export, and the
// rate its preamble states needs no sample_rate_hz.
TEST_CASE("a file block is one run per acquisition at the rate the export states", "[io][campaign]") {
  TempDir dir;
  write_file(dir / "raw.txt", daq_export(12, {{1, "DAQ Start"}, {4, "DAQ Pause"}, {6, "DAQ Resume"},
                                              {9, "DAQ Pause"}, {12, "DAQ Pause"}}, 500));
  std::string head = kDaqManifestHead;
  head.erase(0, head.find('\n') + 1);  // no sample_rate_hz
  write_file(dir / "campaign.toml", head + "[[file]]\nfile = \"raw.txt\"\ncurrents_a = [0, 0.5, 1]\n");
  const auto campaign = mrid::load_campaign(dir.path());
  REQUIRE(campaign.runs.size() == 3);
  for (int k = 0; k < 3; ++k) {
    CHECK(campaign.runs[k].segment == k);
    CHECK(campaign.runs[k].current_a == 0.5 * k);
    CHECK(campaign.runs[k].sample_rate_hz == 500.0);  // "Sampling Rate:  500"
  }
  CHECK(campaign.runs[1].displacement_mm.size() == 4);  // rows 6-9
  // One current fewer than the file's acquisitions: both counts are named.
  write_file(dir / "campaign.toml", head + "[[file]]\nfile = \"raw.txt\"\ncurrents_a = [0, 0.5]\n");
  CHECK_THAT(error_of([&] { mrid::load_campaign(dir.path()); }),
             Contains((dir / "raw.txt").string() + ": holds 3 acquisitions") && Contains("lists 2 currents"));
  // No events column: nothing to split the file at.
  write_file(dir / "campaign.toml", "[columns]\ndisplacement = \"CHANNEL0\"\nforce = \"CHANNEL1\"\n"
                                    "[[file]]\nfile = \"raw.txt\"\ncurrents_a = [0]\n");
  CHECK_THAT(error_of([&] { mrid::load_campaign(dir.path()); }), Contains("file[1]") && Contains("events"));
  // A file that states no rate still needs one.
  std::string bare = daq_export(12, {{4, "DAQ Pause"}});
  bare.erase(bare.find("Sampling Rate:"), bare.find("Sample Count") - bare.find("Sampling Rate:"));
  write_file(dir / "raw.txt", bare);
  write_file(dir / "campaign.toml", head + "[[file]]\nfile = \"raw.txt\"\ncurrents_a = [0, 1]\n");
  CHECK_THAT(error_of([&] { mrid::load_campaign(dir.path()); }),
             Contains("raw.txt: no sample rate") && Contains("sample_rate_hz"));
}

// The runs of fixtures/csv as arrays: what its manifest's loader made of them,
// with the time axis the files hold (1 kHz, printed to 1 ms).
static std::vector<mrid::ArrayRun> csv_fixture_arrays(const mrid::Campaign& loaded) {
  std::vector<mrid::ArrayRun> runs;
  for (const mrid::RunTrace& r : loaded.runs) {
    mrid::ArrayRun a;
    a.name = r.file.filename().string();
    a.time_s = Eigen::VectorXd::LinSpaced(r.displacement_mm.size(), 0.0, 0.001 * static_cast<double>(r.displacement_mm.size() - 1));
    a.displacement_mm = r.displacement_mm;
    a.force_n = r.force_n;
    a.current_a = r.current_a;
    runs.push_back(std::move(a));
  }
  return runs;
}

TEST_CASE("runs given as arrays become the campaign a loader makes of the same runs", "[io][campaign]") {
  const mrid::Campaign loaded = mrid::load_campaign(fs::path(MRID_SOURCE_DIR) / "fixtures" / "csv");
  std::vector<mrid::ArrayRun> arrays = csv_fixture_arrays(loaded);
  std::reverse(arrays.begin(), arrays.end());  // given in descending current: ordered as loaded
  const mrid::Campaign c = mrid::array_campaign("arrays", arrays, 4.0, 4.0);
  REQUIRE(c.runs.size() == loaded.runs.size());
  CHECK(c.name == "arrays");
  CHECK(c.stroke_frequency_hz == 4.0);
  for (std::size_t k = 0; k < c.runs.size(); ++k) {
    CHECK(c.runs[k].current_a == loaded.runs[k].current_a);
    CHECK(c.runs[k].file == loaded.runs[k].file.filename());
    CHECK(c.runs[k].number == static_cast<int>(c.runs.size() - k));  // their place as given
    CHECK(c.runs[k].displacement_mm == loaded.runs[k].displacement_mm);
    // Both rates from uniform 1 ms steps (mean step of the axis): the same to rounding.
    CHECK(c.runs[k].sample_rate_hz == Approx(loaded.runs[k].sample_rate_hz).epsilon(1e-12));
  }
}

TEST_CASE("bad array runs are errors naming the run", "[io][campaign]") {
  const mrid::Campaign loaded = mrid::load_campaign(fs::path(MRID_SOURCE_DIR) / "fixtures" / "csv");
  const auto error = [&](const std::function<void(std::vector<mrid::ArrayRun>&)>& spoil) {
    std::vector<mrid::ArrayRun> runs = csv_fixture_arrays(loaded);
    spoil(runs);
    return error_of([&] { mrid::array_campaign("arrays", runs); });
  };
  CHECK_THAT(error([](auto& r) { r[1].force_n[7] = std::numeric_limits<double>::infinity(); }),
             Contains("run_100mA.csv: F (force): sample 7 (0-based) is inf"));
  CHECK_THAT(error([](auto& r) { r[2].force_n.conservativeResize(100); }),
             Contains("run_200mA.csv: x (displacement) has 2500 samples but F (force) has 100"));
  CHECK_THAT(error([](auto& r) { r[0].time_s[50] += 0.0004; }),
             Contains("run_0mA.csv: t (time) sample 50 (0-based): time step"));
  CHECK_THAT(error([](auto& r) { r[3].sample_rate_hz = 1000.0; }),
             Contains("arrays: run 4 ('run_300mA.csv'): give the sample times or the sample rate, not both"));
  CHECK_THAT(error([](auto& r) { r[3].time_s.resize(0); r[3].sample_rate_hz = -5.0; }),
             Contains("arrays: run 4 ('run_300mA.csv'): sample rate -5 Hz; expected above 0"));
  CHECK_THAT(error([](auto& r) { r[4].current_a = 12.0; }),
             Contains("arrays: run 5 ('run_400mA.csv'): current 12 A; a coil current is finite, >= 0 and at most 10 A"));
  CHECK_THAT(error_of([] { mrid::array_campaign("arrays", {}); }), Contains("arrays: the campaign has no runs"));
}
