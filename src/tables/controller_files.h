// The controller-side files `mrid tables` writes beside the tables: the C99
// lookup (src/tables/c/mrid_lookup.h) and the MATLAB / Octave lookup
// (src/tables/c/mrid_lookup.m), compiled in from the source tree.
#pragma once
#include <string_view>

namespace mrid {

extern const std::string_view kLookupHeaderC;  // mrid_lookup.h
extern const std::string_view kLookupMatlab;   // mrid_lookup.m

}  // namespace mrid
