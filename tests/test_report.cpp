// mrid report: the page's content and self-containment, and that every
// failure leaves neither report.html nor scratch files behind.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <random>
#include <regex>
#include <set>
#include <sstream>

#include "core/error.h"
#include "fit/pipeline.h"
#include "report/gnuplot.h"
#include "report/report.h"
#include "report/report_data.h"
#include "tables/tables.h"

namespace fs = std::filesystem;
using namespace mrid;

namespace {

const fs::path kBench = fs::path(MRID_SOURCE_DIR) / "fixtures" / "bench";
constexpr std::size_t kBenchRuns = 12;
constexpr std::size_t kFiguresPerRun = 4;  // F–x, F–v, residual, displacement with the window
constexpr std::size_t kCurrentFigures = 2; // α(I), k0(I)
constexpr std::size_t kTableFigures = 4;   // forward/inverse × accelerating/decelerating

// A fresh folder, removed at the end of the test.
struct TempDir {
  fs::path path;
  TempDir() {
    std::random_device rd;
    path = fs::temp_directory_path() / ("mrid-test-report-" + std::to_string(rd()) + "-" +
                                        std::to_string(rd()));
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

// Sets an environment variable for the scope of a test.
struct ScopedEnv {
  std::string name;
  std::optional<std::string> old;
  ScopedEnv(const std::string& n, const std::string& value) : name(n) {
    if (const char* v = std::getenv(n.c_str())) old = v;
    setenv(n.c_str(), value.c_str(), 1);
  }
  ~ScopedEnv() {
    if (old)
      setenv(name.c_str(), old->c_str(), 1);
    else
      unsetenv(name.c_str());
  }
};

// Scratch folders go into a private TMPDIR so the test can see leftovers.
struct PrivateTmp {
  TempDir dir;
  ScopedEnv env{"TMPDIR", dir.path.string()};
  // No scratch folder of the report left (test folders live here too).
  bool no_scratch_left() const {
    for (const auto& e : fs::directory_iterator(dir.path))
      if (e.path().filename().string().rfind("mrid-report-", 0) == 0) return false;
    return true;
  }
};

const FitRecord& bench_record() {
  static const FitRecord record = fit_campaign_record(load_campaign(kBench), {}, "test");
  return record;
}

fs::path write_fit(const fs::path& dir, const FitRecord& record = bench_record()) {
  write_fit_json(dir / "fit.json", record);
  return dir / "fit.json";
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

void require_self_contained(const std::string& html) {
  CHECK(count(html, "http://") == 0);
  CHECK(count(html, "https://") == 0);
  CHECK(count(html, "src=") == 0);
  CHECK(count(html, "<script") == 0);
  CHECK(count(html, "<link") == 0);
  CHECK(count(html, "@import") == 0);
  // Every reference is to an id in the page or to inline data.
  const std::regex href(R"(href=['"]([^'"]*)['"])");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), href); it != std::sregex_iterator();
       ++it) {
    const std::string target = (*it)[1];
    INFO(target.substr(0, 40));
    CHECK((target.rfind("#", 0) == 0 || target.rfind("data:image/png;base64,", 0) == 0));
  }
  const std::regex url(R"(url\(([^)]*)\))");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), url); it != std::sregex_iterator();
       ++it)
    CHECK(std::string((*it)[1]).rfind("#", 0) == 0);
}

// Ids must be unique within a page, although every gnuplot SVG defines the same ones.
void require_unique_ids(const std::string& html) {
  const std::regex id(R"( id=['"]([^'"]*)['"])");
  std::set<std::string> seen;
  std::size_t duplicates = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), id); it != std::sregex_iterator();
       ++it)
    duplicates += !seen.insert((*it)[1]).second;
  CHECK(duplicates == 0);
  CHECK(seen.size() > 0);
}

}  // namespace

