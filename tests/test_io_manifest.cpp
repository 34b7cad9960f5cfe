// campaign.toml parsing and validation: every key, defaults, warnings, errors.
#include <catch2/catch.hpp>

#include <array>
#include <sstream>

#include "io/manifest.h"
#include "test_io_support.h"

using Catch::Matchers::Contains;
using mrid::testing::error_of;
using mrid::testing::TempDir;
using mrid::testing::write_file;
namespace fs = std::filesystem;

namespace {

// A folder with campaign.toml = `toml` and empty run files a.csv, b.csv, c.mat.
struct ManifestFolder {
  TempDir dir;
  fs::path manifest = dir / "campaign.toml";
  explicit ManifestFolder(const std::string& toml) {
    for (const char* name : {"a.csv", "b.csv", "c.mat"}) write_file(dir / name, "");
    write_file(manifest, toml);
  }
  mrid::Manifest parse() const { return mrid::parse_manifest(manifest); }
  mrid::Manifest parse_lenient() const { return mrid::parse_manifest(manifest, {.lenient = true}); }
  std::string error() const {
    return error_of([&] { mrid::parse_manifest(manifest); });
  }
};

const std::string kRuns = R"(
[[run]]
file = "a.csv"
current_a = 0.0

[[run]]
file = "b.csv"
current_a = 0.5
)";

}  // namespace

TEST_CASE("every documented key is read", "[io][manifest]") {
  ManifestFolder folder(R"(
name = "rig B damper 7"
sample_rate_hz = 1000

[calibration]
displacement_mm_per_volt = 2.5
force_n_per_volt = -500   # load cell mounted upside down

[columns]
displacement = "disp_mm"
force = "force_kN"
time = "t"

[stroke]
frequency_hz = 2
amplitude_mm = 10.5

[filter]
cutoff_hz = 30.0
zero_phase = false

[span]
first_sample = 100
last_sample = 9000
cycles = 3
skip_cycles = 1.5

[fit]
free_n = true
multistart = 8
max_iterations = 200

[fit.start]
gamma = 2.0
A = 30

[fit.lower]
k0 = 0.0
n = 1.0

[fit.upper]
k0 = 50
n = 3
)" + kRuns);
  const auto m = folder.parse();
  CHECK(m.file == folder.manifest);
  CHECK(m.name == "rig B damper 7");
  CHECK(m.sample_rate_hz == 1000.0);
  CHECK(m.displacement_mm_per_volt == 2.5);
  CHECK(m.force_n_per_volt == -500.0);
  CHECK(m.displacement_column == "disp_mm");
  CHECK(m.force_column == "force_kN");
  CHECK(m.time_column == "t");
  CHECK(m.stroke_frequency_hz == 2.0);
  CHECK(m.stroke_amplitude_mm == 10.5);
  CHECK(m.filter.cutoff_hz == 30.0);
  CHECK(m.filter.zero_phase == false);
  CHECK(m.span.first_sample == 100);
  CHECK(m.span.last_sample == 9000);
  CHECK(m.span.cycles == 3);
  CHECK(m.span.skip_cycles == 1.5);
  CHECK(m.fit.free_n == true);
  CHECK(m.fit.multistart == 8);
  CHECK(m.fit.max_iterations == 200);
  CHECK(m.fit.start == std::map<std::string, double>{{"gamma", 2.0}, {"A", 30.0}});
  CHECK(m.fit.lower == std::map<std::string, double>{{"k0", 0.0}, {"n", 1.0}});
  CHECK(m.fit.upper == std::map<std::string, double>{{"k0", 50.0}, {"n", 3.0}});
  REQUIRE(m.runs.size() == 2);
  CHECK(m.runs[0].file == fs::absolute(folder.dir / "a.csv").lexically_normal());
  CHECK(m.runs[0].current_a == 0.0);
  CHECK(m.runs[1].file == fs::absolute(folder.dir / "b.csv").lexically_normal());
  CHECK(m.runs[1].current_a == 0.5);
  CHECK(m.warnings.empty());
}

