// Issue 6: every bad input to `mrid fit` ends with a clear message (the file
// or manifest key, and what is wrong), exit code 2, within seconds — and
// nothing is written: the -o folder keeps exactly what it held before.
//
// Each case copies a shipped fixture campaign into a temporary folder and
// corrupts one run, so the rest of the campaign is valid and the failure can
// only come from the corruption.
#include <catch2/catch.hpp>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <regex>

#include "cli_support.h"
#include "io/mat.h"

using namespace mrid;
using namespace mrid::testing;
namespace fs = std::filesystem;

namespace {

constexpr const char* kPreviousFit = "{\"previous\": \"good fit.json\"}\n";

// A copy of fixtures/<name> in a fresh temporary folder.
struct CampaignCopy {
  TempDir dir;
  fs::path root() const { return dir / "campaign"; }
  fs::path operator/(const std::string& file) const { return root() / file; }
  explicit CampaignCopy(const std::string& fixture) {
    fs::copy(source_path("fixtures/" + fixture), root(), fs::copy_options::recursive);
  }
};

// The bench folder with 0A4Hz.mat replaced by `vars`. The lowest current is
// replaced because runs are loaded and conditioned in ascending current, so the
// failure comes first rather than after eleven good runs.
struct BenchWithBadRun : CampaignCopy {
  BenchWithBadRun() : CampaignCopy("bench") {}
  fs::path bad_file() const { return *this / "0A4Hz.mat"; }
  Eigen::VectorXd channel(const char* name) const { return read_mat_vector(bad_file(), name); }
  void replace(const std::vector<MatVariable>& vars) const { write_mat(bad_file(), vars); }
};

// Runs `mrid fit INPUT -o OUT` with OUT already holding a previous good
// fit.json, and checks the whole contract: exit 2, "mrid: error:" naming every
// piece of `expected`, OUT exactly as before, and a prompt answer.
void require_rejected(const fs::path& input, const std::vector<std::string>& expected) {
  TempDir out;
  write_file(out / "fit.json", kPreviousFit);
  const auto start = std::chrono::steady_clock::now();
  const auto r = run_mrid("fit " + quoted(input) + " -o " + quoted(out.path()) + " -q");
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  INFO("stderr: " << r.err);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::StartsWith("mrid: error: "));
  for (const std::string& piece : expected) CHECK_THAT(r.err, Catch::Contains(piece));
  CHECK(files_below(out.path()) == std::vector<std::string>{"fit.json"});
  CHECK(read_file(out / "fit.json") == kPreviousFit);
  // Bad input is found while loading and conditioning, before any fitting;
  // 15 s leaves room for a sanitizer build on a loaded machine (a Release run
  // takes well under a second), while a fit of the campaign takes longer.
  CHECK(seconds < 15.0);
}

std::string replaced_line(const std::string& text, long line_number, const std::string& line) {
  std::istringstream in(text);
  std::string out, current;
  for (long n = 1; std::getline(in, current); ++n) out += (n == line_number ? line : current) + "\n";
  return out;
}

std::string line_of(const std::string& text, long line_number) {
  std::istringstream in(text);
  std::string current;
  for (long n = 1; std::getline(in, current); ++n)
    if (n == line_number) return current;
  return {};
}

// Applies `edit` to every line of a CSV (the header is line 1).
void edit_csv(const fs::path& file, const std::function<std::string(long, const std::string&)>& edit) {
  std::istringstream in(read_file(file));
  std::string out, line;
  for (long n = 1; std::getline(in, line); ++n) out += edit(n, line) + "\n";
  write_file(file, out);
}

void replace_in_file(const fs::path& file, const std::string& from, const std::string& to) {
  std::string text = read_file(file);
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  text.replace(at, from.size(), to);
  write_file(file, text);
}

}  // namespace

// ---------------------------------------------------------------- .mat files

TEST_CASE("an empty .mat file is rejected, naming the file") {
  BenchWithBadRun bench;
  write_file(bench.bad_file(), "");
  require_rejected(bench.root(), {"0A4Hz.mat", "empty"});
}

