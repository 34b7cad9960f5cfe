// Run selection (--runs / --exclude): run numbers in the manifest's order,
// currents, files and segments, and the errors that keep a typo from
// silently fitting every run.
#include <catch2/catch.hpp>

#include <map>

#include "io/campaign.h"
#include "io/run_selection.h"
#include "test_io_support.h"

using Catch::Matchers::Contains;
using mrid::testing::error_of;
using mrid::testing::TempDir;
using mrid::testing::write_file;
namespace fs = std::filesystem;

namespace {

// A DAQ export of three 4-row acquisitions (pause on rows 4 and 8, resume on 5 and 9).
std::string daq_export() {
  const std::map<int, std::string> events = {{1, "DAQ Start"}, {4, "DAQ Pause"}, {5, "DAQ Resume"},
                                             {8, "DAQ Pause"}, {9, "DAQ Resume"}};
  std::string out = "Sample Number, CHANNEL0, CHANNEL1, Events\n";
  for (int r = 1; r <= 12; ++r) {
    out += std::to_string(r) + ", " + std::to_string(r / 1000.0) + ", " + std::to_string(-r / 1000.0);
    if (const auto it = events.find(r); it != events.end()) out += ", " + it->second;
    out += "\n";
  }
  return out;
}

std::string run(const std::string& file, int segment, double current) {
  return "[[run]]\nfile = \"" + file + "\"\nsegment = " + std::to_string(segment) +
         "\ncurrent_a = " + std::to_string(current) + "\n";
}

// Listed out of current order, so the manifest's numbers and the loaded
// (ascending current) order differ:
//   run[1] a.txt:2 1 A, run[2] a.txt:0 0 A, run[3] data/b.txt:0 0.5 A, run[4] data/b.txt:1 0 A.
struct Fixture {
  TempDir dir;
  Fixture() {
    fs::create_directories(dir / "data");
    write_file(dir / "a.txt", daq_export());
    write_file(dir / "data" / "b.txt", daq_export());
    write_file(dir / "campaign.toml",
               "sample_rate_hz = 200\n[columns]\ndisplacement = \"CHANNEL0\"\nforce = \"CHANNEL1\"\n"
               "events = \"Events\"\n" +
                   run("a.txt", 2, 1.0) + run("a.txt", 0, 0.0) + run("data/b.txt", 0, 0.5) +
                   run("data/b.txt", 1, 0.0));
  }
  mrid::Campaign load() const { return mrid::load_campaign(dir.path()); }
  // "a.txt:2" style names of the runs `selection` keeps, in their order.
  std::vector<std::string> kept(const mrid::RunSelection& selection) const {
    mrid::Campaign c = load();
    mrid::select_runs(c, selection);
    std::vector<std::string> names;
    for (const mrid::RunTrace& r : c.runs)
      names.push_back(r.file.filename().string() + ":" + std::to_string(r.segment.value_or(-1)));
    return names;
  }
  std::string error(const mrid::RunSelection& selection) const {
    return error_of([&] {
      mrid::Campaign c = load();
      mrid::select_runs(c, selection);
    });
  }
};

using Names = std::vector<std::string>;

}  // namespace

TEST_CASE("loaded runs keep their manifest number, and a bench folder counts in ascending current",
          "[io][selection]") {
  const Fixture f;
  const mrid::Campaign c = f.load();
  REQUIRE(c.runs.size() == 4);
  // Ascending current, equal currents in manifest order: run[2], run[4], run[3], run[1].
  CHECK(c.runs[0].number == 2);
  CHECK(c.runs[1].number == 4);
  CHECK(c.runs[2].number == 3);
  CHECK(c.runs[3].number == 1);

  const mrid::Campaign bench = mrid::load_campaign(fs::path(MRID_SOURCE_DIR) / "fixtures" / "bench");
  REQUIRE(bench.runs.size() == 12);
  for (std::size_t i = 0; i < bench.runs.size(); ++i) CHECK(bench.runs[i].number == static_cast<int>(i + 1));
}

TEST_CASE("run selection (--runs, --exclude) selects by number, range, current, file and segment", "[io][selection]") {
  const Fixture f;
  CHECK(f.kept({}) == Names{"a.txt:0", "b.txt:1", "b.txt:0", "a.txt:2"});
  // Numbers are the manifest's, not the loaded order's.
  CHECK(f.kept({{"1"}, {}}) == Names{"a.txt:2"});
  CHECK(f.kept({{"2-3"}, {}}) == Names{"a.txt:0", "b.txt:0"});
  CHECK(f.kept({{"1,4"}, {}}) == Names{"b.txt:1", "a.txt:2"});
  CHECK(f.kept({{"0A"}, {}}) == Names{"a.txt:0", "b.txt:1"});
  CHECK(f.kept({{"0.50A"}, {}}) == Names{"b.txt:0"});
  // A file by its name (every segment) or its path in the campaign's folder.
  CHECK(f.kept({{"a.txt"}, {}}) == Names{"a.txt:0", "a.txt:2"});
  CHECK(f.kept({{"data/b.txt"}, {}}) == Names{"b.txt:1", "b.txt:0"});
  CHECK(f.kept({{"b.txt:1"}, {}}) == Names{"b.txt:1"});
  CHECK(f.kept({{}, {"a.txt"}}) == Names{"b.txt:1", "b.txt:0"});
  // Both flags: what --runs keeps, less what --exclude drops; repeated flags add up.
  CHECK(f.kept({{"a.txt", "3"}, {"1A"}}) == Names{"a.txt:0", "b.txt:0"});
  CHECK(f.kept({{" 0A , 1 "}, {"b.txt"}}) == Names{"a.txt:0", "a.txt:2"});
}

TEST_CASE("a selector that matches nothing, or a selection of no run, is an error naming it",
          "[io][selection]") {
  const Fixture f;
  const std::string manifest = (f.dir / "campaign.toml").string();
  CHECK_THAT(f.error({{"c.txt"}, {}}),
             Contains("--runs 'c.txt': matches no run of " + manifest) && Contains("runs 1-4") &&
                 Contains("files a.txt, b.txt") && Contains("currents 0A, 0.5A, 1A"));
  CHECK_THAT(f.error({{}, {"0.75A"}}), Contains("--exclude '0.75A': matches no run"));
  CHECK_THAT(f.error({{}, {"a.txt:1"}}), Contains("--exclude 'a.txt:1': matches no run"));
  // Another selector matching does not excuse one that does not.
  CHECK_THAT(f.error({{"a.txt,A.TXT"}, {}}), Contains("--runs 'A.TXT': matches no run"));
  CHECK_THAT(f.error({{"5"}, {}}), Contains("--runs '5': " + manifest + " has 4 runs (1-4)"));
  CHECK_THAT(f.error({{"3-9"}, {}}), Contains("--runs '3-9'") && Contains("has 4 runs"));
  CHECK_THAT(f.error({{"0"}, {}}), Contains("--runs '0': runs are numbered from 1"));
  CHECK_THAT(f.error({{"3-2"}, {}}), Contains("--runs '3-2': a range goes from the lower"));
  CHECK_THAT(f.error({{"1,,2"}, {}}), Contains("--runs: an empty selector"));
  CHECK_THAT(f.error({{}, {""}}), Contains("--exclude: an empty selector"));
  CHECK_THAT(f.error({{"a.txt"}, {"0A,1A"}}),
             Contains(manifest + ": --runs/--exclude leave none of its 4 runs"));
}
