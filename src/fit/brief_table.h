// The printed summaries' run column: a run's file name (with #segment), as
// wide as the longest one so that the columns after it stay aligned.
#pragma once
#include <algorithm>
#include <optional>
#include <string>

namespace mrid {

inline std::string brief_run_name(const std::string& file, std::optional<int> segment) {
  std::string name = file.substr(file.find_last_of('/') + 1);
  // append, not += "#" + …: GCC 12 warns falsely (-Wrestrict, PR 105329) on the latter.
  if (segment) name.append(1, '#').append(std::to_string(*segment));
  return name;
}

// At least `minimum` characters; `runs` has .file and .segment.
template <class Runs>
int brief_name_width(const Runs& runs, int minimum) {
  std::size_t width = static_cast<std::size_t>(minimum);
  for (const auto& r : runs) width = std::max(width, brief_run_name(r.file, r.segment).size());
  return static_cast<int>(width);
}

}  // namespace mrid
