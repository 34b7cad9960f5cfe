// Flags that set a campaign's conditioning and fit, shared by `mrid fit` and
// `mrid batch` so both spell and document them the same way.
#pragma once
#include <CLI/CLI.hpp>

#include "fit/pipeline.h"

namespace mrid::cli {

// `causal` is applied by the caller after parsing (it clears zero_phase).
inline void add_settings_flags(CLI::App& cmd, CampaignSettings& s, bool& causal) {
  cmd.add_flag("--thesis", s.thesis,
               "Reproduce the seed's procedure (causal filter, span 100:350, z(0) = 0, par0)");
  cmd.add_option("--cutoff-hz", s.filter.cutoff_hz,
                 "Low-pass cut-off [Hz] (default 9 x stroke frequency)");
  cmd.add_flag("--causal", causal, "Causal filter (the seed's filter) instead of zero-phase");
  cmd.add_option("--cycles", s.span.cycles, "Whole stroke cycles to fit (default: all)");
  cmd.add_option("--skip-cycles", s.span.skip_cycles, "Start-up cycles to drop (default 1)");
  cmd.add_flag("--free-n", s.fit.free_n, "Fit the exponent n too (default n = 2)");
  cmd.add_option("--multistart", s.fit.multistart, "Start points per run");
  cmd.add_option("--max-iterations", s.fit.max_iterations, "LM iterations per solve");
}

}  // namespace mrid::cli