TEST_CASE("the bench report is self-contained, with every figure, run and parameter") {
  PrivateTmp tmp;
  TempDir out;
  write_fit(out.path);
  write_report(out.path);
  const std::string html = read_text(out.path / "report.html");
  REQUIRE(!html.empty());
  CHECK(count(html, "<svg") == kBenchRuns * kFiguresPerRun + kCurrentFigures);
  CHECK(count(html, "</svg>") == count(html, "<svg"));
  require_self_contained(html);
  require_unique_ids(html);
  CHECK(count(html, "No tables in this folder") == 1);
  // Every run's fitted window is listed (one row each) and drawn shaded.
  CHECK(count(html, "id=\"windows\"") == 1);
  CHECK(count(html, "steady cycles</td>") == kBenchRuns);
  CHECK(count(html, "fitted window shaded") == kBenchRuns);
  CHECK(count(html, "Not every fit converged") == 0);

  const FitRecord& record = bench_record();
  REQUIRE(record.summary.runs.size() == kBenchRuns);
  for (const RunFit& r : record.summary.runs) {
    INFO(r.file);
    const BoucWenParams& v = r.params.value;
    const BoucWenParams& e = r.params.std_error;
    // Table row (header, caption of the run's figures): at least twice.
    CHECK(count(html, r.file) >= 2);
    for (double p : {v.gamma, v.beta, v.A, v.c0, v.k0, v.alpha, v.f0})
      CHECK(count(html, ">" + fmt("%.5g", p) + "<") >= 1);
    for (double se : {e.gamma, e.beta, e.A, e.c0, e.k0, e.alpha, e.f0})
      CHECK(count(html, "± " + fmt("%.2g", se) + "<") >= 1);
    CHECK(count(html, ">" + fmt("%.3f", r.rmse_n) + "<") >= 1);
    CHECK(count(html, ">" + fmt("%.3f", 100 * r.nrmse) + "<") >= 1);
    CHECK(count(html, ">" + fmt("%.5f", r.r2) + "<") >= 1);
  }
  CHECK(count(html, kBench.string()) >= 1);  // the campaign source in the header
  CHECK(count(html, "mrid test") >= 1);      // the fitting version
  CHECK(tmp.no_scratch_left());
}

TEST_CASE("with tables.json the report adds the forward and inverse heat maps") {
  PrivateTmp tmp;
  TempDir out;
  const fs::path fit_json = write_fit(out.path);
  TableOptions o;  // a coarse grid keeps the test quick; the figures are the same kind
  o.velocity_mm_s = {-90.0, 90.0, 10.0};
  o.current_a = {0.0, 1.1, 0.1};
  o.force_n = {-500.0, 500.0, 50.0};
  const TableSet tables = build_tables(bench_record(), o);
  TableProvenance provenance;
  provenance.fit_json = fit_json;
  provenance.model = table_model_json(bench_record().summary.joint.model);
  provenance.options = o;
  provenance.stroke = bench_record().stroke;
  write_tables(out.path, tables, provenance);

  write_report(out.path);
  const std::string html = read_text(out.path / "report.html");
  CHECK(count(html, "<svg") ==
        kBenchRuns * kFiguresPerRun + kCurrentFigures + kTableFigures);
  CHECK(count(html, "No tables in this folder") == 0);
  CHECK(count(html, "inverse table I(v, F), decelerating") == 1);
  require_self_contained(html);
  require_unique_ids(html);
  CHECK(tmp.no_scratch_left());

  // A refit into the folder leaves these tables behind: they are not this
  // fit's, and the report must not show them as if they were.
  FitRecord refit = bench_record();
  refit.summary.joint.model.f0 += 1.0;
  write_fit(out.path, refit);
  write_report(out.path);
  const std::string stale = read_text(out.path / "report.html");
  CHECK(count(stale, "<svg") == kBenchRuns * kFiguresPerRun + kCurrentFigures);
  CHECK(count(stale, "was built from an earlier fit") == 2);  // the notes and the tables section
  CHECK(count(stale, "No tables in this folder") == 0);
}

