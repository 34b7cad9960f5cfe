// The table builder: forward grids against independently simulated steady
// loops, inverse grids against the model, round trips through the lookup API,
// the data method against noise-free truth, and every output format.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <vector>

#include "fit/fit_json.h"
#include "fit_test_support.h"
#include "io/mat.h"
#include "report/truth_compare.h"
#include "tables/lookup.h"
#include "tables/tables.h"

namespace fs = std::filesystem;
using namespace mrid;

namespace {

// The thesis truth (NOTES.md) as a current-dependent model.
CurrentModel truth_model() { return truth_current_model(); }

// The same with the shape's A and c0 varying with current as mrid's joint
// model lets them (A from 31.7 at 0 A to 19 at 1.1 A; c0 from 2.3 to 3.4):
// one steady loop per grid current, the inverse linear in I between them.
CurrentModel varying_model() {
  CurrentModel m = truth_current_model();
  m.log_A.coefficients = {std::log(m.shape.A), -0.45, -0.02, 0.0};
  m.c0_poly.coefficients = {m.c0, 1.0, 0.0, 0.0};
  return m;
}

const Stroke kBench{4.0, 4.0};

// Force of a branch of an independently simulated steady loop at velocity v:
// linear interpolation between the two loop samples that bracket v on that
// branch (accelerating: phase in (π, 2π), where v rises monotonically;
// decelerating: phase in [0, π], where it falls).
double loop_branch_force(const SteadyLoop& loop, double v, bool accelerating) {
  const Eigen::Index n = loop.v_mm_s.size();
  for (Eigen::Index k = 0; k < n; ++k) {
    const Eigen::Index k1 = (k + 1) % n;
    const bool on_branch = accelerating ? (loop.a_mm_s2[k] > 0 && loop.a_mm_s2[k1] > 0)
                                        : (loop.a_mm_s2[k] <= 0 && loop.a_mm_s2[k1] <= 0);
    const double v0 = loop.v_mm_s[k], v1 = loop.v_mm_s[k1];
    if (!on_branch || (v - v0) * (v - v1) > 0 || v0 == v1) continue;
    const double w = (v - v0) / (v1 - v0);
    return (1 - w) * loop.force_n[k] + w * loop.force_n[k1];
  }
  FAIL("velocity " << v << " not on the loop's branch");
  return 0;
}

// The provenance write_tables records for tables of model `m` at the bench stroke.
TableProvenance bench_provenance(const CurrentModel& m) {
  TableProvenance p;
  p.model = table_model_json(m);
  p.stroke = kBench;
  return p;
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("mrid_test_tables_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

int run(const std::string& cmd) { return std::system((cmd + " >/dev/null 2>&1").c_str()); }

bool all_finite(const Grid& g) {
  return std::all_of(g.values.begin(), g.values.end(), [](double v) { return std::isfinite(v); });
}

}  // namespace

TEST_CASE("axis ranges: defaults are the seed's grids, bad ranges are rejected") {
  const TableOptions o;
  CHECK(axis_values(o.velocity_mm_s, "velocity").size() == 196);
  CHECK(axis_values(o.current_a, "current").size() == 111);
  CHECK(axis_values(o.force_n, "force").size() == 103);
  CHECK(axis_values(o.current_a, "current")[7] == 0.07);
  CHECK_THROWS_WITH(axis_values({0, 1, 0.3}, "current"), Catch::Contains("whole number of steps"));
  CHECK_THROWS_WITH(axis_values({0, 1, 0}, "force"), Catch::Contains("'force'"));
  CHECK_THROWS_WITH(axis_values({1, 0, 0.1}, "velocity"), Catch::Contains("max must exceed min"));
}

TEST_CASE("solve_current: smallest root of a non-monotone force, else the closest force") {
  // F(I) = 100·(I − 0.5)² on [0, 1.1]: minimum 0 at 0.5, F(0) = 25, F(1.1) = 36.
  const auto F = [](double I) { return 100 * (I - 0.5) * (I - 0.5); };
  const std::vector<double> breaks{0.0, 0.5, 1.1};
  const InverseResult two_roots = solve_current(F, breaks, 1.0);  // I = 0.4 and 0.6
  CHECK(two_roots.current_a == Approx(0.4).margin(1e-12));
  CHECK(two_roots.saturation == kAchieved);
  const InverseResult below = solve_current(F, breaks, -5.0);  // closest is the minimum
  CHECK(below.current_a == Approx(0.5).margin(1e-12));
  CHECK(below.saturation == kBelowAchievable);
  const InverseResult above = solve_current(F, breaks, 50.0);
  CHECK(above.current_a == 1.1);
  CHECK(above.saturation == kAboveAchievable);
  CHECK(solve_current(F, breaks, 30.0).current_a == Approx(0.5 + std::sqrt(0.3)).margin(1e-12));
}

TEST_CASE("forward grids are within 1 N of independently simulated steady loops") {
  const bool varying = GENERATE(false, true);
  INFO((varying ? "shape and c0 varying with current" : "shared shape"));
  const CurrentModel m = varying ? varying_model() : truth_model();
  if (varying) REQUIRE(m.at(1.1).A < 0.7 * m.at(0.0).A);
  const TableSet t = build_tables(m, kBench, {});
  REQUIRE(t.force_accel_n.rows == 111);
  REQUIRE(t.force_accel_n.cols == 196);
  CHECK(all_finite(t.force_accel_n));
  CHECK(all_finite(t.force_decel_n));
  double worst = 0.0;
  for (std::size_t i = 0; i < t.current_a.size(); i += 10) {
    // 20000 samples per cycle: linear interpolation of the loop at the grid
    // velocity is then accurate to ~0.01 N except within ~0.2 mm/s of the
    // turning points; the 1 N tolerance is the issue's and leaves room for
    // that and for the two integrations' different phase grids.
    const SteadyLoop loop = steady_state_loop(m.at(t.current_a[i]), kBench, 20000);
    for (std::size_t j = 0; j < t.velocity_mm_s.size(); ++j)
      for (bool acc : {true, false}) {
        const double ref = loop_branch_force(loop, t.velocity_mm_s[j], acc);
        const double got = (acc ? t.force_accel_n : t.force_decel_n)(i, j);
        worst = std::max(worst, std::abs(got - ref));
      }
  }
  INFO("largest forward error against the steady loop: " << worst << " N");
  CHECK(worst < 1.0);
  WARN("forward grid vs independent steady loop: max |error| = " << worst << " N");
}

TEST_CASE("inverse grids: exact where achievable, the closest achievable force elsewhere, no NaN") {
  const CurrentModel m = truth_model();
  const TableSet t = build_tables(m, kBench, {});
  const BranchStates s = steady_branch_states(m.shape, kBench, t.velocity_mm_s);
  std::size_t achieved = 0, saturated = 0;
  for (bool acc : {true, false}) {
    const Grid& inv = acc ? t.current_accel_a : t.current_decel_a;
    const auto& sat = acc ? t.current_accel_saturation : t.current_decel_saturation;
    CHECK(all_finite(inv));
    for (std::size_t j = 0; j < t.velocity_mm_s.size(); ++j) {
      const double v = t.velocity_mm_s[j];
      const double x = acc ? s.x_accel_mm[j] : s.x_decel_mm[j];
      const double z = acc ? s.z_accel[j] : s.z_decel[j];
      const auto F = [&](double I) { return bouc_wen_force(m.at(I), x, v, z); };
      // Dense scan for the closest achievable force (10001 points: the force
      // changes < 0.02 N between them, the tolerance below), evaluated once
      // per velocity and branch rather than once per demanded force.
      std::vector<double> scan(10001);
      for (int q = 0; q <= 10000; ++q) scan[static_cast<std::size_t>(q)] = F(1.1 * q / 10000);
      for (std::size_t k = 0; k < t.force_n.size(); ++k) {
        const double target = t.force_n[k], I = inv(j, k);
        REQUIRE(I >= 0.0);
        REQUIRE(I <= 1.1);
        double closest = INFINITY;
        for (double f : scan) closest = std::min(closest, std::abs(f - target));
        if (sat(j, k) == kAchieved) {
          ++achieved;
          CHECK(std::abs(F(I) - target) < 1e-6);  // a root, to bisection precision
        } else {
          ++saturated;
          CHECK(std::abs(F(I) - target) <= closest + 1e-9);
          CHECK(closest > 0.0);
          CHECK((sat(j, k) == kBelowAchievable) == (F(I) > target));
        }
      }
    }
  }
  CHECK(achieved > 1000);
  CHECK(saturated > 1000);
  // Positive velocity, a large negative demand (wrong sign): 0 A, not I_max.
  const std::size_t j80 = 176, kneg = 0;  // v = 80 mm/s, F = −540 N
  REQUIRE(t.velocity_mm_s[j80] == 80.0);
  CHECK(t.current_accel_a(j80, kneg) == 0.0);
  CHECK(t.current_decel_a(j80, kneg) == 0.0);
  CHECK(t.current_accel_a(j80, t.force_n.size() - 1) == 1.1);  // 480 N: beyond the 1.1 A force
}

TEST_CASE("round trip force(v, current(F, v)) at grid nodes and random off-grid points") {
  const bool varying = GENERATE(false, true);
  INFO((varying ? "shape and c0 varying with current" : "shared shape"));
  const TableSet t = build_tables(varying ? varying_model() : truth_model(), kBench, {});
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uv(-96, 99), uf(-540, 480);
  double worst_achieved = 0.0, worst_closest = 0.0;
  const auto check_point = [&](double v, double F, bool acc) {
    double lo = INFINITY, hi = -INFINITY;
    for (double I : t.current_a) {
      lo = std::min(lo, t.force(v, I, acc));
      hi = std::max(hi, t.force(v, I, acc));
    }
    const double back = t.force(v, t.current(F, v, acc), acc);
    if (F >= lo && F <= hi)
      worst_achieved = std::max(worst_achieved, std::abs(back - F));
    else
      worst_closest = std::max(worst_closest, std::abs(back - std::clamp(F, lo, hi)));
  };
  for (bool acc : {true, false}) {
    for (double v : t.velocity_mm_s)
      for (double F : t.force_n) check_point(v, F, acc);
    for (int n = 0; n < 20000; ++n) check_point(uv(rng), uf(rng), acc);
  }
  // 1 N (the issue's tolerance). Bilinear interpolation of the inverse grid
  // inside the achievable region errs by curvature·h²/8: I(F) over 10 N steps
  // (|I''| ≈ 1e-3 A/N², ≈ 35 N/A) gives ≈ 0.4 N, I(v) over 1 mm/s ≈ 0.2 N;
  // cells at the saturation edge are inverted exactly.
  INFO("achievable: " << worst_achieved << " N, unachievable: " << worst_closest << " N");
  CHECK(worst_achieved < 1.0);
  CHECK(worst_closest < 1.0);
  WARN("round trip: max |F - force(v, current(F, v))| = " << worst_achieved
                                                          << " N (achievable), " << worst_closest
                                                          << " N from the closest achievable force");
}

TEST_CASE("forward grids from noise-free measured runs are within 5 N of the truth for |v| <= 90") {
  const CurrentModel m = truth_model();
  std::vector<ConditionedRun> runs;
  for (int r = 0; r <= 11; ++r) {
    const double I = 0.1 * r;
    runs.push_back(testing::synthetic_run(m.at(I), I, 0.0, 1, 800.0, 2.5, kBench));
  }
  TableOptions o;
  o.from_data = true;
  const TableSet data = build_tables_from_data(runs, o);
  const TableSet model = build_tables(m, kBench, o);
  CHECK(data.source == "data");
  double worst = 0.0;
  for (std::size_t i = 0; i < data.current_a.size(); ++i)
    for (std::size_t j = 0; j < data.velocity_mm_s.size(); ++j) {
      if (std::abs(data.velocity_mm_s[j]) > 90) continue;
      worst = std::max(worst, std::abs(data.force_accel_n(i, j) - model.force_accel_n(i, j)));
      worst = std::max(worst, std::abs(data.force_decel_n(i, j) - model.force_decel_n(i, j)));
    }
  // 5 N (the issue's): 800 Hz samples, linear in time between them, near the
  // velocity reversals where z swings fastest, plus linear interpolation over
  // the 0.1 A run spacing (≈ 0.05 N for this α(I)).
  INFO("data vs truth: " << worst << " N");
  CHECK(worst < 5.0);
  WARN("data-method forward grid vs truth (|v| <= 90): max |error| = " << worst << " N");
  CHECK(all_finite(data.current_accel_a));
  CHECK(all_finite(data.current_decel_a));
}

TEST_CASE("beyond the stroke's peak velocity cells hold the peak value and are flagged") {
  TableOptions o;
  o.velocity_mm_s = {-120, 120, 1};
  const TableSet t = build_tables(truth_model(), kBench, o);  // peak ≈ 100.5 mm/s
  const std::size_t j110 = 230, j119 = 239;
  REQUIRE(t.velocity_mm_s[j110] == 110.0);
  CHECK(t.force_accel_flags(5, j110) == kBeyondPeakVelocity);
  CHECK(t.force_accel_flags(5, 120) == kForwardExact);  // v = 0
  CHECK(t.force_decel_n(5, j110) == t.force_decel_n(5, j119));
}

TEST_CASE("write_tables: MATLAB layout, tables.json round trip, CSV, C header") {
  const CurrentModel m = truth_model();
  const TableSet t = build_tables(m, kBench, {});
  const fs::path dir = fresh_dir("write");
  const TableProvenance p = bench_provenance(m);
  write_tables(dir, t, p);
  for (const auto& name : table_file_names()) CHECK(fs::exists(dir / name));
  // No staged or temporary file (hidden names) left behind.
  for (const auto& e : fs::directory_iterator(dir))
    CHECK(e.path().filename().string().rfind(".", 0) != 0);

  const Eigen::MatrixXd vq = read_mat_matrix(dir / "DataLookup.mat", "vq");
  const Eigen::MatrixXd iq = read_mat_matrix(dir / "DataLookup.mat", "iq");
  const Eigen::MatrixXd Fqa = read_mat_matrix(dir / "DataLookup.mat", "Fqa");
  CHECK(vq.rows() == 111);
  CHECK(vq.cols() == 196);
  CHECK(vq(3, 0) == -96.0);
  CHECK(vq(3, 195) == 99.0);
  CHECK(iq(110, 4) == 1.1);
  CHECK(iq(0, 4) == 0.0);
  CHECK(Fqa(37, 150) == t.force_accel_n(37, 150));
  CHECK(read_mat_matrix(dir / "DataLookup.mat", "Fqd")(2, 3) == t.force_decel_n(2, 3));
  const Eigen::MatrixXd Fia = read_mat_matrix(dir / "CurrentLookup.mat", "Fia");
  const Eigen::MatrixXd via = read_mat_matrix(dir / "CurrentLookup.mat", "via");
  const Eigen::MatrixXd Ia = read_mat_matrix(dir / "CurrentLookup.mat", "Ia");
  CHECK(Fia.rows() == 1);
  CHECK(Fia.cols() == 103);
  CHECK(via.rows() == 196);
  CHECK(via.cols() == 1);
  CHECK(Ia.rows() == 196);
  CHECK(Ia.cols() == 103);
  CHECK(Ia(100, 60) == t.current_accel_a(100, 60));
  CHECK(read_mat_matrix(dir / "CurrentLookup.mat", "Id")(9, 8) == t.current_decel_a(9, 8));
  CHECK(read_mat_matrix(dir / "CurrentLookup.mat", "vid").rows() == 196);
  CHECK(read_mat_matrix(dir / "CurrentLookup.mat", "Fid").cols() == 103);

  const TableSet back = load_table_set(dir);
  CHECK(back.velocity_mm_s == t.velocity_mm_s);
  CHECK(back.current_a == t.current_a);
  CHECK(back.force_n == t.force_n);
  CHECK(back.force_accel_n.values == t.force_accel_n.values);
  CHECK(back.current_decel_a.values == t.current_decel_a.values);
  CHECK(back.current_accel_saturation.values == t.current_accel_saturation.values);
  CHECK(back.force(12.3, 0.456, true) == t.force(12.3, 0.456, true));

  const std::string csv = read_text(dir / "force_accel.csv");
  CHECK(csv.find("current_A,velocity_mm_s,force_N,flags\n") != std::string::npos);
  CHECK(read_text(dir / "current_decel.csv").find("velocity_mm_s,force_N,current_A,saturation\n") !=
        std::string::npos);

  const fs::path h = dir / "mrid_tables.h";
  CHECK(run("cc -std=c99 -pedantic -Wall -Wextra -Werror -fsyntax-only -x c " + h.string()) == 0);
  CHECK(run("c++ -std=c++17 -Wall -Wextra -Werror -fsyntax-only -x c++ " + h.string()) == 0);
  CHECK(read_text(h).find("#define MRID_TABLES_N_VELOCITY 196") != std::string::npos);
}

// The new files wait under hidden names in the output folder until all are
// written; one that cannot be put in place must name itself, put back the
// previous versions of those put in place before it, and leave none of the
// hidden names behind.
TEST_CASE("write_tables: a table that cannot be put in place is named, and the previous tables stay") {
  const CurrentModel m = truth_model();
  const TableSet t = build_tables(m, kBench, {});
  const fs::path dir = fresh_dir("blocked");
  const TableProvenance p = bench_provenance(m);
  write_tables(dir, t, p);
  std::map<std::string, std::string> before;
  for (const std::string& name : table_file_names()) before[name] = read_text(dir / name);
  TableSet changed = t;
  changed.force_accel_n.values[0] += 1.0;  // every file but the inverse CSVs differs
  changed.current_decel_a.values[0] = 0.5;
  for (const char* blocked : {"current_decel.csv", "mrid_tables.h"}) {
    INFO(blocked << " blocked (put in place last, first)");
    fs::remove(dir / blocked);
    fs::create_directories(dir / blocked / "occupied");
    CHECK_THROWS_WITH(write_tables(dir, changed, p),
                      Catch::Contains((dir / blocked).string()) && Catch::Contains("cannot move"));
    for (const auto& e : fs::directory_iterator(dir)) CHECK(e.path().filename().string().rfind(".", 0) != 0);
    CHECK(fs::is_directory(dir / blocked / "occupied"));
    for (const std::string& name : table_file_names())
      if (name != blocked) CHECK(read_text(dir / name) == before[name]);
    fs::remove_all(dir / blocked);
    std::ofstream(dir / blocked, std::ios::binary) << before[blocked];
  }
  CHECK(load_table_set(dir).velocity_mm_s.size() == 196);
}

TEST_CASE("load_table_set names the file and key of a malformed tables.json") {
  const fs::path dir = fresh_dir("bad");
  std::ofstream(dir / "tables.json") << R"({"axes": {"velocity_mm_s": [0, 1], "current_a": [0, 1]}})";
  CHECK_THROWS_WITH(load_table_set(dir), Catch::Contains("tables.json") &&
                                             Catch::Contains("axes.force_n"));
  CHECK_THROWS_WITH(load_table_set(dir / "missing.json"), Catch::Contains("missing.json"));
}

TEST_CASE("mrid tables CLI: writes every file, warns beyond fitted currents, writes nothing on error") {
  const fs::path dir = fresh_dir("cli");
  FitRecord rec;
  rec.tool_version = "test";
  rec.stroke = kBench;
  rec.summary.joint.model = truth_model();
  for (int r = 0; r <= 10; ++r) {
    RunFit f;
    f.current_a = 0.1 * r;  // fitted up to 1.0 A: the default 1.1 A range goes beyond
    f.file = "run.mat";
    rec.summary.runs.push_back(f);
  }
  write_fit_json(dir / "fit.json", rec);
  const std::string mrid = MRID_BINARY;
  CHECK(run(mrid + " tables " + (dir / "fit.json").string() + " -o " + (dir / "out").string() + " --thesis-grid") == 0);
  for (const auto& name : table_file_names()) CHECK(fs::exists(dir / "out" / name));
  const TableSet t = load_table_set(dir / "out");
  REQUIRE(t.warnings.size() == 1);
  CHECK(t.warnings[0].find("fitted runs") != std::string::npos);
  CHECK((t.force_accel_flags(110, 50) & kOutsideRunCurrents) != 0);
  CHECK((t.force_accel_flags(100, 50) & kOutsideRunCurrents) == 0);

  CHECK(run(mrid + " tables " + (dir / "fit.json").string() + " -o " + (dir / "bad").string() +
            " --v-step 0.7 --thesis-grid") == 2 * 256);
  CHECK(!fs::exists(dir / "bad" / "tables.json"));
  CHECK(run(mrid + " tables " + (dir / "fit.json").string() + " -o " + (dir / "small").string() +
            " --i-max 1.0 --i-step 0.1 --f-min -100 --f-max 100 --f-step 50") == 0);
  // --from-data reloads the campaign recorded in fit.json (the synthetic bench
  // fixture) and conditions it as recorded.
  rec.campaign_source = fs::path(MRID_SOURCE_DIR) / "fixtures" / "bench";
  write_fit_json(dir / "fit_data.json", rec);
  CHECK(run(mrid + " tables " + (dir / "fit_data.json").string() + " -o " +
            (dir / "data").string() + " --from-data") == 0);
  const TableSet data = load_table_set(dir / "data");
  CHECK(data.source == "data");
  CHECK(data.warnings.empty());  // the fixture has runs from 0 to 1.1 A
  // Loose bound: a smoke test of the CLI path, not of accuracy (that is the
  // noise-free test above); this fixture has 3.3 N force noise and its 36 Hz
  // low-pass rounds the loop, and data-vs-model differences measured 16 N RMS.
  CHECK(std::abs(data.force(50, 0.5, true) - t.force(50, 0.5, true)) < 30.0);

  const TableSet small = load_table_set(dir / "small");
  CHECK(small.current_a.size() == 11);
  CHECK(small.force_n.size() == 5);
  // Within the fitted currents, but the ±100 N axis asked for is narrower
  // than the model's forces: that, and only that, is said.
  REQUIRE(small.warnings.size() == 1);
  CHECK_THAT(small.warnings[0], Catch::Contains("beyond the inverse grids' force axis (-100 … 100 N)") &&
                                    Catch::Contains("--f-min/--f-max"));
  // The bench stroke peaks at 100.5 mm/s: the thesis's 99 mm/s axis is not
  // worth a warning, a 50 mm/s one is.
  CHECK(run(mrid + " tables " + (dir / "fit.json").string() + " -o " + (dir / "slow").string() +
            " --v-min -50 --v-max 50 --i-max 1.0") == 0);
  const TableSet slow = load_table_set(dir / "slow");
  CAPTURE(slow.warnings);
  REQUIRE(slow.warnings.size() == 1);
  CHECK_THAT(slow.warnings[0], Catch::Contains("peak velocity 100.5 mm/s lies beyond the velocity axis (-50 … 50 mm/s)"));
}

TEST_CASE("the monotone-column inverse returns exactly what the general scan returns") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> step(0.0, 40.0), start(-300.0, 300.0);
  std::vector<double> I;
  for (int k = 0; k <= 110; ++k) I.push_back(0.01 * k);
  std::size_t compared = 0;
  for (int column = 0; column < 200; ++column) {
    std::vector<double> F{start(rng)};
    for (std::size_t k = 1; k < I.size(); ++k) F.push_back(F.back() + 1e-9 + step(rng));
    if (column % 2) std::reverse(F.begin(), F.end());
    const int monotone = mrid::lookup_detail::strict_monotonicity(F);
    REQUIRE(monotone == (column % 2 ? -1 : 1));
    // Targets beyond both ends, on the nodes themselves, and between them.
    std::vector<double> targets = {F.front() - 1.0, F.back() + 1.0, F.front(), F.back(), F[37]};
    for (int k = 0; k < 50; ++k) targets.push_back(F.front() + (F.back() - F.front()) * (k / 49.0));
    for (double target : targets) {
      const auto fast = mrid::lookup_detail::invert_strictly_monotone(I, F, target, monotone > 0);
      const auto scan = mrid::lookup_detail::invert_piecewise_linear(I, F, target);
      CHECK(fast.first == scan.first);
      CHECK(fast.second == scan.second);
      ++compared;
    }
  }
  CHECK(compared == 200 * 55);
  CHECK(mrid::lookup_detail::strict_monotonicity({1.0, 2.0, 2.0}) == 0);
}

TEST_CASE("round axes: the seed's ranges give the seed's steps, set members are kept") {
  const auto same = [](const AxisRange& a, const AxisRange& b) {
    CAPTURE(a.min, a.max, a.step, b.min, b.max, b.step);
    CHECK(a.min == Approx(b.min).margin(1e-12));
    CHECK(a.max == Approx(b.max).margin(1e-12));
    CHECK(a.step == Approx(b.step).margin(1e-12));
  };
  // The bench stroke's ±100.5 mm/s, the runs' 0 … 1.1 A, a force range inside −540 … 480 N.
  same(round_axis(-100.5, 100.5, {}, kMaxVelocitySteps), {-101, 101, 1});
  same(round_axis(0.0, 1.1, {}, kMaxCurrentSteps), {0, 1.1, 0.01});
  same(round_axis(-533.2, 471.9, {}, kMaxForceSteps), {-540, 480, 10});
  // The real damper's 10 mm / 2 Hz stroke and forces.
  same(round_axis(-122.8, 122.8, {}, kMaxVelocitySteps), {-123, 123, 1});
  same(round_axis(-1540.3, 1651.2, {}, kMaxForceSteps), {-1560, 1660, 20});
  // Set members stay; the others are rounded from them.
  same(round_axis(-122.8, 122.8, {.step = 5.0}, kMaxVelocitySteps), {-125, 125, 5});
  same(round_axis(-122.8, 122.8, {.min = -50.0}, kMaxVelocitySteps), {-50, 123, 1});
  same(round_axis(-122.8, 122.8, {.max = 100.0, .step = 3.0}, kMaxVelocitySteps), {-125, 100, 3});
  same(round_axis(0.0, 1.0, {.min = 0.0, .max = 2.0, .step = 0.5}, kMaxCurrentSteps), {0, 2, 0.5});
  for (const AxisRange& a : {round_axis(-1540.3, 1651.2, {}, kMaxForceSteps), round_axis(0.0, 0.7, {}, 128)})
    CHECK_NOTHROW(axis_values(a, "force"));
}

TEST_CASE("mrid tables: axes from the fit by default, --thesis-grid the seed's grids byte for byte") {
  const fs::path dir = fresh_dir("axes");
  FitRecord rec;
  rec.tool_version = "test";
  rec.stroke = kBench;
  rec.summary.joint.model = truth_model();
  for (int r = 0; r <= 10; ++r) rec.summary.runs.push_back({.current_a = 0.1 * r, .file = "run.mat"});
  write_fit_json(dir / "fit.json", rec);
  const std::string mrid = std::string(MRID_BINARY) + " tables " + (dir / "fit.json").string() + " -o ";
  REQUIRE(std::system((mrid + (dir / "fit").string() + " > " + (dir / "out.txt").string()).c_str()) == 0);
  const TableSet fit = load_table_set(dir / "fit");
  CHECK(fit.velocity_mm_s.front() == -101.0);  // the bench stroke peaks at 100.5 mm/s
  CHECK(fit.velocity_mm_s.back() == 101.0);
  CHECK(fit.current_a.front() == 0.0);  // the fitted runs' 0 … 1 A
  CHECK(fit.current_a.back() == 1.0);
  double f_lo = 1e300, f_hi = -1e300;
  for (const Grid* g : {&fit.force_accel_n, &fit.force_decel_n})
    for (double f : g->values) f_lo = std::min(f_lo, f), f_hi = std::max(f_hi, f);
  CHECK(fit.force_n.front() <= f_lo);
  CHECK(fit.force_n.back() >= f_hi);
  CHECK(fit.force_n.front() > f_lo - 10.0);  // one 10 N step at most
  CHECK(fit.force_n.back() < f_hi + 10.0);
  CHECK(fit.warnings.empty());
  const nlohmann::json j = nlohmann::json::parse(read_text(dir / "fit" / "tables.json"));
  CHECK(j["provenance"]["options"]["axes_from"] == "fit");
  CHECK(j["provenance"]["options"]["force_n"]["min"].get<double>() == fit.force_n.front());
  CHECK(j["saturated_fraction"]["both"].get<double>() == Approx(saturated_fraction(fit)));
  CHECK_THAT(read_text(dir / "out.txt"), Catch::Contains("saturated inverse cells: ") &&
                                           Catch::Contains("velocity -101 … 101 mm/s"));

  // --thesis-grid: the files the defaults wrote before, from the same axes in process.
  REQUIRE(run(mrid + (dir / "thesis").string() + " --thesis-grid") == 0);
  TableOptions o;
  o.stroke = kBench;
  TableProvenance p;
  p.fit_json = dir / "fit.json";
  p.model = table_model_json(rec);
  p.options = o;
  p.stroke = kBench;
  p.axes_from = "thesis grid";
  write_tables(dir / "in_process", build_tables(rec, o), p);
  for (const std::string& name : table_file_names()) {
    INFO(name);
    CHECK(read_text(dir / "thesis" / name) == read_text(dir / "in_process" / name));
  }
  CHECK(load_table_set(dir / "thesis").velocity_mm_s.size() == 196);

  // A bad axis: exit 2, the flags named, nothing written.
  for (const std::string& bad : {" --v-step 0", " --f-min 10 --f-max 0 --f-step 5"}) {
    INFO(bad);
    CHECK(std::system((mrid + (dir / "bad").string() + bad + " 2> " + (dir / "err.txt").string()).c_str()) == 2 * 256);
    CHECK_THAT(read_text(dir / "err.txt"), Catch::Contains(bad.find("--v") != std::string::npos ? "--v-step" : "--f-max"));
    CHECK_FALSE(fs::exists(dir / "bad" / "tables.json"));
  }
}
