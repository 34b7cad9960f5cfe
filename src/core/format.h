// fmt for every text mrid composes: checked at compile time, no fixed-size
// buffers. Header-only, so there is nothing to link and nothing for projects
// using the installed mrid to find (no public header includes this one).
#pragma once
#ifndef FMT_HEADER_ONLY
#define FMT_HEADER_ONLY 1
#endif
#include <fmt/format.h>