TEST_CASE("the plotted residuals are the fit's residuals") {
  const FitRecord& record = bench_record();
  const report_internal::RebuiltCampaign rebuilt =
      report_internal::rebuild_campaign(record, "fit.json", std::nullopt, std::nullopt);
  REQUIRE(rebuilt.runs.size() == record.summary.runs.size());
  CHECK(rebuilt.warnings.empty());
  for (std::size_t i = 0; i < rebuilt.runs.size(); ++i) {
    INFO(record.summary.runs[i].file);
    // Same path, same parameters, same residual vector as the fitter's final
    // cost: agreement to rounding, far inside 1e-6 relative.
    CHECK(rebuilt.runs[i].rmse_n() ==
          Approx(record.summary.runs[i].rmse_n).epsilon(1e-6));
    CHECK(rebuilt.runs[i].x_mm.size() == rebuilt.runs[i].force_model_n.size());
  }

  SECTION("other span settings do not matter: fit.json records each run's span") {
    CampaignSettings other;
    other.span.cycles = 2;
    const auto rebuilt_other =
        report_internal::rebuild_campaign(record, "fit.json", std::nullopt, other);
    CHECK(rebuilt_other.warnings.empty());
  }

  SECTION("residuals that do not match the fit's are flagged") {
    FitRecord moved = record;  // as if the data had changed since the fit
    for (RunFit& r : moved.summary.runs) r.rmse_n *= 1.01;
    const auto mismatched =
        report_internal::rebuild_campaign(moved, "fit.json", std::nullopt, std::nullopt);
    REQUIRE(mismatched.warnings.size() == record.summary.runs.size());
    CHECK(mismatched.warnings.front().find("differ from the fit's") != std::string::npos);
  }
}

TEST_CASE("a report drawn from the traces in memory is the report drawn from the files") {
  PrivateTmp tmp;
  TempDir out;
  write_fit(out.path);
  write_report(out.path);
  const std::string from_files = read_text(out.path / "report.html");
  const Campaign traces = load_campaign(kBench);
  ReportOptions o;
  o.record = &bench_record();
  o.campaign_data = &traces;
  write_report(out.path, o);
  const std::string from_memory = read_text(out.path / "report.html");
  // Only the scratch folder gnuplot read its data from differs.
  const std::regex scratch("mrid-report-[0-9A-Za-z-]+");
  REQUIRE(from_files.size() > 100000);
  CHECK(std::regex_replace(from_files, scratch, "S") == std::regex_replace(from_memory, scratch, "S"));
  CHECK(tmp.no_scratch_left());
}

TEST_CASE("a manifest campaign's runs are found and rebuilt as fitted") {
  const fs::path manifest = fs::path(MRID_SOURCE_DIR) / "fixtures" / "csv" / "campaign.toml";
  const FitRecord record = fit_campaign_record(load_campaign(manifest), {}, "test");
  const auto rebuilt =
      report_internal::rebuild_campaign(record, "fit.json", std::nullopt, std::nullopt);
  REQUIRE(rebuilt.runs.size() == record.summary.runs.size());
  CHECK(rebuilt.warnings.empty());
  for (std::size_t i = 0; i < rebuilt.runs.size(); ++i) {
    INFO(rebuilt.runs[i].file);
    CHECK(rebuilt.runs[i].current_a == record.summary.runs[i].current_a);
    CHECK(fs::path(rebuilt.runs[i].file).extension() == ".csv");
    CHECK(rebuilt.runs[i].rmse_n() == Approx(record.summary.runs[i].rmse_n).epsilon(1e-6));
  }
}

TEST_CASE("unconverged fits get a warning banner, names are HTML-escaped") {
  PrivateTmp tmp;
  TempDir out;
  FitRecord record = bench_record();
  record.campaign_name = "rig <A&B>";
  record.summary.runs[2].converged = false;
  record.summary.runs[2].termination = "No convergence <max iterations>";
  write_fit(out.path, record);
  write_report(out.path);
  const std::string html = read_text(out.path / "report.html");
  CHECK(count(html, "Not every fit converged") == 1);
  CHECK(count(html, "No convergence &lt;max iterations&gt;") == 1);
  CHECK(count(html, "rig &lt;A&amp;B&gt;") >= 2);
  CHECK(count(html, "rig <A&B>") == 0);
  CHECK(count(html, "NOT converged") == 1);  // the run's heading (the joint model converged)
}

