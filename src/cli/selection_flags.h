// --runs / --exclude, shared by `mrid fit` and `mrid validate` so both spell
// and document them the same way (the syntax: io/run_selection.h).
#pragma once
#include <CLI/CLI.hpp>

#include "io/run_selection.h"

namespace mrid::cli {

inline void add_selection_flags(CLI::App& cmd, RunSelection& s) {
  constexpr const char* syntax =
      "comma-separated: run numbers in manifest order (3, 1-5), currents (0.5A), "
      "file names (all their segments) or FILE:SEGMENT; repeatable";
  // One value per flag: a vector option would otherwise also take the
  // campaign's path that follows it.
  cmd.add_option("--runs", s.runs, std::string("Only these runs, ") + syntax)->allow_extra_args(false);
  cmd.add_option("--exclude", s.exclude, std::string("Leave out these runs, ") + syntax)
      ->allow_extra_args(false);
}

}  // namespace mrid::cli
