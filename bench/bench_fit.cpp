// Whole-campaign fit time: the 12-run bench fixture (2.5 s at 800 Hz per run;
// fitted span 1600 samples), all three steps (per-run fits, polynomials, joint
// model), median of repeated runs; and what `mrid fit` runs in process (load,
// condition, fit_campaign_record), which the Python module's mrid.fit is
// compared with (bench/bench_python.py). Usage: bench_fit [threads] [repetitions]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "core/heap.h"
#include "fit/pipeline.h"

int main(int argc, char** argv) {
  mrid::prepare_heap();  // as mrid's main: the heap the commands run with
  const int threads = argc > 1 ? std::atoi(argv[1]) : 0;
  const int reps = argc > 2 ? std::atoi(argv[2]) : 15;
  const mrid::Campaign campaign = mrid::load_campaign(MRID_SOURCE_DIR "/fixtures/bench");
  const auto runs = mrid::condition_campaign(campaign, {});
  mrid::FitOptions options;
  options.threads = threads;
  std::vector<double> ms, load_ms;
  for (int i = 0; i < reps; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const mrid::FitSummary s = mrid::fit_campaign(runs, options);
    const auto t1 = std::chrono::steady_clock::now();
    if (!s.all_converged()) std::fprintf(stderr, "warning: not converged\n");
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  for (int i = 0; i < 3; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto c = mrid::load_campaign(MRID_SOURCE_DIR "/fixtures/bench");
    const auto r = mrid::condition_campaign(c, {});
    const auto t1 = std::chrono::steady_clock::now();
    load_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  std::vector<double> record_ms;
  mrid::CampaignSettings settings;
  settings.threads = threads;
  for (int i = 0; i < reps; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const mrid::FitRecord r = mrid::fit_campaign_record(mrid::load_campaign(MRID_SOURCE_DIR "/fixtures/bench"), settings, "bench");
    const auto t1 = std::chrono::steady_clock::now();
    if (!r.all_converged()) std::fprintf(stderr, "warning: not converged\n");
    record_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  std::sort(record_ms.begin(), record_ms.end());
  std::sort(ms.begin(), ms.end());
  std::sort(load_ms.begin(), load_ms.end());
  std::printf("fit_campaign, 12 runs, threads=%d: median %.1f ms, min %.1f ms, max %.1f ms (%d reps)\n",
              threads, ms[ms.size() / 2], ms.front(), ms.back(), reps);
  std::printf("load + condition 12 runs: median %.1f ms\n", load_ms[load_ms.size() / 2]);
  std::printf("load + fit_campaign_record (mrid fit in process), threads=%d: median %.2f ms, min %.2f ms, max %.2f ms (%d reps)\n",
              threads, record_ms[record_ms.size() / 2], record_ms.front(), record_ms.back(), reps);
}