TEST_CASE("report errors name the missing file and leave nothing behind") {
  PrivateTmp tmp;
  TempDir out;

  SECTION("no fit.json") {
    try {
      write_report(out.path);
      FAIL("expected mrid::Error");
    } catch (const Error& e) {
      CHECK(std::string(e.what()).find((out.path / "fit.json").string()) != std::string::npos);
    }
  }

  SECTION("a campaign that moved") {
    FitRecord record = bench_record();
    record.campaign_source = "moved/away/bench";
    write_fit(out.path, record);
    try {
      write_report(out.path);
      FAIL("expected mrid::Error");
    } catch (const Error& e) {
      const std::string m = e.what();
      CHECK(m.find("moved/away/bench") != std::string::npos);
      CHECK(m.find("--campaign") != std::string::npos);
    }
    ReportOptions o;
    o.campaign = kBench;
    write_report(out.path, o);
    CHECK(fs::exists(out.path / "report.html"));
  }
  CHECK(tmp.no_scratch_left());
}

TEST_CASE("without a working gnuplot no report.html and no scratch files remain") {
  PrivateTmp tmp;
  TempDir out;
  TempDir bin;
  write_fit(out.path);

  SECTION("gnuplot not on PATH") {
    ScopedEnv path("PATH", bin.path.string());
    CHECK_THROWS_WITH(write_report(out.path), Catch::Contains("gnuplot not found") &&
                                                  Catch::Contains("apt-get install gnuplot-nox"));
    CHECK(!fs::exists(out.path / "report.html"));
  }

  SECTION("gnuplot fails: its message is reported, the previous report stays") {
    const fs::path fake = bin.path / "gnuplot";
    std::ofstream(fake) << "#!/bin/sh\necho 'report.gp, line 7: undefined variable: boom' >&2\n"
                           "exit 1\n";
    fs::permissions(fake, fs::perms::owner_all);
    std::ofstream(out.path / "report.html") << "previous";
    ReportOptions o;
    o.gnuplot = fake.string();
    CHECK_THROWS_WITH(write_report(out.path, o),
                      Catch::Contains("exit status 1") && Catch::Contains("undefined variable: boom"));
    CHECK(read_text(out.path / "report.html") == "previous");
  }

  SECTION("gnuplot hangs: it is stopped at the timeout") {
    const fs::path fake = bin.path / "gnuplot";
    std::ofstream(fake) << "#!/bin/sh\nexec sleep 30\n";
    fs::permissions(fake, fs::perms::owner_all);
    ReportOptions o;
    o.gnuplot = fake.string();
    o.gnuplot_timeout_s = 0.3;
    CHECK_THROWS_WITH(write_report(out.path, o), Catch::Contains("did not finish within 0.3 s"));
    CHECK(!fs::exists(out.path / "report.html"));
  }
  CHECK(tmp.no_scratch_left());
}

TEST_CASE("reports drawn by a kept gnuplot are the reports drawn by their own") {
  PrivateTmp tmp;
  TempDir out, bin;
  write_fit(out.path);
  // gnuplot, counting its starts.
  const fs::path counting = bin.path / "gnuplot";
  std::ofstream(counting) << "#!/bin/sh\necho started >> '" << (bin.path / "starts").string()
                          << "'\nexec gnuplot \"$@\"\n";
  fs::permissions(counting, fs::perms::owner_all);
  const auto starts = [&] { return std::count(std::istreambuf_iterator<char>(*std::make_unique<std::ifstream>(bin.path / "starts")), {}, '\n'); };
  ReportOptions o;
  o.record = &bench_record();
  o.gnuplot = counting.string();
  write_report(out.path, o);
  const std::string alone = read_text(out.path / "report.html");
  REQUIRE(starts() == 1);
  std::string kept, again;
  {
    const ReportGnuplots gnuplots(1, counting.string());
    REQUIRE(gnuplots.active());
    write_report(out.path, o);
    kept = read_text(out.path / "report.html");
    write_report(out.path, o);
    again = read_text(out.path / "report.html");
  }
  CHECK(starts() == 2);  // one for both reports
  const std::regex scratch("mrid-report-[0-9A-Za-z-]+");
  REQUIRE(alone.size() > 100000);
  CHECK(std::regex_replace(kept, scratch, "S") == std::regex_replace(alone, scratch, "S"));
  CHECK(std::regex_replace(again, scratch, "S") == std::regex_replace(alone, scratch, "S"));
  // Another executable than the kept one's starts its own.
  {
    const ReportGnuplots gnuplots(1, "gnuplot");
    write_report(out.path, o);
  }
  CHECK(starts() == 3);
  CHECK(tmp.no_scratch_left());
}