TEST_CASE("a truncated .mat file is rejected, naming the file") {
  BenchWithBadRun bench;
  const std::string bytes = read_file(bench.bad_file());
  SECTION("cut inside the data") {
    write_file(bench.bad_file(), bytes.substr(0, bytes.size() / 2));
    require_rejected(bench.root(), {"0A4Hz.mat", "truncated"});
  }
  SECTION("cut inside the 128-byte header") {
    write_file(bench.bad_file(), bytes.substr(0, 60));
    require_rejected(bench.root(), {"0A4Hz.mat", "not a MAT file"});
  }
}

TEST_CASE("a text file named .mat is rejected as not a MAT file") {
  BenchWithBadRun bench;
  write_file(bench.bad_file(), "time,C1V,C2V\n0,0.1,0.2\n0.00125,0.2,0.3\n");
  require_rejected(bench.root(), {"0A4Hz.mat", "not a MAT file"});
}

TEST_CASE("a .mat file whose dimensions tag claims gigabytes is rejected without allocating them") {
  // Found by fuzz/fuzz_mat: matio allocated whatever the dimensions
  // sub-element claimed (here 0x70000008 bytes, 1.9 GB) before reading it.
  BenchWithBadRun bench;
  std::string bytes = read_file(bench.bad_file());
  // v5 layout: 128-byte header, the matrix tag (8), the array-flags element
  // (8 + 8), then the dimensions tag: type miINT32 (5) and its byte count.
  constexpr size_t kDimsTag = 128 + 8 + 16;
  REQUIRE(bytes.size() > kDimsTag + 8);
  REQUIRE(bytes[kDimsTag] == 5);
  const char huge[4] = {0x08, 0x00, 0x00, 0x70};  // little-endian 0x70000008
  bytes.replace(kDimsTag + 4, 4, huge, 4);
  write_file(bench.bad_file(), bytes);
  require_rejected(bench.root(), {"0A4Hz.mat", "corrupt MAT file", "variable #1"});
}

TEST_CASE("a .mat file that crashes the MAT library is rejected, naming the file") {
  // tests/data/io/hdf5_segv.mat makes libhdf5 1.10.8 segfault (found by
  // fuzz/fuzz_mat). It replaces a run in the middle of the campaign, so the
  // message must come from pinning the crash on it, not from being first.
  BenchWithBadRun bench;
  const fs::path middle = bench / "0.5A4Hz.mat";
  fs::copy_file(source_path("tests/data/io/hdf5_segv.mat"), middle, fs::copy_options::overwrite_existing);
  require_rejected(bench.root(), {"0.5A4Hz.mat", "corrupt MAT file"});
}

TEST_CASE("a .mat file without C1V or C2V names the missing variable and lists the present ones") {
  BenchWithBadRun bench;
  const Eigen::VectorXd x = bench.channel("C1V"), f = bench.channel("C2V");
  SECTION("C1V missing") {
    bench.replace({{"lvdt", x}, {"C2V", f}});
    require_rejected(bench.root(), {"0A4Hz.mat", "'C1V'", "lvdt, C2V"});
  }
  SECTION("C2V missing") {
    bench.replace({{"C1V", x}, {"loadcell", f}});
    require_rejected(bench.root(), {"0A4Hz.mat", "'C2V'", "C1V, loadcell"});
  }
}

TEST_CASE("channels of different lengths are rejected with both lengths") {
  BenchWithBadRun bench;
  const Eigen::VectorXd x = bench.channel("C1V"), f = bench.channel("C2V");
  REQUIRE(x.size() > 1000);
  bench.replace({{"C1V", x}, {"C2V", f.head(x.size() - 100)}});
  require_rejected(bench.root(),
                   {"0A4Hz.mat", std::to_string(x.size()), std::to_string(x.size() - 100)});
}

