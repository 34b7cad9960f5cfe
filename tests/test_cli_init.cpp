// `mrid init` end to end: manifests written from the recordings' own headers
// fit as they are, to the same parameters as the hand-written manifests.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include "cli_support.h"

using namespace mrid::testing;
namespace fs = std::filesystem;

namespace {

const char* const kRealFiles[] = {"raw_sine_ME10mm2Hz.txt", "raw_sine_ME25mm0x25Hz.txt", "raw_sine_ME2mm5Hz.txt"};

// The shared exports' facts (fixtures/real/README.md): channels swapped in
// the 200 Hz files, 10 mm/V, 980.665 N/V, five currents per file.
const std::string kRealFlags =
    " --currents 0,0.25,0.5,0.75,1 --displacement CHANNEL0 --force CHANNEL1"
    " --displacement-mm-per-volt 10 --force-n-per-volt 980.665"
    " --file-columns raw_sine_ME25mm0x25Hz.txt=CHANNEL1,CHANNEL0"
    " --file-columns raw_sine_ME2mm5Hz.txt=CHANNEL1,CHANNEL0";

void copy_real_exports(const fs::path& to) {
  for (const char* name : kRealFiles) fs::copy_file(source_path("fixtures/real") / name, to / name);
}

nlohmann::json fit_of(const fs::path& campaign, const fs::path& out) {
  const auto r = run_mrid("fit " + quoted(campaign) + " -o " + quoted(out) + " -q --no-report");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  return nlohmann::json::parse(read_file(out / "fit.json"));
}

// Same runs (file, segment, current) with the same parameters. The two
// manifests describe the same samples at the same settings, so the fits are
// the same computation: equal to rounding (1e-9 relative).
void check_same_fit(const nlohmann::json& a, const nlohmann::json& b) {
  REQUIRE(a["runs"].size() == b["runs"].size());
  for (std::size_t i = 0; i < a["runs"].size(); ++i) {
    const auto& ra = a["runs"][i];
    const auto& rb = b["runs"][i];
    INFO("run " << i << ": " << ra["file"]);
    // Written relative to each manifest: the same file by name.
    CHECK(fs::path(ra["file"].get<std::string>()).filename() == fs::path(rb["file"].get<std::string>()).filename());
    CHECK(ra.value("segment", -1) == rb.value("segment", -1));
    CHECK(ra["current_a"] == rb["current_a"]);
    for (const auto& [name, value] : ra["params"].items())
      CHECK(rb["params"][name].get<double>() == Approx(value.get<double>()).epsilon(1e-9));
  }
  for (const char* poly : {"alpha_poly", "k0_poly"})
    for (std::size_t k = 0; k < a["model"][poly].size(); ++k)
      CHECK(b["model"][poly][k].get<double>() == Approx(a["model"][poly][k].get<double>()).epsilon(1e-9));
}

}  // namespace

TEST_CASE("mrid init on the shared DAQ exports fits as fixtures/real/campaign.toml does") {
  TempDir work;
  copy_real_exports(work.path());
  const auto init = run_mrid("init " + std::string(kRealFiles[0]) + " " + kRealFiles[1] + " " + kRealFiles[2] +
                                 kRealFlags + " -o campaign.toml",
                             work.path());
  INFO(init.err);
  REQUIRE(init.exit_code == 0);
  CHECK(init.err.empty());  // every setting given: nothing to warn of
  CHECK_THAT(init.out, Catch::Contains("raw_sine_ME25mm0x25Hz.txt: 5 acquisitions, 200 Hz (stated)") &&
                           Catch::Contains("wrote campaign.toml (15 runs)"));
  const std::string manifest = read_file(work / "campaign.toml");
  // The rates come from the files' headers, the acquisitions from their events.
  CHECK(manifest.find("sample_rate_hz") == std::string::npos);
  CHECK_THAT(manifest, Catch::Contains("[[file]]") && Catch::Contains("currents_a = [0, 0.25, 0.5, 0.75, 1]") &&
                           Catch::Contains("events = \"Events\""));
  const auto fitted = fit_of(work / "campaign.toml", work / "fit");
  TempDir reference;
  check_same_fit(fit_of(source_path("fixtures/real/campaign.toml"), reference.path()), fitted);
}

TEST_CASE("mrid init takes the currents from bench and CSV file names") {
  TempDir work;
  const auto bench = run_mrid("init " + quoted(source_path("fixtures/bench")) + " -o " + quoted(work / "bench.toml"));
  INFO(bench.err);
  REQUIRE(bench.exit_code == 0);
  CHECK(bench.err.empty());  // the bench's calibration and rate are known
  TempDir a, b;
  check_same_fit(fit_of(source_path("fixtures/bench"), a.path()), fit_of(work / "bench.toml", b.path()));

  const auto csv = run_mrid("init " + quoted(source_path("fixtures/csv")) +
                            " --displacement lvdt_V --force loadcell_V -o " + quoted(work / "csv.toml"));
  INFO(csv.err);
  REQUIRE(csv.exit_code == 0);
  // Not given, the calibration is mrid's default: said, not silently assumed.
  CHECK_THAT(csv.err, Catch::Contains("--displacement-mm-per-volt not given") &&
                          Catch::Contains("--force-n-per-volt not given"));
  const std::string manifest = read_file(work / "csv.toml");
  CHECK_THAT(manifest, Catch::Contains("time = \"time_s\"") && Catch::Contains("run_1100mA.csv\"\ncurrent_a = 1.1\n"));
  CHECK(run_mrid("fit " + quoted(work / "csv.toml") + " -o " + quoted(work / "csv-fit") + " -q --no-report").exit_code == 0);
}