TEST_CASE("inlined figures keep every element but empty groups") {
  const std::string svg =
      "<?xml version=\"1.0\"?>\n<svg width=\"10\">\n<g fill=\"none\" stroke=\"rgb( 68,  68,  68)\">\n</g>\n"
      "<g id=\"a\">\n<path d=\"M0\"/>\n</g>\n<g stroke=\"red\"/>\n<g class=\"outer\">\n<g class=\"inner\">  \n</g>\n</g>\n"
      "<text>g</text>\n</svg>\n";
  const std::string out = report_internal::inline_svg(svg, "f1_", "fig.svg");
  CHECK(out.find("rgb( 68") == std::string::npos);      // the empty group is gone
  CHECK(out.find("inner") == std::string::npos);
  CHECK(out.find("<path d=\"M0\"/>") != std::string::npos);  // a group with content stays
  CHECK(out.find("id=\"f1_a\"") != std::string::npos);
  CHECK(out.find("<g stroke=\"red\"/>") != std::string::npos);  // self-closing: not an open group
  CHECK(out.find("class=\"outer\"") != std::string::npos);     // emptied only by its child: kept
  CHECK(out.find("<text>g</text>") != std::string::npos);
}

TEST_CASE("a kept gnuplot reports a script's error, serves the next, and is dropped once stopped") {
  TempDir dir;
  report_internal::GnuplotPool pool(1, "gnuplot", dir.path);
  report_internal::GnuplotOptions o;
  const auto script = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir.path / name) << text;
    return dir.path / name;
  };
  const fs::path svg = dir.path / "ok.svg";
  const fs::path good = script("good.gp", "reset session\nset terminal svg\nset output '" + svg.string() +
                                              "'\nplot sin(x)\n");
  CHECK_THROWS_WITH(pool.try_run(script("bad.gp", "reset session\nplot boom(x)\n"), o),
                    Catch::Contains("failed") && Catch::Contains("undefined function: boom"));
  REQUIRE(pool.try_run(good, o));
  CHECK(read_text(svg).find("</svg>") != std::string::npos);  // complete: its output was closed
  o.timeout_s = 0.3;
  CHECK_THROWS_WITH(pool.try_run(script("hang.gp", "pause 30\n"), o), Catch::Contains("did not finish within 0.3 s"));
  CHECK_FALSE(pool.try_run(good, o));  // stopped: the caller starts its own gnuplot
  o.executable = "/bin/false";
  CHECK_FALSE(pool.try_run(good, o));
}

TEST_CASE("long spans are thinned to the point budget") {
  using report_internal::envelope_indices;
  using report_internal::thinned_indices;
  CHECK(thinned_indices(100, 2000).size() == 100);
  CHECK(thinned_indices(5000, 2000).size() <= 2000);
  CHECK(thinned_indices(5000, 2000).size() >= 1000);
  // The envelope keeps the extremes a stride would skip.
  Eigen::VectorXd y = Eigen::VectorXd::Zero(10001);
  y[4321] = 7.0;
  y[777] = -3.0;
  const auto idx = envelope_indices(y, 100);
  CHECK(idx.size() <= 100);
  CHECK(std::count(idx.begin(), idx.end(), 4321) == 1);
  CHECK(std::count(idx.begin(), idx.end(), 777) == 1);
  CHECK(std::is_sorted(idx.begin(), idx.end()));
}