TEST_CASE("a minimal manifest gets the bench defaults", "[io][manifest]") {
  ManifestFolder folder("sample_rate_hz = 800\n" + kRuns);
  const auto m = folder.parse();
  CHECK(m.displacement_mm_per_volt == 1.0);
  CHECK(m.force_n_per_volt == 1000.0);
  CHECK(m.displacement_column == "C1V");
  CHECK(m.force_column == "C2V");
  CHECK_FALSE(m.time_column);
  CHECK_FALSE(m.name);
  CHECK_FALSE(m.stroke_frequency_hz);
  CHECK_FALSE(m.filter.cutoff_hz);
  CHECK_FALSE(m.span.cycles);
  CHECK_FALSE(m.fit.multistart);
  CHECK(m.fit.start.empty());
  CHECK(m.warnings.empty());
}

TEST_CASE("a time column can replace sample_rate_hz", "[io][manifest]") {
  ManifestFolder folder("[columns]\ntime = \"t\"\n" + kRuns);
  const auto m = folder.parse();
  CHECK_FALSE(m.sample_rate_hz);
  CHECK(m.time_column == "t");
}

TEST_CASE("run files are resolved against the manifest's folder", "[io][manifest]") {
  TempDir dir;
  fs::create_directories(dir / "rig" / "data");
  write_file(dir / "rig" / "data" / "r0.csv", "");
  write_file(dir / "shared.mat", "");
  write_file(dir / "rig" / "campaign.toml", R"(sample_rate_hz = 800
[[run]]
file = "data/r0.csv"
current_a = 0
[[run]]
file = "../shared.mat"
current_a = 1
)");
  const auto m = mrid::parse_manifest(dir / "rig" / "campaign.toml");
  REQUIRE(m.runs.size() == 2);
  CHECK(m.runs[0].file == fs::absolute(dir / "rig" / "data" / "r0.csv").lexically_normal());
  CHECK(m.runs[1].file == fs::absolute(dir / "shared.mat").lexically_normal());
  CHECK(m.runs[1].file.is_absolute());
}

TEST_CASE("leniently read, unknown keys are warnings naming the key", "[io][manifest]") {
  ManifestFolder folder(R"(sample_rate_hz = 800
samplerate = 900
[filtr]
cutoff_hz = 6
[filter]
cutof_hz = 6
[fit]
multi_start = 4
[[run]]
file = "a.csv"
current_a = 0.0
comment = "warm-up run"
)");
  const auto m = folder.parse_lenient();
  REQUIRE(m.warnings.size() == 5);
  const auto has = [&](const std::string& text) {
    return std::any_of(m.warnings.begin(), m.warnings.end(), [&](const std::string& w) {
      return w.find(folder.manifest.string()) == 0 && w.find(text) != std::string::npos;
    });
  };
  CHECK(has(":2: unknown key 'samplerate' (ignored)"));
  CHECK(has(":3: unknown key 'filtr' (ignored)"));
  CHECK(has(":6: unknown key 'filter.cutof_hz' (ignored)"));
  CHECK(has(":8: unknown key 'fit.multi_start' (ignored)"));
  CHECK(has(":12: unknown key 'run[1].comment' (ignored)"));
  CHECK_FALSE(m.filter.cutoff_hz);
}

TEST_CASE("TOML syntax errors name the line and column", "[io][manifest]") {
  ManifestFolder folder("sample_rate_hz = 800\n[calibration\nforce_n_per_volt = 1000\n");
  const auto message = folder.error();
  CHECK_THAT(message, Contains(folder.manifest.string() + ":2:") && Contains("TOML syntax error"));
}

// toml++ 3.3.0 reaches __builtin_unreachable() asking whether "§" (U+00A7)
// is whitespace; the sanitized build (scripts/test-sanitized) stops here
// without io/tomlpp.h's fix.
TEST_CASE("a non-ASCII character where whitespace may stand is parsed, not undefined behaviour",
          "[io][manifest]") {
  ManifestFolder folder("sample_rate_hz = 800\nname = \"\"\"\\\n\u00a7 shaker\"\"\"\n" + kRuns);
  CHECK(folder.parse().name == "\u00a7 shaker");
  ManifestFolder header("sample_rate_hz = 800\n[[ru\u0262]]\n" + kRuns);
  CHECK_THAT(header.error(), Contains(header.manifest.string() + ":2:") && Contains("TOML syntax error"));
}

