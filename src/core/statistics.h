// Small statistics every stage needs.
#pragma once
#include <algorithm>
#include <cstddef>
#include <utility>
#include <vector>

namespace mrid {

// The median (the mean of the two middle values for an even count); NaN-free input.
inline double median(std::vector<double> v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2) return *mid;
  return 0.5 * (*mid + *std::max_element(v.begin(), mid));
}

// The 1st and 99th percentiles (the values at those fractions of the sorted
// samples, rounded down): a channel's range with its spikes left out.
// Non-empty, NaN-free input.
inline std::pair<double, double> percentile_range_1_99(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const auto at = [&](double q) { return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))]; };
  return {at(0.01), at(0.99)};
}

}  // namespace mrid