TEST_CASE("mrid report CLI writes the page") {
  PrivateTmp tmp;
  TempDir out;
  write_fit(out.path);
  const std::string cmd = std::string("'") + MRID_BINARY + "' report '" + out.path.string() +
                          "' > '" + (out.path / "stdout.txt").string() + "' 2>&1";
  REQUIRE(std::system(cmd.c_str()) == 0);
  CHECK(fs::exists(out.path / "report.html"));
  CHECK(read_text(out.path / "stdout.txt").find("report.html") != std::string::npos);
}

namespace {

// A hysteresis-like loop: x = 4 sin φ, F = 300 tanh(3 cos φ) + 20 x, with
// `cycles` cycles of `per_cycle` samples, the k-th cycle shifted by
// shift_n·k newtons.
std::pair<Eigen::VectorXd, Eigen::VectorXd> loop_samples(int cycles, int per_cycle, double shift_n) {
  const Eigen::Index n = static_cast<Eigen::Index>(cycles) * per_cycle;
  Eigen::VectorXd x(n), f(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const double phi = 2.0 * M_PI * static_cast<double>(k) / per_cycle;
    x[k] = 4.0 * std::sin(phi);
    f[k] = 300.0 * std::tanh(3.0 * std::cos(phi)) + 20.0 * x[k] + shift_n * static_cast<double>(k / per_cycle);
  }
  return {x, f};
}

std::size_t kept_count(const std::vector<std::vector<Eigen::Index>>& lines) {
  std::size_t n = 0;
  for (const auto& l : lines) n += l.size();
  return n;
}

// Distance in pixels from (px, py) to the segment a–b.
double to_segment(double px, double py, double ax, double ay, double bx, double by) {
  const double dx = bx - ax, dy = by - ay, len2 = dx * dx + dy * dy;
  const double u = len2 > 0 ? std::clamp(((px - ax) * dx + (py - ay) * dy) / len2, 0.0, 1.0) : 0.0;
  return std::hypot(px - (ax + u * dx), py - (ay + u * dy));
}

}  // namespace

TEST_CASE("loops are drawn at the figure's resolution: retraced cycles once, no chords, extremes kept") {
  constexpr int kW = 400, kH = 300;
  const auto [x, f] = loop_samples(9, 20000, 0.0);
  const auto one = report_internal::visible_polylines(x.head(20000), f.head(20000), kW, kH);
  const auto nine = report_internal::visible_polylines(x, f, kW, kH);
  // A dense cycle keeps at most one sample per pixel its path enters, and a
  // path enters at most one pixel per pixel edge it crosses (its length in
  // |Δx| + |Δy| pixels, plus one); nine
  // identical cycles add almost nothing (the first step of each later cycle
  // may land on a pixel boundary).
  const double sx = kW / (x.maxCoeff() - x.minCoeff()), sy = kH / (f.maxCoeff() - f.minCoeff());
  double path_px = 0.0;
  for (Eigen::Index k = 1; k < 20000; ++k)
    path_px += std::abs(x[k] - x[k - 1]) * sx + std::abs(f[k] - f[k - 1]) * sy;
  CHECK(kept_count(one) <= path_px + 8);  // + the forced extremes and their line starts
  CHECK(kept_count(one) < 20000 / 4);
  CHECK(kept_count(nine) < kept_count(one) + 9 * 4);
  // No chord: each drawn segment replaces only samples within a pixel of it.
  double worst_chord = 0.0;
  for (const auto& line : nine)
    for (std::size_t k = 1; k < line.size(); ++k) {
      REQUIRE(line[k] > line[k - 1]);
      for (Eigen::Index j = line[k - 1] + 1; j < line[k]; ++j)
        worst_chord = std::max(worst_chord, to_segment(x[j] * sx, f[j] * sy, x[line[k - 1]] * sx, f[line[k - 1]] * sy,
                                                       x[line[k]] * sx, f[line[k]] * sy));
    }
  CHECK(worst_chord <= 1.0);
  std::set<Eigen::Index> kept;
  for (const auto& line : nine) kept.insert(line.begin(), line.end());
  Eigen::Index i = 0;
  for (const Eigen::VectorXd* v : {&x, &f}) {
    v->minCoeff(&i);
    CHECK(kept.count(i) == 1);
    v->maxCoeff(&i);
    CHECK(kept.count(i) == 1);
  }
  // Every sample lies within a pixel of the drawn curve.
  double worst = 0.0;
  for (Eigen::Index k = 0; k < x.size(); k += 97) {
    double best = 1e300;
    for (const auto& line : nine)
      for (std::size_t j = 0; j + 1 < line.size(); ++j)
        best = std::min(best, to_segment(x[k] * sx, f[k] * sy, x[line[j]] * sx, f[line[j]] * sy,
                                         x[line[j + 1]] * sx, f[line[j + 1]] * sy));
    worst = std::max(worst, best);
  }
  CHECK(worst <= 1.5);  // a pixel's diagonal: the cell a sample shares with a drawn step
}

