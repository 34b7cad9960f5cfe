// --stroke F,X: the stroke that `mrid tables` and `mrid batch` build tables for.
#pragma once
#include <stdexcept>
#include <string>

#include "core/error.h"
#include "tables/tables.h"

namespace mrid::cli {

// "--stroke 2,9.6" → {2 Hz, 9.6 mm}. Bounded far beyond any bench (1 kHz,
// 1 m) so that a slip of the keyboard (1e9) is not taken for a stroke.
inline Stroke parse_stroke(const std::string& text) {
  const auto comma = text.find(',');
  try {
    std::size_t used_f = 0, used_x = 0;
    if (comma == std::string::npos) throw std::invalid_argument("no comma");
    const double f = std::stod(text.substr(0, comma), &used_f);
    const double x = std::stod(text.substr(comma + 1), &used_x);
    if (used_f != comma || used_x != text.size() - comma - 1 || !(f > 0 && f <= 1000) || !(x > 0 && x <= 1000))
      throw std::invalid_argument("out of range");
    return {f, x};
  } catch (const std::exception&) {
    throw Error("--stroke '" + text +
                "': expected FREQUENCY_HZ,AMPLITUDE_MM, both > 0, at most 1000 Hz and 1000 mm (e.g. 2,9.6)");
  }
}

}  // namespace mrid::cli
