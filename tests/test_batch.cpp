// mrid batch: discovery, mirrored outputs, failures in isolation, the
// up-to-date skip (and what defeats it), interrupts, and one-campaign runs
// (--list / --only / --index) merged by a final plain run.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "cli_support.h"
#include "fit/fit_json.h"
#include "batch/batch.h"

namespace fs = std::filesystem;
using namespace mrid;
using namespace mrid::testing;
using Catch::Matchers::Contains;

namespace {

void copy_bench(const fs::path& to) {
  fs::create_directories(to);
  for (const auto& e : fs::directory_iterator(source_path("fixtures/bench")))
    if (e.path().extension() == ".mat") fs::copy_file(e.path(), to / e.path().filename());
}

void copy_csv(const fs::path& to) {
  fs::create_directories(to);
  for (const auto& e : fs::directory_iterator(source_path("fixtures/csv")))
    if (e.path().extension() != ".json") fs::copy_file(e.path(), to / e.path().filename());
}

nlohmann::json read_json(const fs::path& file) {
  std::ifstream in(file);
  return nlohmann::json::parse(in);
}

std::map<std::string, std::string> statuses(const fs::path& batch_json) {
  std::map<std::string, std::string> out;
  const nlohmann::json j = read_json(batch_json);
  for (const auto& c : j.at("campaigns"))
    out[c.at("campaign").get<std::string>()] = c.at("status").get<std::string>();
  return out;
}

std::map<std::string, fs::file_time_type> mtimes_below(const fs::path& dir) {
  std::map<std::string, fs::file_time_type> out;
  for (const std::string& name : files_below(dir))
    if (name != "batch.json") out[name] = fs::last_write_time(dir / name);
  return out;
}

bool any_temporary_below(const fs::path& dir) {
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.find(".tmp.") != std::string::npos || name.find(".mrid-staged-") != std::string::npos)
      return true;
  }
  return false;
}

// Each output a finished campaign must have, and each parseable.
void require_complete_outputs(const fs::path& dir, bool with_report) {
  INFO(dir.string());
  REQUIRE_NOTHROW(read_fit_json(dir / "fit.json"));
  for (const std::string& name : table_file_names()) REQUIRE(fs::is_regular_file(dir / name));
  REQUIRE_NOTHROW(read_json(dir / "tables.json"));
  REQUIRE_NOTHROW(read_json(dir / kBatchStampName));
  if (with_report) REQUIRE_THAT(read_file(dir / "report.html"), Contains("</html>"));
}

// Quick settings for tests that are about the batch machinery, not the fit:
// two cycles per run and no report keep a campaign well under a second.
const std::string kQuick = " --cycles 2 --no-report ";

}  // namespace

TEST_CASE("discovery finds bench folders and manifest folders, nested, sorted, not the output root") {
  TempDir t;
  const fs::path root = t / "archive";
  copy_bench(root / "damper-a");
  copy_bench(root / "rig" / "2023" / "damper-b");
  copy_csv(root / "rig" / "csv-rig");
  // A manifest folder is one campaign even with bench files beside it.
  fs::copy_file(source_path("fixtures/bench/0A4Hz.mat"), root / "rig" / "csv-rig" / "0A4Hz.mat");
  fs::create_directories(root / "empty");
  copy_bench(root / ".hidden");
  copy_bench(root / "out" / "stale");  // inside the output root: must be skipped
  fs::create_directories(root / "notes");
  write_file(root / "notes" / "readme.txt", "not a campaign");

  const auto found = discover_campaigns(root, root / "out");
  REQUIRE(found.size() == 3);
  CHECK(found[0].rel == "damper-a");
  CHECK_FALSE(found[0].manifest);
  CHECK(found[1].rel == "rig/2023/damper-b");
  CHECK(found[2].rel == "rig/csv-rig");
  CHECK(found[2].manifest);
  CHECK(found[2].source == root / "rig" / "csv-rig" / "campaign.toml");

  // Without the skip, the stale copy under out/ is a campaign like any other.
  CHECK(discover_campaigns(root).size() == 4);
  // The root itself can be the campaign.
  const auto single = discover_campaigns(root / "damper-a");
  REQUIRE(single.size() == 1);
  CHECK(single[0].rel == ".");
}