TEST_CASE("loops that do not retrace one another are all drawn") {
  // Each cycle 30 N above the last: ~10 pixels apart at this scale.
  const auto [x, f] = loop_samples(4, 2000, 30.0);
  const auto one = report_internal::visible_polylines(x.head(2000), f.head(2000), 400, 300);
  const auto four = report_internal::visible_polylines(x, f, 400, 300);
  CHECK(kept_count(four) > 3 * kept_count(one));
  // Sparse samples (each step several pixels long) are all kept.
  const auto [xs, fs] = loop_samples(1, 60, 0.0);
  CHECK(kept_count(report_internal::visible_polylines(xs, fs, 400, 300)) == 60);
}

// The cut-off is chosen per run (9 × its stroke frequency) and the sample
// rate is each file's: the header may state one value only when every run
// has it, and the runs table states each run's.
TEST_CASE("the report states each run's cut-off and sample rate, the header a value only all runs share") {
  PrivateTmp tmp;
  const FitRecord& bench = bench_record();
  const std::string cutoff = fmt("%.4g", bench.summary.runs[0].cutoff_hz);
  {
    TempDir out;
    write_fit(out.path);
    write_report(out.path);
    const std::string html = read_text(out.path / "report.html");
    CHECK(count(html, "Butterworth low-pass at " + cutoff + " Hz, zero-phase") == 1);
    CHECK(count(html, "<td>Sample rate</td><td>800 Hz</td>") == 1);
    CHECK(count(html, "differs per run") == 0);
    CHECK(count(html, "<th>sample rate [Hz]</th><th>cut-off [Hz]</th>") == 1);
    CHECK(count(html, "<td>800</td><td>" + cutoff + "</td>") == kBenchRuns);
    CHECK(count(html, "<th>segment</th>") == 0);  // no run is one of several acquisitions
  }
  // As a fit of several strokes (or rigs) records them.
  FitRecord record = bench;
  for (std::size_t i = 0; i < 4; ++i) record.summary.runs[i].cutoff_hz = 18.25;
  record.summary.runs[11].sample_rate_hz = 1000;
  TempDir out;
  write_fit(out.path, record);
  write_report(out.path);
  const std::string html = read_text(out.path / "report.html");
  CHECK(count(html, "Butterworth low-pass at") == 0);
  CHECK(count(html, "Butterworth low-pass, cut-off 18.25 … " + cutoff +
                        " Hz, differs per run (see <a href=\"#windows\">Fitted windows</a>)") == 1);
  CHECK(count(html, "<td>Sample rate</td><td>800 … 1000 Hz, differs per run") == 1);
  CHECK(count(html, "<td>800</td><td>18.25</td>") == 4);
  CHECK(count(html, "<td>800</td><td>" + cutoff + "</td>") == kBenchRuns - 5);
  CHECK(count(html, "<td>1000</td><td>" + cutoff + "</td>") == 1);
}
