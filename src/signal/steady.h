// The steady part of a real record. Rigs start at rest, ramp the stroke
// amplitude up over a few cycles, hold it, and may ramp down or pause; only
// whole cycles of the held stroke are fitted as a periodic steady state.
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

namespace mrid {

// One stroke cycle between two upward crossings of the stroke's centre line.
struct StrokeCycle {
  double start = 0.0, end = 0.0;  // sub-sample positions of the crossings [samples]
  double high_mm = 0.0, low_mm = 0.0;  // extremes of the displacement inside the cycle
  double period_samples() const { return end - start; }
  double amplitude_mm() const { return 0.5 * (high_mm - low_mm); }
};

// Every cycle of `x_mm` (a low-passed displacement): upward crossings of the
// mid-range, each armed only after the signal dropped 10 % of the largest
// amplitude below it, so noise at rest or at the centre adds no cycles.
std::vector<StrokeCycle> stroke_cycles(const Eigen::VectorXd& x_mm);

struct SteadyOptions {
  // A cycle is steady when both extremes lie within this fraction of the held
  // amplitude of the held extremes (plus the peak-sampling error of a sine at
  // the record's samples per cycle) and its period within period_tolerance.
  double amplitude_tolerance = 0.02;
  double period_tolerance = 0.03;
  Eigen::Index margin = 0;  // samples kept clear at both record ends (filter edges)
};

struct SteadyWindow {
  bool found = false;        // false: no steady cycle at all (see `reason`)
  Eigen::Index first = 0;    // first sample of the first steady cycle
  Eigen::Index count = 0;    // samples of the whole steady cycles
  int cycles = 0;
  double period_s = 0.0;     // mean period of the steady cycles
  double amplitude_mm = 0.0; // held amplitude
  std::string reason;        // why nothing was found
};

// The longest run of consecutive steady cycles inside the margins: the held
// stroke, without lead-in, ramps at either end or pauses.
SteadyWindow find_steady_window(const Eigen::VectorXd& x_mm, double sample_rate_hz,
                                const SteadyOptions& options = {});

}  // namespace mrid