TEST_CASE("the input hash follows file content and names, not timestamps") {
  TempDir t;
  copy_bench(t / "c");
  const BatchCampaign c{"c", t / "c", false};
  const auto before = hash_campaign_inputs(c);
  fs::last_write_time(t / "c" / "0A4Hz.mat", fs::file_time_type::clock::now() + std::chrono::hours(1));
  CHECK(hash_campaign_inputs(c) == before);

  std::string bytes = read_file(t / "c" / "0.5A4Hz.mat");
  bytes[bytes.size() / 2] ^= 1;  // one bit in the data
  write_file(t / "c" / "0.5A4Hz.mat", bytes);
  const auto flipped = hash_campaign_inputs(c);
  CHECK(flipped != before);

  fs::rename(t / "c" / "0.5A4Hz.mat", t / "c" / "0.50A4Hz.mat");
  CHECK(hash_campaign_inputs(c) != flipped);
}

TEST_CASE("the batch config file sets [filter], [span], [fit] and names bad keys") {
  TempDir t;
  write_file(t / "ok.toml",
             "thesis = false\n[filter]\ncutoff_hz = 30\nzero_phase = false\n[span]\ncycles = 3\n"
             "skip_cycles = 1.5\n[fit]\nmultistart = 2\nfree_n = true\nrobust = true\n[fit.start]\nc0 = 2.5\n");
  const CampaignSettings s = parse_batch_config(t / "ok.toml");
  CHECK(s.fit.robust == true);
  CHECK(s.filter.cutoff_hz == 30.0);
  CHECK(s.filter.zero_phase == false);
  CHECK(s.span.cycles == 3);
  CHECK(s.span.skip_cycles == 1.5);
  CHECK(s.fit.multistart == 2);
  CHECK(s.fit.free_n == true);
  CHECK(s.fit.start.at("c0") == 2.5);

  // Command line over config file.
  CampaignSettings cli;
  cli.filter.cutoff_hz = 20.0;
  const CampaignSettings merged = overlay_settings(s, cli);
  CHECK(merged.filter.cutoff_hz == 20.0);
  CHECK(merged.span.cycles == 3);

  write_file(t / "bad.toml", "[span]\ncycle = 3\n");
  CHECK_THAT(error_of([&] { parse_batch_config(t / "bad.toml"); }),
             Contains("bad.toml:2") && Contains("span.cycle") && Contains("unknown key"));
  write_file(t / "type.toml", "[filter]\ncutoff_hz = \"fast\"\n");
  CHECK_THAT(error_of([&] { parse_batch_config(t / "type.toml"); }),
             Contains("type.toml:2") && Contains("filter.cutoff_hz") && Contains("number"));
  write_file(t / "syntax.toml", "[fit\n");
  CHECK_THAT(error_of([&] { parse_batch_config(t / "syntax.toml"); }), Contains("syntax.toml:1"));
}

TEST_CASE("mrid batch mirrors the tree, a broken campaign fails alone, named in batch.json") {
  TempDir t;
  const fs::path root = t / "archive", out = t / "out";
  copy_bench(root / "bench");
  copy_csv(root / "deep" / "er" / "csv");
  copy_bench(root / "broken");
  const std::string truncated = read_file(root / "broken" / "0.3A4Hz.mat");
  write_file(root / "broken" / "0.3A4Hz.mat", truncated.substr(0, truncated.size() / 2));

  const auto r = run_mrid("batch " + quoted(root) + " -o " + quoted(out) + " --jobs 2 --cycles 2");
  INFO(r.out << r.err);
  CHECK(r.exit_code == 6);
  require_complete_outputs(out / "bench", true);
  require_complete_outputs(out / "deep" / "er" / "csv", true);
  CHECK_FALSE(fs::exists(out / "broken" / kBatchStampName));
  CHECK_THAT(r.err, Contains("broken") && Contains("0.3A4Hz.mat"));

  const nlohmann::json batch = read_json(out / "batch.json");
  CHECK(batch.at("status") == "failed");
  std::map<std::string, nlohmann::json> by_rel;
  for (const auto& c : batch.at("campaigns")) by_rel[c.at("campaign")] = c;
  REQUIRE(by_rel.size() == 3);
  CHECK(by_rel["bench"].at("status") == "fitted");
  CHECK(by_rel["bench"].at("runs") == 12);
  // The fixture is synthetic with small noise: every run fits to a few percent.
  CHECK(by_rel["bench"].at("worst_nrmse").get<double>() < 0.05);
  CHECK(by_rel["deep/er/csv"].at("status") == "fitted");
  CHECK(by_rel["broken"].at("status") == "failed");
  CHECK_THAT(by_rel["broken"].at("reason").get<std::string>(), Contains("0.3A4Hz.mat"));
  // The summary table names each campaign with its status.
  CHECK_THAT(r.out, Contains("deep/er/csv") && Contains("FAILED") && Contains("fitted"));
  CHECK_FALSE(any_temporary_below(out));
}