TEST_CASE("invalid values are errors naming the file and the key", "[io][manifest]") {
  std::string toml;
  std::vector<std::string> expected;
  SECTION("sample rate zero") {
    toml = "sample_rate_hz = 0\n" + kRuns;
    expected = {":1: key 'sample_rate_hz': must be > 0, got 0"};
  }
  SECTION("sample rate negative") {
    toml = "sample_rate_hz = -800.0\n" + kRuns;
    expected = {"key 'sample_rate_hz': must be > 0"};
  }
  SECTION("sample rate not finite") {
    toml = "sample_rate_hz = nan\n" + kRuns;
    expected = {"key 'sample_rate_hz': must be finite"};
  }
  SECTION("sample rate wrong type") {
    toml = "sample_rate_hz = \"800\"\n" + kRuns;
    expected = {"key 'sample_rate_hz': expected a number, got a string"};
  }
  SECTION("zero calibration") {
    toml = "sample_rate_hz = 800\n[calibration]\nforce_n_per_volt = 0\n" + kRuns;
    expected = {":3: key 'calibration.force_n_per_volt': must not be 0"};
  }
  SECTION("section of the wrong type") {
    toml = "sample_rate_hz = 800\ncalibration = 5\n" + kRuns;
    expected = {"key 'calibration': expected a table ([calibration]), got an integer"};
  }
  SECTION("boolean of the wrong type") {
    toml = "sample_rate_hz = 800\n[filter]\nzero_phase = \"yes\"\n" + kRuns;
    expected = {"key 'filter.zero_phase': expected true or false, got a string"};
  }
  SECTION("cutoff above Nyquist") {
    toml = "sample_rate_hz = 800\n[filter]\ncutoff_hz = 400\n" + kRuns;
    expected = {"key 'filter.cutoff_hz': must be below half the sample rate (400 Hz)"};
  }
  SECTION("integer given as a float") {
    toml = "sample_rate_hz = 800\n[fit]\nmultistart = 4.5\n" + kRuns;
    expected = {"key 'fit.multistart': expected an integer, got a number"};
  }
  SECTION("span out of order") {
    toml = "sample_rate_hz = 800\n[span]\nfirst_sample = 500\nlast_sample = 100\n" + kRuns;
    expected = {"key 'span.last_sample': must be > span.first_sample (500), got 100"};
  }
  SECTION("negative first sample") {
    toml = "sample_rate_hz = 800\n[span]\nfirst_sample = -1\n" + kRuns;
    expected = {"key 'span.first_sample': must be >= 0"};
  }
  SECTION("zero cycles") {
    toml = "sample_rate_hz = 800\n[span]\ncycles = 0\n" + kRuns;
    expected = {"key 'span.cycles'"};
  }
  SECTION("unknown fit parameter") {
    toml = "sample_rate_hz = 800\n[fit.start]\nalfa = 50\n" + kRuns;
    expected = {":3: key 'fit.start.alfa': unknown parameter",
                "gamma, beta, A, c0, k0, alpha, f0, n"};
  }
  SECTION("bounds crossed") {
    toml = "sample_rate_hz = 800\n[fit.lower]\nc0 = 5\n[fit.upper]\nc0 = 1\n" + kRuns;
    expected = {"key 'fit.upper.c0': must be greater than fit.lower.c0 (5), got 1"};
  }
  SECTION("start outside bounds") {
    toml = "sample_rate_hz = 800\n[fit.start]\nk0=9\n[fit.upper]\nk0 = 1\n" + kRuns;
    expected = {"key 'fit.start.k0': start value 9 lies outside its bounds"};
  }
  SECTION("same column twice") {
    toml = "sample_rate_hz = 800\n[columns]\ndisplacement = \"x\"\nforce = \"x\"\n" + kRuns;
    expected = {"key 'columns.force': names the same column as columns.displacement ('x')"};
  }
  SECTION("neither sample rate nor time column") {
    toml = "[[run]]\nfile = \"c.mat\"\ncurrent_a = 0.0\n";  // a CSV export may state its rate
    expected = {"neither 'sample_rate_hz' nor '[columns] time'"};
  }
  SECTION("no runs") {
    toml = "sample_rate_hz = 800\n";
    expected = {"no runs", "[[run]]"};
  }
  SECTION("a single [run] table instead of [[run]] blocks") {
    toml = "sample_rate_hz = 800\n[run]\nfile = \"a.csv\"\ncurrent_a = 0\n";
    expected = {"key 'run': expected [[run]] blocks"};
  }
  SECTION("run without a file") {
    toml = "sample_rate_hz = 800\n[[run]]\ncurrent_a = 0\n";
    expected = {"key 'run[1].file': missing"};
  }
  SECTION("run without a current") {
    toml = "sample_rate_hz = 800\n[[run]]\nfile = \"a.csv\"\n";
    expected = {"key 'run[1].current_a': missing"};
  }
  SECTION("negative current") {
    toml = "sample_rate_hz = 800\n" + kRuns + "[[run]]\nfile = \"c.mat\"\ncurrent_a = -0.1\n";
    expected = {"key 'run[3].current_a': must be >= 0 A, got -0.1"};
  }
  SECTION("a current in mA typed as A") {
    toml = "sample_rate_hz = 800\n" + kRuns + "[[run]]\nfile = \"c.mat\"\ncurrent_a = 500\n";
    expected = {":12: key 'run[3].current_a': must be <= 10 A", "got 500"};
  }
  SECTION("current of the wrong type") {
    toml = "sample_rate_hz = 800\n[[run]]\nfile = \"a.csv\"\ncurrent_a = \"0.1 A\"\n";
    expected = {"key 'run[1].current_a': expected a number, got a string"};
  }
  SECTION("the same file twice") {
    toml = "sample_rate_hz = 800\n" + kRuns + "[[run]]\nfile = \"b.csv\"\ncurrent_a = 1\n";
    expected = {":11: key 'run[3].file': b.csv is also run[2]; list each acquisition once"};
  }
  SECTION("missing run file") {
    toml = "sample_rate_hz = 800\n" + kRuns + "[[run]]\nfile = \"x.csv\"\ncurrent_a = 1\n";
    expected = {":11: key 'run[3].file': file 'x.csv' does not exist"};
  }
  ManifestFolder folder(toml);
  const auto message = folder.error();
  CHECK_THAT(message, Contains(folder.manifest.string()));
  for (const auto& part : expected) CHECK_THAT(message, Contains(part));
}