TEST_CASE("NaN and infinite samples are rejected, naming the channel and the sample") {
  BenchWithBadRun bench;
  Eigen::VectorXd x = bench.channel("C1V"), f = bench.channel("C2V");
  SECTION("NaN displacement") {
    x[123] = std::numeric_limits<double>::quiet_NaN();
    bench.replace({{"C1V", x}, {"C2V", f}});
    require_rejected(bench.root(), {"0A4Hz.mat", "C1V", "sample 123", "nan"});
  }
  SECTION("infinite force") {
    f[456] = -std::numeric_limits<double>::infinity();
    bench.replace({{"C1V", x}, {"C2V", f}});
    require_rejected(bench.root(), {"0A4Hz.mat", "C2V", "sample 456", "inf"});
  }
}

TEST_CASE("a run without excitation (constant displacement) is rejected") {
  BenchWithBadRun bench;
  const Eigen::VectorXd f = bench.channel("C2V");
  bench.replace({{"C1V", Eigen::VectorXd::Constant(f.size(), 0.25)}, {"C2V", f}});
  require_rejected(bench.root(), {"0A4Hz.mat", "no excitation"});
}

// ---------------------------------------------------------------- an actuator at rest

namespace {

// A displacement channel with the actuator at rest: 1.5 V and about one count
// of a 16-bit ±10 V ADC's noise, as fixtures/real's LVDT reads between strokes.
Eigen::VectorXd at_rest_volts(Eigen::Index n) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.6);
  const double count = 20.0 / 65536.0;
  Eigen::VectorXd v(n);
  for (Eigen::Index k = 0; k < n; ++k) v[k] = count * std::round(1.5 / count + noise(rng));
  return v;
}

std::string volts_text(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9f", v);
  return text;
}

}  // namespace

// Its noise passes the peak-to-peak test above; without the noise test it
// was fitted as a record without a stroke (R² ≈ 0) and entered the joint model.
TEST_CASE("a bench run with the actuator at rest (only ADC noise) is rejected") {
  BenchWithBadRun bench;
  const Eigen::VectorXd f = bench.channel("C2V");
  bench.replace({{"C1V", at_rest_volts(f.size())}, {"C2V", f}});
  require_rejected(bench.root(), {"0A4Hz.mat", "no excitation", "sensor noise", "the actuator did not move"});
}

TEST_CASE("a manifest's CSV run with the actuator at rest is rejected") {
  CampaignCopy campaign("csv");
  const Eigen::VectorXd x = at_rest_volts(2500);
  edit_csv(campaign / "run_300mA.csv", [&](long n, const std::string& line) {
    if (n == 1) return line;  // time_s,lvdt_V,loadcell_V
    return line.substr(0, line.find(',') + 1) + volts_text(x[n - 2]) + line.substr(line.rfind(','));
  });
  require_rejected(campaign / "campaign.toml", {"run_300mA.csv", "no excitation", "did not move"});
}

TEST_CASE("a manifest's .mat run with the actuator at rest is rejected") {
  BenchWithBadRun bench;
  const Eigen::VectorXd f = bench.channel("C2V");
  bench.replace({{"C1V", at_rest_volts(f.size())}, {"C2V", f}});
  write_file(bench / "campaign.toml",
             "sample_rate_hz = 800\n[calibration]\ndisplacement_mm_per_volt = 1.0\nforce_n_per_volt = 1000.0\n"
             "[[run]]\nfile = \"0.1A4Hz.mat\"\ncurrent_a = 0.1\n[[run]]\nfile = \"0A4Hz.mat\"\ncurrent_a = 0.0\n");
  require_rejected(bench / "campaign.toml", {"0A4Hz.mat", "no excitation"});
}