TEST_CASE("a second run skips up-to-date campaigns, --force and changed inputs refit") {
  TempDir t;
  const fs::path root = t / "archive", out = t / "out";
  copy_bench(root / "a");
  copy_csv(root / "b");
  const std::string cmd = "batch " + quoted(root) + " -o " + quoted(out) + kQuick;

  const auto first = run_mrid(cmd);
  INFO(first.out << first.err);
  REQUIRE(first.exit_code == 0);
  CHECK(statuses(out / "batch.json") == std::map<std::string, std::string>{{"a", "fitted"}, {"b", "fitted"}});
  const auto before = mtimes_below(out);

  const auto second = run_mrid(cmd);
  INFO(second.out << second.err);
  REQUIRE(second.exit_code == 0);
  CHECK(statuses(out / "batch.json") == std::map<std::string, std::string>{{"a", "skipped"}, {"b", "skipped"}});
  for (const std::string rel : {"a ", "b "}) {
    const auto line_start = second.out.find("\n" + rel);
    REQUIRE(line_start != std::string::npos);
    const std::string line = second.out.substr(line_start + 1, second.out.find('\n', line_start + 1) - line_start - 1);
    CHECK_THAT(line, Contains("skipped (up to date)"));
  }
  CHECK(mtimes_below(out) == before);

  // Different settings are a different configuration: refit.
  const auto other = run_mrid(cmd + " --cutoff-hz 30");
  REQUIRE(other.exit_code == 0);
  CHECK(statuses(out / "batch.json") == std::map<std::string, std::string>{{"a", "fitted"}, {"b", "fitted"}});

  const auto forced = run_mrid(cmd + " --cutoff-hz 30 --force");
  REQUIRE(forced.exit_code == 0);
  CHECK(statuses(out / "batch.json") == std::map<std::string, std::string>{{"a", "fitted"}, {"b", "fitted"}});
  CHECK(fs::last_write_time(out / "a" / "fit.json") > before.at("a/fit.json"));

  // An edited manifest is a changed input of b only.
  std::ofstream(root / "b" / "campaign.toml", std::ios::app) << "# reviewed\n";
  const auto changed = run_mrid(cmd + " --cutoff-hz 30");
  REQUIRE(changed.exit_code == 0);
  CHECK(statuses(out / "batch.json") == std::map<std::string, std::string>{{"a", "skipped"}, {"b", "fitted"}});

  // An output deleted by hand is redone.
  fs::remove(out / "a" / "force_accel.csv");
  REQUIRE(run_mrid(cmd + " --cutoff-hz 30").exit_code == 0);
  CHECK(statuses(out / "batch.json").at("a") == "fitted");
  CHECK(fs::exists(out / "a" / "force_accel.csv"));
}

TEST_CASE("single campaigns run by --list, --only and --index, a plain run merges them") {
  TempDir t;
  const fs::path root = t / "archive", out = t / "out";
  copy_bench(root / "x" / "one");
  copy_bench(root / "x" / "two");
  copy_csv(root / "y");
  const std::string base = "batch " + quoted(root) + " -o " + quoted(out) + kQuick;

  const auto list = run_mrid(base + " --list");
  REQUIRE(list.exit_code == 0);
  CHECK(list.out == "x/one\nx/two\ny\n");

  const auto only = run_mrid(base + " --only x/two --jobs 1");
  INFO(only.out << only.err);
  REQUIRE(only.exit_code == 0);
  CHECK(fs::exists(out / "x" / "two" / kBatchStampName));
  CHECK_FALSE(fs::exists(out / "x" / "one"));
  CHECK_FALSE(fs::exists(out / "batch.json"));  // partial runs leave the merged record alone

  REQUIRE(run_mrid(base + " --index 2 --jobs 1").exit_code == 0);
  CHECK(fs::exists(out / "y" / kBatchStampName));
  CHECK_FALSE(fs::exists(out / "x" / "one"));

  const auto merge = run_mrid(base);
  REQUIRE(merge.exit_code == 0);
  CHECK(statuses(out / "batch.json") ==
        std::map<std::string, std::string>{{"x/one", "fitted"}, {"x/two", "skipped"}, {"y", "skipped"}});

  const auto bad_index = run_mrid(base + " --index 3");
  CHECK(bad_index.exit_code == 2);
  CHECK_THAT(bad_index.err, Contains("--index 3") && Contains("3 campaigns"));
  const auto bad_only = run_mrid(base + " --only nowhere");
  CHECK(bad_only.exit_code == 2);
  CHECK_THAT(bad_only.err, Contains("nowhere"));
}