TEST_CASE("a negative calibration factor is a sign flip, not an error", "[io][manifest]") {
  ManifestFolder folder("sample_rate_hz = 800\n[calibration]\ndisplacement_mm_per_volt = -1\n" + kRuns);
  CHECK(folder.parse().displacement_mm_per_volt == -1.0);
}

TEST_CASE("a missing manifest is reported naming it", "[io][manifest]") {
  TempDir dir;
  const auto file = dir / "campaign.toml";
  CHECK_THAT(error_of([&] { mrid::parse_manifest(file); }),
             Contains(file.string()) && Contains("no such file"));
}

// ---- DAQ exports: [csv], [columns] events, per-run segment, rate, window, columns ----

TEST_CASE("the DAQ keys are read and carried per run", "[io][manifest]") {
  ManifestFolder folder(R"(
sample_rate_hz = 1000
[csv]
header_row = 7
[columns]
displacement = "CHANNEL0"
force = "CHANNEL1"
events = "Events"
[[run]]
file = "a.csv"
segment = 0
current_a = 0.0
window_s = [2, 7.5]
[[run]]
file = "a.csv"
segment = 1
current_a = 0.0
sample_rate_hz = 200
columns = { displacement = "CHANNEL1", force = "CHANNEL0" }
[[run]]
file = "b.csv"
current_a = 0.5
[run.columns]
time = "t"
)");
  const auto m = folder.parse();
  CHECK(m.warnings.empty());
  CHECK(m.csv_header_row == 7);
  CHECK(m.events_column == "Events");
  REQUIRE(m.runs.size() == 3);
  const auto& r0 = m.runs[0];
  CHECK(r0.segment == 0);
  CHECK_FALSE(r0.sample_rate_hz);
  REQUIRE(r0.window_s);
  CHECK(*r0.window_s == std::array<double, 2>{2.0, 7.5});
  CHECK(r0.columns.displacement == "CHANNEL0");
  CHECK(r0.columns.force == "CHANNEL1");
  CHECK(r0.columns.events == "Events");
  CHECK_FALSE(r0.columns.time);
  const auto& r1 = m.runs[1];
  CHECK(r1.segment == 1);
  CHECK(r1.sample_rate_hz == 200.0);
  CHECK_FALSE(r1.window_s);
  CHECK(r1.columns.displacement == "CHANNEL1");
  CHECK(r1.columns.force == "CHANNEL0");
  CHECK(r1.columns.events == "Events");  // inherited from [columns]
  const auto& r2 = m.runs[2];
  CHECK_FALSE(r2.segment);
  CHECK(r2.columns.time == "t");
  CHECK(r2.columns.displacement == "CHANNEL0");
  // The top-level names stay what [columns] says.
  CHECK(m.displacement_column == "CHANNEL0");
  CHECK_FALSE(m.time_column);
}