TEST_CASE("a DAQ acquisition with the actuator at rest is rejected naming the file and the segment") {
  TempDir dir;
  // Two 2 s acquisitions at 1 kHz: a 4 Hz, 4 mm stroke, then the actuator at rest.
  const Eigen::VectorXd rest = at_rest_volts(2000);
  std::string text = "Header Size:  7\nVersion:  2\nSampling Interval:  0.001\nSampling Rate:  1000\n"
                     "Sample Count:  4000\nDevice Serial Number:  0\n"
                     "Sample Number, Date/Time, CHANNEL0, CHANNEL1, Events\n";
  for (int k = 0; k < 4000; ++k) {
    const double t = (k % 2000) / 1000.0;
    const double x = k < 2000 ? 1.5 + 0.4 * std::sin(2 * M_PI * 4.0 * t) : rest[k - 2000];
    const double force = k < 2000 ? 0.3 * std::cos(2 * M_PI * 4.0 * t) : rest[k - 2000] - 1.49;  // its noise too
    const char* event = k == 0 ? ", DAQ Start" : k == 1999 || k == 3999 ? ", DAQ Pause" : k == 2000 ? ", DAQ Resume" : "";
    text += std::to_string(k + 1) + ",   05/13/2022 05:00:29.714 PM, " + volts_text(x) + ", " + volts_text(force) +
            event + "\n";
  }
  write_file(dir / "raw.txt", text);
  write_file(dir / "campaign.toml",
             "sample_rate_hz = 1000\n[calibration]\ndisplacement_mm_per_volt = 10.0\nforce_n_per_volt = 980.665\n"
             "[columns]\ndisplacement = \"CHANNEL0\"\nforce = \"CHANNEL1\"\nevents = \"Events\"\n"
             "[[run]]\nfile = \"raw.txt\"\nsegment = 0\ncurrent_a = 0.0\n"
             "[[run]]\nfile = \"raw.txt\"\nsegment = 1\ncurrent_a = 0.5\n");
  require_rejected(dir / "campaign.toml", {"raw.txt (segment 1)", "no excitation", "did not move"});
}

TEST_CASE("a run shorter than one stroke cycle is rejected") {
  BenchWithBadRun bench;
  // 150 samples at 800 Hz = 0.19 s, less than the 0.25 s period of the 4 Hz stroke.
  const Eigen::VectorXd x = bench.channel("C1V").head(150), f = bench.channel("C2V").head(150);
  bench.replace({{"C1V", x}, {"C2V", f}});
  require_rejected(bench.root(), {"0A4Hz.mat", "fewer samples than one stroke cycle"});
}

TEST_CASE("a force channel clipped at the load cell's rail is refused") {
  BenchWithBadRun bench;
  const Eigen::VectorXd x = bench.channel("C1V");
  Eigen::VectorXd f = bench.channel("C2V");
  // A load cell saturating at 80 % of the recorded peak: the tops of the force
  // loop become flat runs of many identical samples at the rail.
  const double rail = 0.8 * f.maxCoeff();
  f = f.cwiseMin(rail);
  bench.replace({{"C1V", x}, {"C2V", f}});
  require_rejected(bench.root(), {"0A4Hz.mat", "clipped", "saturated"});
}

// ---------------------------------------------------------------- CSV runs

TEST_CASE("a non-numeric CSV cell is reported with its line and column") {
  CampaignCopy campaign("csv");
  const fs::path run = campaign / "run_300mA.csv";
  edit_csv(run, [](long n, const std::string& line) {
    if (n != 50) return line;
    const auto comma = line.find(',');
    return line.substr(0, comma) + ",0.12x" + line.substr(line.find(',', comma + 1));
  });
  require_rejected(campaign / "campaign.toml",
                   {"run_300mA.csv:50:", "non-numeric cell '0.12x'", "lvdt_V"});
}

TEST_CASE("a CSV missing a column the manifest names lists the columns it has") {
  CampaignCopy campaign("csv");
  const fs::path run = campaign / "run_300mA.csv";
  edit_csv(run, [](long, const std::string& line) { return line.substr(0, line.rfind(',')); });
  // …and the run of the manifest that asked for it (its 4th [[run]], line 30).
  require_rejected(campaign / "campaign.toml",
                   {"run_300mA.csv", "'loadcell_V'", "lvdt_V", "; read for ", "campaign.toml:30 (run[4])"});
}

TEST_CASE("a ragged CSV row is reported with its line") {
  CampaignCopy campaign("csv");
  const fs::path run = campaign / "run_300mA.csv";
  edit_csv(run, [](long n, const std::string& line) {
    return n == 77 ? line.substr(0, line.rfind(',')) : line;
  });
  require_rejected(campaign / "campaign.toml", {"run_300mA.csv:77:", "2 cells, header has 3"});
}

