// The ideal bench stroke every model's steady loop and tables are read on.
#pragma once
#include <cmath>

namespace mrid {

// The sinusoidal bench stroke x(t) = X·sin(2π f t).
struct Stroke {
  double frequency_hz = 4.0;
  double amplitude_mm = 4.0;
  double peak_velocity_mm_s() const { return 2.0 * M_PI * frequency_hz * amplitude_mm; }
};

}  // namespace mrid
