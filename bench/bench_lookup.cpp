// Times the C99 lookup (mrid_lookup.h, compiled as C99 in mrid_lookup_c99,
// on doubles) and the C++ lookup (TableSet) on 10^6 random queries over the
// default axes of `mrid tables`, a tenth of each axis beyond its ends too:
// nanoseconds per query, best of 7 passes. Tables of the fit.json given
// (default: the thesis truth model at the bench stroke, currents 0 … 1.1 A).
//
//   build/bench/bench_lookup [FIT_JSON [--stroke F,X]]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <random>
#include <vector>

#include "cli/stroke_flag.h"
#include "core/error.h"
#include "fit/fit_json.h"
#include "mrid_lookup_double.h"
#include "report/truth_compare.h"
#include "tables/tables.h"

namespace {

struct Query {
  double v, i, f;
  int acc;
};

double best_ns(const std::vector<Query>& q, const std::function<double(const Query&)>& f) {
  double best = 1e300, sink = 0;
  for (int rep = 0; rep < 7; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    for (const Query& x : q) sink += f(x);
    const auto t1 = std::chrono::steady_clock::now();
    best = std::min(best, std::chrono::duration<double, std::nano>(t1 - t0).count() / static_cast<double>(q.size()));
  }
  if (sink == 1.2345) std::puts("");  // keeps the lookups from being optimised away
  return best;
}

}  // namespace

int main(int argc, char** argv) try {
  mrid::FitRecord record;
  mrid::TableOptions o;
  if (argc > 1) {
    record = mrid::read_fit_json(argv[1]);
    if (argc == 4 && std::string(argv[2]) == "--stroke") o.stroke = mrid::cli::parse_stroke(argv[3]);
    else if (argc != 2) throw mrid::Error("usage: bench_lookup [FIT_JSON [--stroke F,X]]");
    o.stroke = mrid::table_stroke(record, o, argv[1]);
  } else {
    record.summary.joint.model = mrid::truth_current_model();
    for (int k = 0; k <= 11; ++k) record.summary.runs.push_back({.current_a = 0.1 * k});
    record.stroke = {4.0, 4.0};
    record.strokes = {record.stroke};
    o.stroke = record.stroke;
  }
  mrid::resolve_table_axes(record, *o.stroke, {}, o);
  const mrid::TableSet t = mrid::build_tables(record, o);
  const mrid_lookup_tables c{t.velocity_mm_s.size(),          t.current_a.size(),
                             t.force_n.size(),                t.velocity_mm_s.data(),
                             t.current_a.data(),              t.force_n.data(),
                             t.force_accel_n.values.data(),   t.force_decel_n.values.data(),
                             t.current_accel_a.values.data(), t.current_decel_a.values.data(),
                             t.current_accel_saturation.values.data(),
                             t.current_decel_saturation.values.data()};
  std::mt19937_64 rng(1);
  const auto beyond = [](const std::vector<double>& a) {
    const double pad = 0.1 * (a.back() - a.front());
    return std::uniform_real_distribution<double>(a.front() - pad, a.back() + pad);
  };
  auto rv = beyond(t.velocity_mm_s), ri = beyond(t.current_a), rf = beyond(t.force_n);
  std::vector<Query> q(1000000);
  for (Query& x : q) x = {rv(rng), ri(rng), rf(rng), static_cast<int>(rng() & 1)};
  std::printf("tables: forward %zu x %zu, inverse %zu x %zu, %.1f %% of inverse cells saturated\n",
              t.current_a.size(), t.velocity_mm_s.size(), t.velocity_mm_s.size(), t.force_n.size(),
              100 * mrid::saturated_fraction(t));
  std::printf("C99 force    %6.1f ns/query\n",
              best_ns(q, [&](const Query& x) { return mrid_c99_force(&c, x.v, x.i, x.acc); }));
  std::printf("C99 current  %6.1f ns/query\n",
              best_ns(q, [&](const Query& x) { return mrid_c99_current(&c, x.f, x.v, x.acc, nullptr); }));
  std::printf("C++ force    %6.1f ns/query\n", best_ns(q, [&](const Query& x) { return t.force(x.v, x.i, x.acc); }));
  std::printf("C++ current  %6.1f ns/query\n",
              best_ns(q, [&](const Query& x) { return t.current(x.f, x.v, x.acc); }));
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "bench_lookup: %s\n", e.what());
  return 2;
}