// ---------------------------------------------------------------- campaign.toml

TEST_CASE("a manifest naming a missing run file names the key and the file") {
  CampaignCopy campaign("csv");
  replace_in_file(campaign / "campaign.toml", "\"run_300mA.csv\"", "\"run_301mA.csv\"");
  require_rejected(campaign / "campaign.toml",
                   {"campaign.toml", "run[4].file", "run_301mA.csv", "does not exist"});
}

// Duplicate currents are allowed (one damper at several strokes); one file
// listed twice would be fitted twice.
TEST_CASE("a manifest listing one run file twice names both runs") {
  CampaignCopy campaign("csv");
  replace_in_file(campaign / "campaign.toml", "\"run_300mA.csv\"", "\"run_200mA.csv\"");
  require_rejected(campaign / "campaign.toml",
                   {"campaign.toml", "run[4].file", "run_200mA.csv is also run[3]"});
}

// The same current at the same stroke twice is a slip in the manifest: the
// error names both runs (the check runs once the strokes are measured).
TEST_CASE("a repeated current at the same stroke names both run files") {
  CampaignCopy campaign("csv");
  replace_in_file(campaign / "campaign.toml", "file = \"run_300mA.csv\"\ncurrent_a = 0.3",
                  "file = \"run_300mA.csv\"\ncurrent_a = 0.2");
  require_rejected(campaign / "campaign.toml",
                   {"run_200mA.csv and", "run_300mA.csv are both 0.2", "at the same stroke",
                    "only at different strokes"});
}

TEST_CASE("a manifest with a zero or negative sample rate names the key") {
  CampaignCopy campaign("csv");
  const std::string rate = GENERATE(as<std::string>{}, "0.0", "-1000.0");
  replace_in_file(campaign / "campaign.toml", "sample_rate_hz = 1000.0",
                  "sample_rate_hz = " + rate);
  require_rejected(campaign / "campaign.toml", {"campaign.toml:3", "'sample_rate_hz'", "must be > 0"});
}

TEST_CASE("a TOML syntax error is reported with its line") {
  CampaignCopy campaign("csv");
  const fs::path manifest = campaign / "campaign.toml";
  const std::string text = read_file(manifest);
  REQUIRE(line_of(text, 7) == "force_n_per_volt = 500.0");
  write_file(manifest, replaced_line(text, 7, "force_n_per_volt = = 500.0"));
  require_rejected(manifest, {"campaign.toml:7"});
}

// A key mrid does not know is refused by default (a misspelt key would keep
// a default and fit the wrong thing with exit 0); --lenient reads such a
// manifest (notes of the lab's own) with a warning for each key.
TEST_CASE("unknown manifest keys are errors, and --lenient fits with a warning") {
  CampaignCopy campaign("csv");
  const fs::path manifest = campaign / "campaign.toml";
  replace_in_file(manifest, "[calibration]\n", "operator = \"J. Doe\"\n\n[calibration]\n");
  replace_in_file(manifest, "amplitude_mm = 4.0\n", "amplitude_mm = 4.0\nphase_deg = 90\n");
  TempDir out;
  const std::string command = "fit " + quoted(manifest) + " -o " + quoted(out.path()) + " -q --no-report";
  const auto strict = run_mrid(command);
  INFO("stderr: " << strict.err);
  CHECK(strict.exit_code == 2);
  CHECK_THAT(strict.err, Catch::StartsWith("mrid: error: ") && Catch::Contains("campaign.toml:") &&
                             Catch::Contains("unknown key 'operator'") && Catch::Contains("--lenient"));
  CHECK_FALSE(fs::exists(out / "fit.json"));
  const auto r = run_mrid(command + " --lenient");
  INFO("stderr: " << r.err);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.err, Catch::Contains("mrid: warning: ") && Catch::Contains("campaign.toml") &&
                        Catch::Contains("'operator'") && Catch::Contains("'stroke.phase_deg'"));
  CHECK(fs::is_regular_file(out / "fit.json"));
}