TEST_CASE("without [columns] a run's columns are the bench defaults", "[io][manifest]") {
  ManifestFolder folder("sample_rate_hz = 800\n" + kRuns);
  const auto m = folder.parse();
  CHECK(m.runs[0].columns.displacement == "C1V");
  CHECK(m.runs[0].columns.force == "C2V");
  CHECK_FALSE(m.runs[0].columns.events);
  CHECK_FALSE(m.csv_header_row);
  CHECK_FALSE(m.runs[0].segment);
}

TEST_CASE("several runs may share a current, one acquisition may not be listed twice",
          "[io][manifest]") {
  ManifestFolder folder(R"(sample_rate_hz = 800
[columns]
events = "ev"
[[run]]
file = "a.csv"
segment = 0
current_a = 0.5
[[run]]
file = "b.csv"
current_a = 0.50
[[run]]
file = "a.csv"
segment = 1
current_a = 0.5
)");
  const auto m = folder.parse();
  REQUIRE(m.runs.size() == 3);
  CHECK(m.runs[1].current_a == 0.5);
  write_file(folder.manifest, R"(sample_rate_hz = 800
[columns]
events = "ev"
[[run]]
file = "a.csv"
segment = 1
current_a = 0
[[run]]
file = "a.csv"
segment = 1
current_a = 1
)");
  CHECK_THAT(folder.error(),
             Contains(folder.manifest.string() + ":10: key 'run[2].segment': a.csv segment 1 is "
                                                 "also run[1]; list each acquisition once"));
}

TEST_CASE("per-run sample rates make the top-level one optional", "[io][manifest]") {
  ManifestFolder folder(R"([[run]]
file = "a.csv"
current_a = 0
sample_rate_hz = 200
[[run]]
file = "b.csv"
current_a = 1
columns = { time = "t" }
)");
  const auto m = folder.parse();
  CHECK_FALSE(m.sample_rate_hz);
  CHECK(m.runs[0].sample_rate_hz == 200.0);
  CHECK(m.runs[1].columns.time == "t");
}