TEST_CASE("SIGINT stops the batch: exit 130, finished campaigns complete, no temporaries") {
  TempDir t;
  const fs::path root = t / "archive", out = t / "out";
  constexpr int kCopies = 24;
  for (int i = 0; i < kCopies; ++i) copy_bench(root / ("c" + std::to_string(100 + i)));

  const std::string log = (t / "log").string();
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    // The report is on: interrupting gnuplot's step must be clean too.
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    execl(MRID_BINARY, MRID_BINARY, "batch", root.c_str(), "-o", out.c_str(), "--jobs", "2",
          "--cycles", "2", static_cast<char*>(nullptr));
    _exit(127);
  }
  // Wait until a campaign has finished (its stamp exists), then interrupt.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  auto stamps = [&] {
    int n = 0;
    if (fs::exists(out))
      for (const auto& e : fs::recursive_directory_iterator(out)) n += e.path().filename() == kBatchStampName;
    return n;
  };
  while (stamps() == 0 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  REQUIRE(stamps() > 0);
  kill(child, SIGINT);
  int status = 0;
  REQUIRE(waitpid(child, &status, 0) == child);
  INFO(read_file(log));
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 130);

  int finished = 0;
  for (int i = 0; i < kCopies; ++i) {
    const fs::path dir = out / ("c" + std::to_string(100 + i));
    if (!fs::exists(dir / kBatchStampName)) continue;
    ++finished;
    require_complete_outputs(dir, true);
  }
  CHECK(finished > 0);
  CHECK(finished < kCopies);
  CHECK_FALSE(any_temporary_below(out));
  const nlohmann::json batch = read_json(out / "batch.json");
  CHECK(batch.at("status") == "interrupted");
  CHECK(batch.at("counts").at("interrupted").get<int>() == kCopies - batch.at("counts").at("fitted").get<int>());
  CHECK(batch.at("counts").at("fitted").get<int>() == finished);
}

