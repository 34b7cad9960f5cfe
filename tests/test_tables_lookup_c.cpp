// The C99 lookup `mrid tables` writes (mrid_lookup.h) against the C++ lookup
// (TableSet::force / TableSet::current): on every cell, between cells and on
// 10^6 random queries, compiled as C99 with every warning an error — here
// through mrid_lookup_c99 (src/CMakeLists.txt, on doubles), and at test time
// by the C compiler on the float tables of a generated mrid_tables.h.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <unistd.h>

#include "io/mat.h"
#include "mrid_lookup_double.h"
#include "report/truth_compare.h"
#include "tables/controller_files.h"
#include "tables/tables.h"

namespace fs = std::filesystem;
using namespace mrid;

namespace {

mrid_lookup_tables c_tables(const TableSet& t) {
  return {t.velocity_mm_s.size(),         t.current_a.size(),           t.force_n.size(),
          t.velocity_mm_s.data(),         t.current_a.data(),           t.force_n.data(),
          t.force_accel_n.values.data(),  t.force_decel_n.values.data(), t.current_accel_a.values.data(),
          t.current_decel_a.values.data(), t.current_accel_saturation.values.data(),
          t.current_decel_saturation.values.data()};
}

// The saturation code of the C++ lookup's answer: 0 where it interpolates
// the inverse grid, else the code of its exact inversion of the column.
unsigned cpp_code(const TableSet& t, double f, double v, bool acc) {
  v = std::clamp(v, t.velocity_mm_s.front(), t.velocity_mm_s.back());
  const auto& sat = acc ? t.current_accel_saturation : t.current_decel_saturation;
  if (f >= t.force_n.front() && f <= t.force_n.back()) {
    const auto [j, u] = lookup_detail::locate(t.velocity_mm_s, v);
    const auto [k, w] = lookup_detail::locate(t.force_n, f);
    const std::size_t j1 = std::min(j + 1, sat.rows - 1), k1 = std::min(k + 1, sat.cols - 1);
    if (sat(j, k) == kAchieved && sat(j, k1) == kAchieved && sat(j1, k) == kAchieved && sat(j1, k1) == kAchieved)
      return kAchieved;
  }
  std::vector<double> column;
  for (double I : t.current_a) column.push_back(t.force(v, I, acc));
  return lookup_detail::invert_piecewise_linear(t.current_a, column, f).second;
}

struct Worst {
  double force = 0, current = 0;
  std::size_t queries = 0, codes_differ = 0;
};

void compare(const TableSet& t, const mrid_lookup_tables& c, double v, double I, double f, bool acc, Worst& w) {
  w.force = std::max(w.force, std::abs(mrid_c99_force(&c, v, I, acc) - t.force(v, I, acc)));
  unsigned code = 99;
  const double ci = mrid_c99_current(&c, f, v, acc, &code);
  w.current = std::max(w.current, std::abs(ci - t.current(f, v, acc)));
  w.codes_differ += code != cpp_code(t, f, v, acc);
  ++w.queries;
}

void check_against_cpp(const TableSet& t, const std::string& what) {
  INFO(what);
  const mrid_lookup_tables c = c_tables(t);
  const auto& V = t.velocity_mm_s;
  const auto& I = t.current_a;
  const auto& F = t.force_n;
  Worst w;
  // Every node and every cell's centre (forward: (v, I); inverse: (v, F)).
  for (bool acc : {true, false})
    for (std::size_t j = 0; j < V.size(); ++j)
      for (int half : {0, 1}) {
        if (half && j + 1 == V.size()) continue;
        const double v = half ? 0.5 * (V[j] + V[j + 1]) : V[j];
        for (std::size_t k = 0; k < std::max(I.size(), F.size()); ++k)
          for (int half2 : {0, 1}) {
            const std::size_t ki = std::min(k, I.size() - 1), kf = std::min(k, F.size() - 1);
            const double i = half2 && ki + 1 < I.size() ? 0.5 * (I[ki] + I[ki + 1]) : I[ki];
            const double f = half2 && kf + 1 < F.size() ? 0.5 * (F[kf] + F[kf + 1]) : F[kf];
            compare(t, c, v, i, f, acc, w);
          }
      }
  const std::size_t structured = w.queries;
  // Random queries, a tenth of each axis beyond both of its ends: clamping
  // and demands beyond the force axis too.
  std::mt19937_64 rng(20240611);
  const auto beyond = [&](const std::vector<double>& a) {
    const double pad = 0.1 * (a.back() - a.front());
    return std::uniform_real_distribution<double>(a.front() - pad, a.back() + pad);
  };
  auto rv = beyond(V), ri = beyond(I), rf = beyond(F);
  std::bernoulli_distribution branch(0.5);
  for (int q = 0; q < 1000000; ++q) compare(t, c, rv(rng), ri(rng), rf(rng), branch(rng), w);
  INFO(structured << " structured and 10^6 random queries; worst |ΔF| = " << w.force << " N, |ΔI| = " << w.current
                  << " A");
  // The bar. The C code repeats the C++ arithmetic step for step in
  // double, so the answers are the same doubles; 1e-9 leaves room only for
  // a compiler's contraction of a*b+c into one rounding (~1e-13 N).
  CHECK(w.force <= 1e-9);
  CHECK(w.current <= 1e-9);
  CHECK(w.codes_differ == 0);
  WARN(what << ": C vs C++ lookup, worst |dF| = " << w.force << " N, |dI| = " << w.current << " A over "
            << w.queries << " queries");
}

std::string slurp(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("mrid-lookup-c-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST_CASE("the C99 lookup is compiled as C99") { CHECK(mrid_c99_stdc_version() == 199901L); }

TEST_CASE("C99 lookup equals the C++ lookup: shared hysteresis shape (thesis truth), fitted axes") {
  const CurrentModel m = truth_current_model();
  FitRecord record;
  for (int k = 0; k <= 11; ++k) record.summary.runs.push_back({.current_a = 0.1 * k});
  TableOptions o;
  o.stroke = Stroke{4.0, 4.0};
  resolve_table_axes(record, *o.stroke, {}, o);
  check_against_cpp(build_tables(m, *o.stroke, o), "thesis truth");
}

TEST_CASE("C99 lookup equals the C++ lookup: varying shape, the seed's grid") {
  CurrentModel m = truth_current_model();
  m.log_A.coefficients = {std::log(m.shape.A), -0.45, -0.02, 0.0};
  m.c0_poly.coefficients = {m.c0, 1.0, 0.0, 0.0};
  check_against_cpp(build_tables(m, Stroke{4.0, 4.0}, {}), "varying shape");
}

TEST_CASE("mrid_tables.h with mrid_lookup.h compiles as strict C99 and looks up what the C++ lookup does") {
  const fs::path dir = fresh_dir("header");
  TableOptions o;  // coarse, to keep the C compile short
  o.velocity_mm_s = {-95.0, 95.0, 5.0};
  o.current_a = {0.0, 1.1, 0.1};
  o.force_n = {-540.0, 480.0, 60.0};
  const TableSet t = build_tables(truth_current_model(), Stroke{4.0, 4.0}, o);
  write_tables(dir, t, {});
  // The files written are the ones in the source tree, byte for byte.
  CHECK(slurp(dir / "mrid_lookup.h") == slurp(fs::path(MRID_SOURCE_DIR) / "src/tables/c/mrid_lookup.h"));
  CHECK(slurp(dir / "mrid_lookup.m") == slurp(fs::path(MRID_SOURCE_DIR) / "src/tables/c/mrid_lookup.m"));
  CHECK(slurp(dir / "mrid_lookup.h") == std::string(kLookupHeaderC));

  const fs::path program = fs::path(MRID_SOURCE_DIR) / "tests" / "c" / "tables_header_check.c";
  const std::string compile = "cc -std=c99 -Wall -Wextra -Werror -pedantic -O2 -I" + dir.string() + " " +
                              program.string() + " -o " + (dir / "check").string() + " > " +
                              (dir / "cc.log").string() + " 2>&1";
  INFO(compile);
  const int cc = std::system(compile.c_str());
  INFO(slurp(dir / "cc.log"));
  REQUIRE(cc == 0);

  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> rv(-110, 110), ri(-0.1, 1.2), rf(-650, 600);
  std::vector<std::array<double, 4>> queries;
  for (int q = 0; q < 2000; ++q) queries.push_back({rv(rng), ri(rng), rf(rng), static_cast<double>(q % 2)});
  {
    std::ofstream in(dir / "queries.txt");
    in.precision(17);
    for (const auto& q : queries) in << q[0] << ' ' << q[1] << ' ' << q[2] << ' ' << q[3] << '\n';
  }
  REQUIRE(std::system(((dir / "check").string() + " < " + (dir / "queries.txt").string() + " > " +
                       (dir / "answers.txt").string()).c_str()) == 0);
  std::ifstream answers(dir / "answers.txt");
  double worst_f = 0, worst_i = 0;
  std::size_t n = 0, far = 0;
  for (const auto& q : queries) {
    double f = 0, i = 0;
    REQUIRE(answers >> f >> i);
    ++n;
    const bool acc = q[3] != 0;
    worst_f = std::max(worst_f, std::abs(f - t.force(q[0], q[1], acc)));
    const double di = std::abs(i - t.current(q[2], q[0], acc));
    worst_i = std::max(worst_i, di);
    far += di > 1e-4;
  }
  CHECK(n == queries.size());
  INFO("float tables and float arithmetic: worst |dF| = " << worst_f << " N, |dI| = " << worst_i << " A");
  // Float tables hold 24-bit values (≤ 3e-5 N on ±600 N, 6e-8 A on 1.1 A)
  // and float arithmetic adds a few roundings of that size: 1e-3 N is 30
  // of them. The current is the force difference over the slope dF/dI,
  // ≥ ~100 N/A here outside near-flat columns: 1e-4 A.
  CHECK(worst_f < 1e-3);
  CHECK(far == 0);
  fs::remove_all(dir);
}

TEST_CASE("the .mat tables carry the saturation masks and forward flags under their own names") {
  const fs::path dir = fresh_dir("mat");
  TableOptions o;
  o.velocity_mm_s = {-110.0, 110.0, 1.0};  // beyond the stroke's 100.5 mm/s peak: flagged cells
  const TableSet t = build_tables(truth_current_model(), Stroke{4.0, 4.0}, o);
  write_tables(dir, t, {});
  const Eigen::MatrixXd sa = read_mat_matrix(dir / "CurrentLookup.mat", "Ia_saturation");
  const Eigen::MatrixXd sd = read_mat_matrix(dir / "CurrentLookup.mat", "Id_saturation");
  const Eigen::MatrixXd fa = read_mat_matrix(dir / "DataLookup.mat", "Fqa_flags");
  REQUIRE(sa.rows() == 221);
  REQUIRE(sa.cols() == 103);
  REQUIRE(fa.rows() == 111);
  REQUIRE(fa.cols() == 221);
  std::size_t saturated = 0;
  for (std::size_t j = 0; j < 221; ++j)
    for (std::size_t k = 0; k < 103; ++k) {
      const auto r = static_cast<Eigen::Index>(j), c = static_cast<Eigen::Index>(k);
      CHECK(sa(r, c) == t.current_accel_saturation(j, k));
      CHECK(sd(r, c) == t.current_decel_saturation(j, k));
      saturated += sa(r, c) != 0;
    }
  // A mask of all zeros would pass the comparison above vacuously.
  CHECK(saturated > 0);
  CHECK(saturated < 221 * 103);
  std::size_t flagged = 0;
  for (std::size_t i = 0; i < 111; ++i)
    for (std::size_t j = 0; j < 221; ++j) {
      CHECK(fa(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) == t.force_accel_flags(i, j));
      flagged += t.force_accel_flags(i, j) != 0;
    }
  CHECK(flagged == 111 * 2 * 10);  // |v| of 101 … 110 mm/s at every current
  const nlohmann::json j = nlohmann::json::parse(slurp(dir / "tables.json"));
  CHECK(j["saturated_fraction"]["both"].get<double>() == Approx(saturated_fraction(t)));
  CHECK(saturated_fraction(t.current_accel_saturation) == Approx(static_cast<double>(saturated) / (221.0 * 103.0)));
  fs::remove_all(dir);
}
