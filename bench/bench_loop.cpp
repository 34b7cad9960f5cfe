// Times `mrid loop`'s simulation (loop/loop.h): 60 s of the seed's seat
// under 0.12 g at 4 Hz with all seven default controllers (min, max,
// skyhook-onoff, skyhook, groundhook, clipped-optimal, fuzzy), controller
// at 1 kHz, integration at 5 kHz (the defaults), for the thesis model and
// every family's default truth (synthetic/family_synth.h), tables built at
// the 4 mm, 4 Hz stroke. Best of 3 passes; seconds for all seven
// controllers, and per simulated second of one controller.
//
//   build/bench/bench_loop [MODEL [SUBSTEPS]]   (MODEL: "thesis", a family's name or "all";
//                                                SUBSTEPS: integration steps per 1 ms sample, default 5)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>

#include "damper/damper.h"
#include "fit/fit_json.h"
#include "loop/loop.h"
#include "report/truth_compare.h"
#include "synthetic/family_synth.h"
#include "tables/tables.h"

namespace {

mrid::FitRecord family_record(const mrid::FamilyModel& m) {
  mrid::FitRecord r;
  mrid::FamilyFitSummary f;
  f.family = m.family;
  f.joint.model = m;
  mrid::FamilyRunFit low, high;
  low.current_a = 0.0;
  high.current_a = 1.0;
  f.runs = {low, high};
  r.family = f;
  return r;
}

mrid::FitRecord thesis_record() {
  mrid::FitRecord r;
  r.summary.joint.model = mrid::truth_current_model();
  for (const double i : {0.0, 1.0}) {
    mrid::RunFit run;
    run.current_a = i;
    r.summary.runs.push_back(run);
  }
  return r;
}

void time(const char* name, const mrid::FitRecord& record, int substeps) {
  mrid::TableOptions t;
  t.stroke = mrid::Stroke{4.0, 4.0};
  mrid::resolve_table_axes(record, *t.stroke, {}, t);
  const mrid::TableSet tables = mrid::build_tables(record, t);
  mrid::Damper damper(record);
  mrid::ClosedLoopOptions o;
  o.loop.substeps = substeps;
  mrid::ExcitationSpec e = mrid::default_excitations().front();
  e.duration_s = 60.0;
  o.excitations = {e};
  double best = 1e300, sink = 0.0;
  for (int pass = 0; pass < 3; ++pass) {
    const auto t0 = std::chrono::steady_clock::now();
    const mrid::ClosedLoopSummary s = mrid::run_closed_loop(damper, tables, o);
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    sink += s.runs.front().metrics.aw_rms_m_s2;
  }
  const double per = best / (static_cast<double>(o.controllers.size()) * e.duration_s);
  std::printf("%-16s %10.3f %18.2f\n", name, best, 1e3 * per);
  if (sink == 1.2345) std::puts("");
}

}  // namespace

int main(int argc, char** argv) {
  const std::string only = argc > 1 && std::string(argv[1]) != "all" ? argv[1] : "";
  const int substeps = argc > 2 ? std::stoi(argv[2]) : mrid::LoopOptions{}.substeps;
  std::printf("%-16s %10s %18s\n", "model", "7 ctrl [s]", "ms per sim. s");
  if (only.empty() || only == "thesis") time("boucwen (thesis)", thesis_record(), substeps);
  for (const mrid::Family* family : mrid::model_families())
    if (only.empty() || only == family->name())
      time(family->name().c_str(), family_record(mrid::default_family_truth(*family)), substeps);
  return 0;
}