TEST_CASE("mrid init refuses what would not fit, naming the file, and writes nothing") {
  TempDir work;
  copy_real_exports(work.path());
  const std::string files = std::string(kRealFiles[0]) + " " + kRealFiles[1];
  const std::string channels = " --displacement CHANNEL0 --force CHANNEL1";
  const std::string five = " --currents 0,0.25,0.5,0.75,1";
  struct Case {
    std::string flags;
    std::vector<std::string> expected;
  };
  for (const Case& c : std::vector<Case>{
           {" --currents 0,0.5" + channels,
            {"raw_sine_ME10mm2Hz.txt: holds 5 acquisitions but --currents lists 2 currents"}},
           {five, {"raw_sine_ME10mm2Hz.txt", "line 7 names Sample Number, Date/Time, CHANNEL0, CHANNEL1, Events",
                   "--displacement NAME --force NAME"}},
           {five + " --displacement CH0 --force CH1", {"no header line names both 'CH0' and 'CH1'"}},
           {five + channels + " --file-columns other.txt=A,B", {"--file-columns other.txt: no such file"}},
           {" --currents 0,0.25,0.5,0.75,1,2000" + channels, {"'2000' is not a coil current"}},
           {channels, {"raw_sine_ME10mm2Hz.txt: holds 5 acquisitions", "--currents I0,I1"}},
           // Loaded before it is put in place: the rate contradicts the 200 Hz file's header.
           {five + channels + " --sample-rate-hz 1000",
            {"raw_sine_ME25mm0x25Hz.txt:4: the file states 200 Hz", "campaign.toml sets sample_rate_hz = 1000"}}}) {
    const auto r = run_mrid("init " + files + c.flags + " -o campaign.toml", work.path());
    INFO(c.flags << "\nstderr: " << r.err);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.err, Catch::StartsWith("mrid: error: "));
    for (const std::string& part : c.expected) CHECK_THAT(r.err, Catch::Contains(part));
    CHECK_THAT(r.err, !Catch::Contains(".init."));  // the hidden check file is not what the user wrote
    CHECK(files_below(work.path()).size() == 3);    // no manifest, no temporary
  }
  write_file(work / "campaign.toml", "# edited by hand\n");
  const auto again = run_mrid("init " + files + five + channels + " -o campaign.toml", work.path());
  CHECK(again.exit_code == 2);
  CHECK_THAT(again.err, Catch::Contains("campaign.toml: exists; pass --overwrite"));
  CHECK(read_file(work / "campaign.toml") == "# edited by hand\n");
}

// A TOML document is UTF-8 throughout, comments included: a header cell with
// a control character or a byte that is not UTF-8 must not make init write a
// manifest mrid then refuses (found by fuzz_init).
TEST_CASE("mrid init writes a manifest that parses whatever bytes the header holds") {
  TempDir work;
  const std::string rows = "1, 0.5, 1.0, DAQ Start\n2, 0.6, 1.1,\n3, 0.5, 1.0,\n";
  write_file(work / "odd.txt", "Sampling Rate:  200\nn \x01\xff, CHANNEL0, CHANNEL1, Events\r\n" + rows);
  const auto ok = run_mrid("init odd.txt --displacement CHANNEL0 --force CHANNEL1 --currents 0 -o campaign.toml", work.path());
  INFO(ok.err);
  CHECK(ok.exit_code == 0);  // the odd cell is only in a comment, made printable
  CHECK_THAT(read_file(work / "campaign.toml"), Catch::Contains("(n ??, CHANNEL0"));
  // A control character inside a used name is escaped in the TOML string.
  write_file(work / "cr.txt", "Sampling Rate:  200\nn, CHANNEL0, CHANNEL1, Events\r1\n" + rows);
  const auto cr = run_mrid("init cr.txt --displacement CHANNEL0 --force CHANNEL1 --currents 0 -o cr.toml", work.path());
  INFO(cr.err);
  CHECK(cr.exit_code == 0);
  CHECK_THAT(read_file(work / "cr.toml"), Catch::Contains("events = \"Events\\u000D1\""));
  write_file(work / "bad.txt", "Sampling Rate:  200\nn, CHANNEL0, CH\xff, Events\n" + rows);
  const auto bad = run_mrid("init bad.txt --displacement CHANNEL0 --force CH\xff --currents 0 -o bad.toml", work.path());
  CHECK(bad.exit_code == 2);
  CHECK_THAT(bad.err, Catch::Contains("bad.txt:2: column name 'CH?' is not UTF-8"));
  CHECK_FALSE(fs::exists(work / "bad.toml"));
}
