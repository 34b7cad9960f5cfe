// Times `mrid tables` in process at the default grid size (forward 111 × 196
// and inverse 196 × 103, both branches): building the grids, and writing all
// eight files, for a fit.json given on the command line (default: the thesis
// truth model, whose shape is shared by all currents). Prints milliseconds,
// best of 7; with a fit.json of a varying-shape joint model (the default fit)
// the build has one steady loop per grid current, and a fit.json of another
// family (`--model`) is built as `mrid tables` builds it.
//
//   build/bench/bench_tables [FIT_JSON [--stroke F,X]]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <unistd.h>

#include "cli/stroke_flag.h"
#include "core/error.h"
#include "core/heap.h"
#include "fit/fit_json.h"
#include "report/truth_compare.h"
#include "tables/tables.h"

namespace {

double best_ms(const std::function<void()>& f) {
  double best = 1e300;
  for (int rep = 0; rep < 7; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    const auto t1 = std::chrono::steady_clock::now();
    best = std::min(best, std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) try {
  mrid::prepare_heap();  // as mrid's main: the heap the commands run with
  namespace fs = std::filesystem;
  const mrid::CurrentModel truth = mrid::truth_current_model();
  const mrid::Stroke bench_stroke{4.0, 4.0};
  std::string what = "thesis truth model";
  std::function<mrid::TableSet()> build_tables = [&] { return mrid::build_tables(truth, bench_stroke, {}); };
  mrid::TableProvenance p;
  p.model = mrid::table_model_json(truth);
  p.stroke = bench_stroke;
  mrid::FitRecord record;
  mrid::TableOptions o;
  if (argc > 1) {
    record = mrid::read_fit_json(argv[1]);
    if (argc == 4 && std::string(argv[2]) == "--stroke") o.stroke = mrid::cli::parse_stroke(argv[3]);
    else if (argc != 2) throw mrid::Error("usage: bench_tables [FIT_JSON [--stroke F,X]]");
    o.stroke = mrid::table_stroke(record, o, argv[1]);
    build_tables = [&] { return mrid::build_tables(record, o); };
    p.model = mrid::table_model_json(record);
    p.stroke = *o.stroke;
    p.options = o;
    what = argv[1];
  }
  mrid::TableSet t;
  const double build = best_ms([&] { t = build_tables(); });
  const fs::path dir = fs::temp_directory_path() / ("mrid-bench-tables-" + std::to_string(::getpid()));
  const double write = best_ms([&] { mrid::write_tables(dir, t, p); });
  std::uintmax_t bytes = 0;
  for (const auto& e : fs::directory_iterator(dir)) bytes += e.file_size();
  fs::remove_all(dir);
  std::printf("%s: build_tables %.2f ms, write_tables (8 files, %.1f MB) %.2f ms (best of 7)\n",
              what.c_str(), build, bytes / 1e6, write);
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "bench_tables: %s\n", e.what());
  return 1;
}
