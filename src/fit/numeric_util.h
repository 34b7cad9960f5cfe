// Internal to the fit stage: small helpers several of its files need.
#pragma once
#include <algorithm>
#include <chrono>
#include <vector>

#include "core/statistics.h"

namespace mrid::fit_internal {

using mrid::median;  // core/statistics.h

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace mrid::fit_internal
