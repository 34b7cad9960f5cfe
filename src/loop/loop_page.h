// loop.html: one self-contained page of a `mrid loop` run — acceleration,
// displacement, stroke and current over time per excitation, a_w and VDV per controller,
// transmissibility of sweeps, the force-tracking scatter, every metric, and
// the comparison with an earlier run when there is one. Drawn with gnuplot
// (the report stage's helpers), written atomically.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "loop/loop.h"

namespace mrid {

struct LoopPageOptions {
  std::string gnuplot = "gnuplot";
  double gnuplot_timeout_s = 120.0;
  double time_window_s = 1.5;  // harmonic traces: this much after settling
  int max_points_per_trace = 500;
};

void write_loop_page(const std::filesystem::path& file, const ClosedLoopSummary& s,
                     const std::vector<MetricChange>& changes, const LoopPageOptions& options);

}  // namespace mrid