// ---------------------------------------------------------------- flags

// Usage errors (CLI11's) and flags that contradict each other are bad input
// like a corrupt file: exit 2, "mrid: error:", nothing fitted or written.
TEST_CASE("usage errors and contradictory flags exit 2 before any fit, keeping the previous fit.json") {
  const std::string bench = quoted(source_path("fixtures/bench"));
  for (const std::string flags :
       {"--cycles 0", "--cycles abc", "--multistart 0", "--max-iterations 0", "--skip-cycles -1",
        "--cutoff-hz 0", "--lower k0=5 --upper k0=1", "--start k0=9 --upper k0=1", "--no-such-flag"}) {
    TempDir out;
    write_file(out / "fit.json", kPreviousFit);
    const auto r = run_mrid("fit " + bench + " -o " + quoted(out.path()) + " -q " + flags);
    INFO(flags << "\nstderr: " << r.err);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.err, Catch::StartsWith("mrid: error: "));
    CHECK(read_file(out / "fit.json") == kPreviousFit);
  }
  const auto bounds = run_mrid("fit " + bench + " -o unused --lower k0=5 --upper k0=1");
  CHECK_THAT(bounds.err, Catch::Contains("lower bound of k0 (5, from --lower") &&
                            Catch::Contains("upper bound (1, from --upper"));
  const auto no_out = run_mrid("fit " + bench);
  CHECK(no_out.exit_code == 2);
  CHECK_THAT(no_out.err, Catch::StartsWith("mrid: error: ") && Catch::Contains("--out"));
  CHECK(run_mrid("--version").exit_code == 0);
  CHECK(run_mrid("fit --help").exit_code == 0);
}

// An output folder that cannot be made is found before the fit, not after it.
TEST_CASE("an output folder that is a file is refused before any fit, by fit and batch") {
  TempDir work;
  write_file(work / "a-file", "x");
  const std::string bench = quoted(source_path("fixtures/bench"));
  for (const std::string command :
       {"fit " + bench + " -o " + quoted(work / "a-file"), "fit " + bench + " -o " + quoted(work / "a-file" / "sub"),
        "batch " + bench + " -o " + quoted(work / "a-file")}) {
    const auto start = std::chrono::steady_clock::now();
    const auto r = run_mrid(command);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    INFO(command << "\nstderr: " << r.err);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.err, Catch::StartsWith("mrid: error: ") && Catch::Contains("a-file") &&
                          Catch::Contains("is a file"));
    CHECK(seconds < 5.0);  // refused at once: no campaign was fitted (a fit takes longer under ASan)
  }
  CHECK(files_below(work.path()) == std::vector<std::string>{"a-file"});
}

// A near miss of a key mrid knows is most likely a typo whose intended key
// would change the fit (the run's segment, a calibration factor): the error
// names the key it was meant to be, and nothing is fitted.
TEST_CASE("a misspelt manifest key is an error naming the key it was meant to be") {
  for (const auto& [from, to, expected] : std::vector<std::array<std::string, 3>>{
           {"[calibration]\n", "[calibraton]\n", "unknown key 'calibraton' — did you mean 'calibration'?"},
           {"force_n_per_volt", "force_n_per_v",
            "'calibration.force_n_per_v' — did you mean 'calibration.force_n_per_volt'?"},
           {"current_a = 0.5\n", "current_a = 0.5\nsegmnet = 1\n", "did you mean 'run[6].segment'?"},
           {"name = ", "date = \"2026-12-17\"\nname = ", "unknown key 'date' (see"}}) {
    CampaignCopy campaign("csv");
    replace_in_file(campaign / "campaign.toml", from, to);
    TempDir out;
    const auto r = run_mrid("fit " + quoted(campaign / "campaign.toml") + " -o " + quoted(out.path()) +
                            " -q --no-report --max-iterations 1 --allow-unconverged");
    INFO(to << "\nstderr: " << r.err);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.err, Catch::StartsWith("mrid: error: ") && Catch::Contains("campaign.toml:") &&
                          Catch::Contains(expected));
    CHECK_FALSE(fs::exists(out / "fit.json"));
  }
}

