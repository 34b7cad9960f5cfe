// Internal: automatic start values for a per-run fit (no hand-tuned vector).
#pragma once
#include <vector>

#include "fit/residual.h"

namespace mrid::fit_internal {

struct StartPoint {
  HysteresisShape shape;  // saturation gauge
  double c0 = 0, k0 = 0, alpha = 0, f0 = 0;
  double ssr = 0;         // on the search window
};

// Linear least squares of F on [v, x, z(shape), 1] for a given z: the force
// is linear in c0, k0, α and f0, so each trial shape is scored exactly.
StartPoint linear_head_fit(const FitData& d, const HysteresisShape& shape, int substeps);

// Grid over the shape (A on a log scale relative to the stroke amplitude,
// the loading/unloading ratio r on a few values), each scored by
// linear_head_fit on the first stroke cycle of the span; returns the best
// `count` points with distinct A, best first.
std::vector<StartPoint> grid_start_points(const FitData& d, double stroke_amplitude_mm,
                                          double samples_per_cycle, int count);

}  // namespace mrid::fit_internal
