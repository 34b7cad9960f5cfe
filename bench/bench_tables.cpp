// Times build_tables at the default grid size (forward 111 × 196 and inverse
// 196 × 103, both branches) for the thesis truth model; prints milliseconds.
#include <algorithm>
#include <chrono>
#include <cstdio>

#include "report/truth_compare.h"
#include "tables/tables.h"

int main() {
  const mrid::CurrentModel m = mrid::truth_current_model();  // the thesis truth
  const mrid::Stroke stroke{4.0, 4.0};
  double best_ms = 1e300;
  for (int rep = 0; rep < 5; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    const mrid::TableSet t = mrid::build_tables(m, stroke, {});
    const auto t1 = std::chrono::steady_clock::now();
    best_ms = std::min(best_ms, std::chrono::duration<double, std::milli>(t1 - t0).count());
    if (t.current_accel_a.values.empty()) return 1;
  }
  std::printf("build_tables (default grids, 4 tables): %.2f ms (best of 5)\n", best_ms);
  return 0;
}