// Degree names are the chosen family's parameters, checked when the family is known.
TEST_CASE("a misspelt family parameter in [model.degrees] or [fit.start] is an error naming it") {
  for (const auto& [section, key] : std::vector<std::array<std::string, 2>>{
           {"[model.degrees]", "c_0 = 1"}, {"[fit.start]", "alpah = 10.0"}}) {
    CampaignCopy campaign("csv");
    replace_in_file(campaign / "campaign.toml", "[calibration]\n",
                    "[model]\nfamily = \"boucwen-tanh\"\n" + section + "\n" + key + "\n\n[calibration]\n");
    TempDir out;
    const auto r = run_mrid("fit " + quoted(campaign / "campaign.toml") + " -o " + quoted(out.path()) +
                            " -q --no-report --max-iterations 1 --allow-unconverged");
    INFO(key << "\nstderr: " << r.err);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.err, Catch::StartsWith("mrid: error: ") && Catch::Contains(key.substr(0, key.find(' '))));
    CHECK_FALSE(fs::exists(out / "fit.json"));
  }
}

// ---------------------------------------------------------------- mrid tables

TEST_CASE("mrid tables with a current range beyond the fitted runs refuses or warns") {
  TempDir work;
  const auto fit = run_mrid("fit " + quoted(source_path("fixtures/csv/campaign.toml")) + " -o " +
                            quoted(work / "fit") + " -q --no-report");
  REQUIRE(fit.exit_code == 0);
  // The fixture's runs span 0 … 1.1 A; a 2 A table row can only be extrapolated.
  const auto r = run_mrid("tables " + quoted(work / "fit" / "fit.json") + " -o " +
                          quoted(work / "tables") + " --i-max 2.0");
  INFO("stderr: " << r.err);
  // Issue 6 allows either policy, but never silence: a refusal names the
  // range and writes nothing; an accepted table says on stderr which range is
  // extrapolated.
  if (r.exit_code != 0) {
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.err, Catch::Contains("current") && Catch::Contains("1.1"));
    CHECK(files_below(work / "tables").empty());
  } else {
    CHECK_THAT(r.err, Catch::Contains("mrid: warning: ") && Catch::Contains("current") &&
                          Catch::Contains("2 A") && Catch::Contains("1.1 A"));
  }
}

// ---------------------------------------------------------------- fit.json as tables, validate, compare and report read it

namespace {

// tests/data's fit.json of the bench campaign (the joint model), edited and
// written to `file`; `raw` replaces the text "RAW" in the dump, for numbers
// JSON libraries do not write (1e999).
void write_edited_fit_json(const fs::path& file, const std::function<void(nlohmann::json&)>& edit,
                           const std::string& raw = "") {
  nlohmann::json j = nlohmann::json::parse(read_file(source_path("tests/data/golden_tables/joint/fit.json")));
  edit(j);
  std::string text = j.dump(2);
  if (!raw.empty()) {
    const auto at = text.find("\"RAW\"");
    REQUIRE(at != std::string::npos);
    text.replace(at, 5, raw);
  }
  write_file(file, text);
}

std::string this_version() {
  const auto r = run_mrid("--version");
  REQUIRE(r.out.rfind("mrid ", 0) == 0);
  std::string v = r.out.substr(5);
  while (!v.empty() && std::isspace(static_cast<unsigned char>(v.back()))) v.pop_back();
  return v;
}

}  // namespace

