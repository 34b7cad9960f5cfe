// Internal to the fit stage: small helpers several of its files need.
#pragma once
#include <algorithm>
#include <chrono>
#include <vector>

namespace mrid::fit_internal {

inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace mrid::fit_internal