TEST_CASE("invalid DAQ keys are errors naming the file and the key", "[io][manifest]") {
  const std::string events = "sample_rate_hz = 800\n[columns]\nevents = \"ev\"\n";
  const std::string run = "[[run]]\nfile = \"a.csv\"\ncurrent_a = 0\n";
  std::string toml;
  std::vector<std::string> expected;
  SECTION("header_row zero") {
    toml = "sample_rate_hz = 800\n[csv]\nheader_row = 0\n" + run;
    expected = {":3: key 'csv.header_row': must be a file line number >= 1, got 0"};
  }
  SECTION("header_row not an integer") {
    toml = "sample_rate_hz = 800\n[csv]\nheader_row = \"7\"\n" + run;
    expected = {"key 'csv.header_row': expected an integer, got a string"};
  }
  SECTION("segment without an events column") {
    toml = "sample_rate_hz = 800\n" + run + "segment = 2\n";
    expected = {":5: key 'run[1].segment': needs [columns] events"};
  }
  SECTION("negative segment") {
    toml = events + run + "segment = -1\n";
    expected = {"key 'run[1].segment': must be an acquisition number >= 0, got -1"};
  }
  SECTION("segment not an integer") {
    toml = events + run + "segment = 1.5\n";
    expected = {"key 'run[1].segment': expected an integer, got a number"};
  }
  SECTION("run sample rate zero") {
    toml = events + run + "sample_rate_hz = 0\n";
    expected = {"key 'run[1].sample_rate_hz': must be > 0, got 0"};
  }
  SECTION("a run without any sample rate") {
    // A .mat file states no rate (a CSV export's header may: checked when it is read).
    toml = run + "sample_rate_hz = 200\n[[run]]\nfile = \"c.mat\"\ncurrent_a = 1\n";
    expected = {"neither 'sample_rate_hz' nor '[columns] time' is set for run[2] (c.mat)"};
  }
  SECTION("cutoff above a run's Nyquist frequency") {
    toml = "sample_rate_hz = 1000\n[filter]\ncutoff_hz = 150\n" + run + "sample_rate_hz = 200\n";
    expected = {":3: key 'filter.cutoff_hz': must be below half the sample rate of run[1] (100 Hz)"};
  }
  SECTION("window with t0 >= t1") {
    toml = events + run + "window_s = [5, 5]\n";
    expected = {":7: key 'run[1].window_s': t0 must be < t1, got [5, 5]"};
  }
  SECTION("window before the first sample") {
    toml = events + run + "window_s = [-1, 5]\n";
    expected = {"key 'run[1].window_s': t0 and t1 must be finite and >= 0 s, got [-1, 5]"};
  }
  SECTION("window not finite") {
    toml = events + run + "window_s = [0, inf]\n";
    expected = {"key 'run[1].window_s': t0 and t1 must be finite"};
  }
  SECTION("window of three numbers") {
    toml = events + run + "window_s = [0, 1, 2]\n";
    expected = {"key 'run[1].window_s': expected [t0, t1]", "got an array of 3"};
  }
  SECTION("window of the wrong type") {
    toml = events + run + "window_s = 5\n";
    expected = {"key 'run[1].window_s': expected [t0, t1]", "got an integer"};
  }
  SECTION("window holding text") {
    toml = events + run + "window_s = [0, \"10 s\"]\n";
    expected = {"key 'run[1].window_s': expected two numbers of seconds, got a string"};
  }
  SECTION("run columns not a table") {
    toml = events + run + "columns = \"CHANNEL1\"\n";
    expected = {"key 'run[1].columns': expected a table", "got a string"};
  }
  SECTION("run columns naming one column twice") {
    toml = events + run + "columns = { force = \"C1V\" }\n";
    expected = {"key 'run[1].columns.force': names the same column as columns.displacement ('C1V')"};
  }
  SECTION("run columns: events equal to the force") {
    toml = events + run + "columns = { events = \"C2V\" }\n";
    expected = {"key 'run[1].columns.events': names the same column as columns.force ('C2V')"};
  }
  SECTION("events equal to the time column") {
    toml = "sample_rate_hz = 800\n[columns]\ntime = \"t\"\nevents = \"t\"\n" + run;
    expected = {":4: key 'columns.events': names the same column as columns.time ('t')"};
  }
  SECTION("run columns with an empty name") {
    toml = events + run + "columns = { displacement = \"\" }\n";
    expected = {"key 'run[1].columns.displacement': must not be empty"};
  }
  ManifestFolder folder(toml);
  const auto message = folder.error();
  CHECK_THAT(message, Contains(folder.manifest.string()));
  for (const auto& part : expected) CHECK_THAT(message, Contains(part));
}