TEST_CASE("batch reports: changed by default, failed only for failed fits, all redraws, none, never a reason to refit") {
  TempDir t;
  const fs::path root = t / "archive", out = t / "out";
  copy_bench(root / "a");
  copy_csv(root / "b");
  // One Levenberg–Marquardt iteration cannot converge: b's fit fails (exit 6).
  std::ofstream(root / "b" / "campaign.toml", std::ios::app) << "\n[fit]\nmax_iterations = 1\n";
  const std::string cmd = "batch " + quoted(root) + " -o " + quoted(out) + " --cycles 2";
  auto reports = [&] {
    std::map<std::string, std::string> r;
    const nlohmann::json batch = read_json(out / "batch.json");
    for (const auto& c : batch.at("campaigns"))
      r[c.at("campaign").get<std::string>()] = c.at("report").get<std::string>();
    return r;
  };
  using Reports = std::map<std::string, std::string>;

  const auto failed_only = run_mrid(cmd + " --report failed");
  INFO(failed_only.out << failed_only.err);
  REQUIRE(failed_only.exit_code == 6);
  CHECK(statuses(out / "batch.json") == std::map<std::string, std::string>{{"a", "fitted"}, {"b", "failed"}});
  CHECK(reports() == Reports{{"a", "none"}, {"b", "drawn"}});
  CHECK_FALSE(fs::exists(out / "a" / "report.html"));
  CHECK_THAT(read_file(out / "b" / "report.html"), Contains("</html>"));
  CHECK(read_json(out / "batch.json").at("report_policy") == "failed");

  // The default: reports for what this run fitted; a is up to date (the
  // report policy is not part of its configuration) and gets none.
  const auto changed = run_mrid(cmd);
  INFO(changed.out << changed.err);
  REQUIRE(changed.exit_code == 6);
  CHECK(statuses(out / "batch.json") == std::map<std::string, std::string>{{"a", "skipped"}, {"b", "failed"}});
  CHECK(reports() == Reports{{"a", "none"}, {"b", "drawn"}});
  CHECK_FALSE(fs::exists(out / "a" / "report.html"));

  // all: the up-to-date campaign's report is drawn from its fit.json, and
  // the stamp remembers it.
  const auto fit_before = fs::last_write_time(out / "a" / "fit.json");
  const auto all = run_mrid(cmd + " --report all");
  INFO(all.out << all.err);
  REQUIRE(all.exit_code == 6);
  CHECK(statuses(out / "batch.json").at("a") == "skipped");
  CHECK(reports() == Reports{{"a", "drawn"}, {"b", "drawn"}});
  CHECK_THAT(read_file(out / "a" / "report.html"), Contains("</html>"));
  CHECK(fs::last_write_time(out / "a" / "fit.json") == fit_before);
  CHECK(read_json(out / "a" / kBatchStampName).at("result").at("report") == true);

  // none: a keeps the report of its unchanged fit; b, refitted, loses its
  // old report, which would show the old fit.
  const auto none = run_mrid(cmd + " --report none");
  INFO(none.out << none.err);
  REQUIRE(none.exit_code == 6);
  CHECK(reports() == Reports{{"a", "kept"}, {"b", "none"}});
  CHECK(fs::exists(out / "a" / "report.html"));
  CHECK_FALSE(fs::exists(out / "b" / "report.html"));

  const auto bad = run_mrid(cmd + " --report sometimes");
  CHECK(bad.exit_code != 0);
  CHECK_THAT(bad.err, Contains("--report"));
  CHECK_FALSE(any_temporary_below(out));
}

TEST_CASE("a campaign of several strokes, which gets no default tables, is up to date on the next run") {
  TempDir t;
  const fs::path root = t / "archive", out = t / "out";
  fs::create_directories(root);
  fs::copy(source_path("fixtures/real"), root / "real", fs::copy_options::recursive);
  const std::string cmd = "batch " + quoted(root) + " -o " + quoted(out) + kQuick;
  const auto first = run_mrid(cmd);
  INFO(first.out << first.err);
  REQUIRE(first.exit_code == 0);
  CHECK_FALSE(fs::exists(out / "real" / "tables.json"));
  // Said, not silent: in the summary and batch.json, the first run and the next.
  for (const std::string& output : {first.out, std::string()}) {
    const auto run = output.empty() ? run_mrid(cmd) : first;
    INFO(run.out);
    REQUIRE(run.exit_code == 0);
    CHECK_THAT(run.out, Contains(", no tables") && Contains("--stroke F,X"));
    const auto batch = read_json(out / "batch.json");
    CHECK(batch["campaigns"][0]["tables"] == false);
    CHECK_THAT(batch["campaigns"][0]["tables_note"].get<std::string>(), Contains("several strokes"));
  }
  CHECK(statuses(out / "batch.json").at("real") == "skipped");
  // --stroke gives every campaign its tables at that stroke, and is a change
  // of configuration: the campaign is refitted.
  const auto with_stroke = run_mrid(cmd + " --stroke 2,10");
  INFO(with_stroke.out << with_stroke.err);
  REQUIRE(with_stroke.exit_code == 0);
  CHECK(statuses(out / "batch.json").at("real") == "fitted");
  CHECK(read_json(out / "real" / "tables.json")["provenance"]["stroke"]["amplitude_mm"] == 10.0);
  CHECK(read_json(out / "batch.json")["campaigns"][0]["tables"] == true);
  CHECK(run_mrid(cmd + " --stroke 1e9,10").exit_code == 2);
  // Refitted without --stroke again, the folder must not keep those tables
  // (a controller would load them), nor a staged file a killed run left.
  write_file(out / "real" / ".mrid-staged-1-2-mrid_tables.h", "left by a killed run");
  const auto refit = run_mrid(cmd + " --force");
  REQUIRE(refit.exit_code == 0);
  for (const std::string& name : table_file_names()) CHECK_FALSE(fs::exists(out / "real" / name));
  CHECK_FALSE(fs::exists(out / "real" / ".mrid-staged-1-2-mrid_tables.h"));
}