TEST_CASE("a fit.json holding null, a string or an infinite number is refused naming the file and the key") {
  struct Case {
    std::function<void(nlohmann::json&)> edit;
    std::string raw, expected;
  };
  const std::vector<Case> cases = {
      {[](nlohmann::json& j) { j["runs"][3]["params"]["alpha"] = nullptr; }, "",
       "runs[3].params.alpha: expected a number, got null"},
      {[](nlohmann::json& j) { j["model"]["gamma"] = nullptr; }, "", "model.gamma: expected a number, got null"},
      {[](nlohmann::json& j) { j["model"]["alpha_poly"][1] = "203.8"; }, "",
       "model.alpha_poly[1]: expected a number, got a string"},
      {[](nlohmann::json& j) { j["runs"][0]["current_a"] = true; }, "", "runs[0].current_a: expected a number, got true"},
      // Beyond the double range: refused while parsing, which cannot say where.
      {[](nlohmann::json& j) { j["conditioning"]["cutoff_hz"] = "RAW"; }, "1e999",
       "not valid JSON ([json.exception.out_of_range.406] number overflow parsing '1e999')"},
      {[](nlohmann::json& j) { j["runs"][2]["stroke"]["amplitude_mm"] = nullptr; }, "",
       "runs[2].stroke.amplitude_mm: expected a number, got null"},
      {[](nlohmann::json& j) { j["runs"][5]["span"]["count"] = 2.5; }, "",
       "runs[5].span.count: expected an integer, got the number 2.5"},
  };
  for (const Case& c : cases) {
    TempDir work;
    const fs::path fit_json = work / "fit.json";
    write_edited_fit_json(fit_json, c.edit, c.raw);
    for (const std::string& command :
         {"tables " + quoted(fit_json) + " -o " + quoted(work / "out"),
          "validate " + quoted(fit_json) + " " + quoted(source_path("fixtures/bench")) + " -o " + quoted(work / "out") +
              " -q",
          "compare " + quoted(fit_json) + " " + quoted(source_path("fixtures/bench/truth.json")),
          "report " + quoted(work / "out") + " --fit-json " + quoted(fit_json) + " -q"}) {
      const auto r = run_mrid(command);
      INFO(command << "\nstderr: " << r.err);
      CHECK(r.exit_code == 2);
      CHECK_THAT(r.err, Catch::StartsWith("mrid: error: " + fit_json.string() + ": " + c.expected));
      CHECK(files_below(work / "out").empty());
    }
  }
}

TEST_CASE("a truth.json holding null is refused naming the file and the key") {
  TempDir work;
  nlohmann::json truth = nlohmann::json::parse(read_file(source_path("fixtures/bench/truth.json")));
  truth["runs"][2]["alpha"] = nullptr;
  write_file(work / "truth.json", truth.dump());
  const auto r = run_mrid("compare " + quoted(source_path("tests/data/golden_tables/joint/fit.json")) + " " +
                          quoted(work / "truth.json"));
  INFO("stderr: " << r.err);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::StartsWith("mrid: error: " + (work / "truth.json").string() +
                                      ": runs[2].alpha: expected a number, got null"));
}

TEST_CASE("a fit.json written by a newer mrid is read with a warning naming the file and both versions") {
  const std::string version = this_version();
  TempDir work;
  const fs::path fit_json = work / "fit.json";
  for (const std::string& written : {std::string("99.0.0"), version}) {
    write_edited_fit_json(fit_json, [&](nlohmann::json& j) { j["tool"]["version"] = written; });
    const std::string warning = "mrid: warning: " + fit_json.string() + " was written by mrid " + written +
                                ", newer than this mrid " + version;
    for (const std::string& command :
         {"tables " + quoted(fit_json) + " -o " + quoted(work / "tables"),
          "compare " + quoted(fit_json) + " " + quoted(source_path("fixtures/bench/truth.json")),
          "validate " + quoted(fit_json) + " " + quoted(source_path("fixtures/bench")) + " -o " +
              quoted(work / "validation") + " -q",
          "report " + quoted(work.path()) + " --campaign " + quoted(source_path("fixtures/bench")) + " -q"}) {
      const auto r = run_mrid(command);
      INFO(command << "\nstderr: " << r.err);
      CHECK(r.exit_code == 0);
      if (written == version)
        CHECK_THAT(r.err, !Catch::Contains("newer than this mrid"));
      else
        CHECK_THAT(r.err, Catch::Contains(warning));
    }
  }
}