TEST_CASE("leniently read, unknown keys in [csv] and a run's columns are warnings", "[io][manifest]") {
  ManifestFolder folder(R"(sample_rate_hz = 800
[csv]
header_line = 3
[[run]]
file = "a.csv"
current_a = 0
columns = { forse = "f" }
)");
  const auto m = folder.parse_lenient();
  REQUIRE(m.warnings.size() == 2);
  CHECK_THAT(m.warnings[0], Contains(":3: unknown key 'csv.header_line' (ignored)"));
  CHECK_THAT(m.warnings[1], Contains(":7: unknown key 'run[1].columns.forse' (ignored)"));
}

// The reference's every key, each in a section of its own so that one
// misspelling at a time can be made by editing a single line.
const std::string kEveryKey = R"(name = "damper-42"
sample_rate_hz = 1000.0
[calibration]
displacement_mm_per_volt = 2.0
force_n_per_volt = 500.0
current_a_per_volt = 0.4
[columns]
displacement = "lvdt_V"
force = "loadcell_V"
time = "time_s"
events = "Events"
current = "command_V"
[csv]
header_row = 7
[stroke]
frequency_hz = 4.0
amplitude_mm = 4.0
[filter]
cutoff_hz = 36.0
zero_phase = true
[span]
first_sample = 200
last_sample = 1799
cycles = 6
skip_cycles = 1.0
[fit]
free_n = false
multistart = 1
max_iterations = 200
[fit.start]
c0 = 2.3
[fit.lower]
k0 = 0.0
[fit.upper]
alpha = 1000.0
[model]
family = "boucwen"
current_lag_hz = 30.0
[model.degrees]
c0 = 1
[[run]]
file = "a.csv"
current_a = 0.0
segment = 2
sample_rate_hz = 200.0
window_s = [4.0, 9.0]
columns = { displacement = "CHANNEL1", force = "CHANNEL0" }
)";

// A misspelt key would keep the default it was meant to override: a fit of
// the wrong acquisition, or at the wrong calibration, that exits 0. Each key
// of the reference, misspelt once (its last two letters swapped, or a letter
// dropped where that reads the same), must be refused, naming it.
TEST_CASE("every key of the reference, misspelt once, is an error naming it", "[io][manifest]") {
  REQUIRE_NOTHROW(ManifestFolder(kEveryKey).parse());
  const auto misspelt = [](const std::string& key) {
    std::string typo = key;
    std::swap(typo[typo.size() - 1], typo[typo.size() - 2]);
    return typo == key ? key + "x" : typo;
  };
  std::istringstream lines(kEveryKey);
  std::string current_section;
  int checked = 0;
  for (std::string line; std::getline(lines, line);) {
    if (line.empty()) continue;
    if (line == "[[run]]") {
      current_section = "run";
      continue;
    }
    const bool section = line.front() == '[';
    const std::string key = section ? line.substr(1, line.size() - 2) : line.substr(0, line.find(' '));
    if (section) current_section = key;
    // Degrees are named by the family's parameters, which the fit checks
    // against the family (the CLI test of misspelt keys).
    if (!section && current_section == "model.degrees") continue;
    const bool parameter = !section && current_section.rfind("fit.", 0) == 0;
    std::string text = kEveryKey;
    std::string typo;
    if (section) {
      // [fit.start] -> [fit.sttra]: only the last part of a dotted section is misspelt.
      const auto dot = key.rfind('.');
      typo = dot == std::string::npos ? misspelt(key) : key.substr(0, dot + 1) + misspelt(key.substr(dot + 1));
      text.replace(text.find(line), line.size(), "[" + typo + "]");
    } else {
      typo = misspelt(key);
      text.replace(text.find(line), key.size(), typo);
    }
    ManifestFolder folder(text);
    const std::string message = folder.error();
    INFO(line << " -> " << typo << "\n" << message);
    CHECK_THAT(message, Contains(folder.manifest.string() + ":") &&
                            Contains(typo.substr(typo.rfind('.') + 1) + "'"));
    CHECK_THAT(message, Contains(parameter ? "unknown parameter" : "did you mean"));
    ++checked;
  }
  CHECK(checked == 45);  // every line of kEveryKey but [[run]] and the degree
}
