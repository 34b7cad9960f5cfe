// Times Damper::step (damper/damper.h), the call a controller's loop makes
// once per sample: microseconds per step for the thesis model and every
// family's default truth (synthetic/family_synth.h), at 1 kHz along a 4 mm,
// 4 Hz stroke plus a 1 mm, 0.7 Hz component, the current switching between
// 0.2 and 0.9 A every 0.25 s, with the coil's lag (η = 40 /s) and without.
// Best of 5 passes of 10 s of signal; and the 99.9th percentile of the mean
// over blocks of 16 steps, over all passes (a real-time loop's budget is its
// slow steps, not its mean; a percentile rather than the largest block, which
// on a shared machine measures the scheduler, not the model).
//
//   build/bench/bench_damper
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "damper/damper.h"
#include "fit/fit_json.h"
#include "report/truth_compare.h"
#include "synthetic/family_synth.h"

namespace {

struct Signal {
  std::vector<double> x, v, i;
};

Signal signal(int n, double dt) {
  Signal s;
  const double w1 = 2 * M_PI * 4.0, w2 = 2 * M_PI * 0.7;
  for (int k = 0; k < n; ++k) {
    const double t = k * dt;
    s.x.push_back(4.0 * std::sin(w1 * t) + std::sin(w2 * t));
    s.v.push_back(4.0 * w1 * std::cos(w1 * t) + w2 * std::cos(w2 * t));
    s.i.push_back(static_cast<int>(t / 0.25) % 2 ? 0.9 : 0.2);
  }
  return s;
}

void time(const char* name, mrid::Damper d, const Signal& s, double dt) {
  using clock = std::chrono::steady_clock;
  const std::size_t n = s.x.size();
  double best = 1e300, sink = 0;
  std::vector<double> blocks;
  blocks.reserve(5 * n / 16 + 5);
  for (int pass = 0; pass < 5; ++pass) {
    d.reset();
    const auto t0 = clock::now();
    auto prev = t0;
    for (std::size_t k = 0; k < n; ++k) {
      sink += d.step(s.x[k], s.v[k], s.i[k], dt);
      if ((k & 15) == 0) {  // the clock read every 16th step: its own cost stays out of the mean
        const auto now = clock::now();
        if (k) blocks.push_back(std::chrono::duration<double, std::micro>(now - prev).count() / 16);
        prev = now;
      }
    }
    best = std::min(best, std::chrono::duration<double, std::micro>(clock::now() - t0).count() / static_cast<double>(n));
  }
  const auto p999 = blocks.begin() + static_cast<std::ptrdiff_t>(0.999 * static_cast<double>(blocks.size()));
  std::nth_element(blocks.begin(), p999, blocks.end());
  std::printf("%-26s %8.3f %12.3f\n", name, best, *p999);
  if (sink == 1.2345) std::puts("");
}

mrid::FitRecord record_of(const mrid::FamilyModel& m, double eta) {
  mrid::FitRecord r;
  mrid::FamilyFitSummary f;
  f.family = m.family;
  f.joint.model = m;
  f.joint.eta_per_s = eta;
  r.family = f;
  return r;
}

}  // namespace

int main() {
  const double dt = 1e-3;
  const Signal s = signal(10000, dt);
  std::printf("%-26s %8s %12s\n", "model", "us/step", "p99.9 us/step");
  {
    mrid::FitRecord thesis;
    thesis.summary.joint.model = mrid::truth_current_model();
    time("boucwen (thesis model)", mrid::Damper(thesis), s, dt);
  }
  for (const mrid::Family* family : mrid::model_families()) {
    const mrid::FamilyModel truth = mrid::default_family_truth(*family);
    time(family->name().c_str(), mrid::Damper(record_of(truth, INFINITY)), s, dt);
    time((family->name() + " + coil lag").c_str(), mrid::Damper(record_of(truth, 40.0)), s, dt);
  }
  return 0;
}