TEST_CASE("mrid batch --list needs no output root, a batch does") {
  TempDir t;
  copy_bench(t / "archive" / "a");
  const auto list = run_mrid("batch " + quoted(t / "archive") + " --list");
  INFO(list.out << list.err);
  CHECK(list.exit_code == 0);
  CHECK(list.out == "a\n");
  const auto batch = run_mrid("batch " + quoted(t / "archive"));
  CHECK(batch.exit_code == 2);
  CHECK_THAT(batch.err, Contains("-o/--out"));
}

TEST_CASE("mrid batch takes the table options: flags over a config's [tables], bad keys named") {
  TempDir t;
  write_file(t / "tables.toml", "[tables]\ni_step = 0.1\nv_step = 3\nf_min = -600\nf_max = 600\nf_step = 50\n"
                                "stroke = [4, 4]\n");
  const BatchTables b = parse_batch_tables(t / "tables.toml");
  CHECK(b.axes.current_a.step == 0.1);
  CHECK(b.axes.force_n.min == -600.0);
  CHECK_FALSE(b.axes.velocity_mm_s.min);
  CHECK(b.stroke->frequency_hz == 4.0);
  CHECK_FALSE(b.axes.thesis_grid);
  write_file(t / "bad.toml", "[tables]\nv_stepp = 3\n");
  CHECK_THAT(error_of([&] { parse_batch_tables(t / "bad.toml"); }),
             Contains("bad.toml:2") && Contains("tables.v_stepp") && Contains("unknown key"));
  write_file(t / "stroke.toml", "[tables]\nstroke = \"4,4\"\n");
  CHECK_THAT(error_of([&] { parse_batch_tables(t / "stroke.toml"); }),
             Contains("stroke.toml:2") && Contains("tables.stroke"));

  const fs::path root = t / "archive", out = t / "out";
  copy_bench(root / "bench");
  // --thesis-grid and --v-step over the config's v_step; the config's current and force axes.
  const std::string cmd = "batch " + quoted(root) + " -o " + quoted(out) + kQuick + " --config " +
                          quoted(t / "tables.toml");
  const auto r = run_mrid(cmd + " --thesis-grid --v-step 5");
  INFO(r.out << r.err);
  REQUIRE(r.exit_code == 0);
  const TableSet tables = load_table_set(out / "bench");
  CHECK(tables.velocity_mm_s.front() == -96.0);  // the seed's ends, the flag's step
  CHECK(tables.velocity_mm_s.size() == 40);
  CHECK(tables.current_a.size() == 12);
  CHECK(tables.force_n.front() == -600.0);
  CHECK(tables.force_n.size() == 25);
  const nlohmann::json j = read_json(out / "bench" / "tables.json");
  CHECK(j["provenance"]["options"]["axes_from"] == "thesis grid");
  // Without --thesis-grid the unset ends follow the fit: a new configuration, refitted.
  const auto fitted = run_mrid(cmd);
  REQUIRE(fitted.exit_code == 0);
  CHECK(statuses(out / "batch.json").at("bench") == "fitted");
  const TableSet from_fit = load_table_set(out / "bench");
  CHECK(from_fit.velocity_mm_s.front() == -102.0);  // ±100.5 mm/s by the config's 3 mm/s
  CHECK(from_fit.velocity_mm_s.back() == 102.0);
  CHECK(read_json(out / "bench" / "tables.json")["provenance"]["options"]["axes_from"] == "fit");
  // A bad axis is refused before any campaign starts, naming the flag.
  const auto bad = run_mrid(cmd + " --v-step 0 --force");
  CHECK(bad.exit_code == 2);
  CHECK_THAT(bad.err, Contains("--v-step"));
  CHECK(statuses(out / "batch.json").at("bench") == "fitted");  // the previous batch.json stands
  // One that only the fit shows (ends that are no whole number of steps
  // apart) fails the campaign alone, naming the flags.
  const auto uneven = run_mrid(cmd + " --v-min -100 --v-max 100 --v-step 7");
  CHECK(uneven.exit_code == 6);
  CHECK_THAT(uneven.err, Contains("--v-step"));
}
