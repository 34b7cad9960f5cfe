// Flags that set a campaign's conditioning and fit, shared by `mrid fit` and
// `mrid batch` so both spell and document them the same way.
#pragma once
#include <CLI/CLI.hpp>

#include "core/error.h"
#include "fit/pipeline.h"
#include "model/family/family.h"

namespace mrid::cli {

// `causal` is applied by the caller after parsing (it clears zero_phase).
inline void add_settings_flags(CLI::App& cmd, CampaignSettings& s, bool& causal) {
  cmd.add_flag("--thesis", s.thesis,
               "Reproduce the seed's procedure (causal filter, span 100:350, z(0) = 0, par0)");
  cmd.add_option("--cutoff-hz", s.filter.cutoff_hz,
                 "Low-pass cut-off [Hz] (default 9 x stroke frequency)")
      ->check(CLI::PositiveNumber);
  cmd.add_flag("--lenient", s.manifest.lenient,
               "Unknown keys in campaign.toml are warnings (default: errors, a misspelt key keeps a default)");
  cmd.add_flag("--causal", causal, "Causal filter (the seed's filter) instead of zero-phase");
  // The same ranges as the manifest's keys (io/manifest.cpp).
  cmd.add_option("--cycles", s.span.cycles, "Whole stroke cycles to fit (default: all)")
      ->check(CLI::Range(1, 1000000));
  cmd.add_option("--skip-cycles", s.span.skip_cycles, "Start-up cycles to drop (default 1)")
      ->check(CLI::NonNegativeNumber);
  cmd.add_flag("--free-n", s.fit.free_n, "Fit the exponent n too (default n = 2)");
  cmd.add_flag("--robust", s.fit.robust,
               "Huber loss: residuals beyond 1.345 robust SDs count linearly (spikes pull the fit less)");
  cmd.add_option("--multistart", s.fit.multistart, "Start points per run")->check(CLI::Range(1, 100000));
  cmd.add_option("--max-iterations", s.fit.max_iterations, "LM iterations per solve")
      ->check(CLI::Range(1, 100000000));
  cmd.add_option("--model", s.fit.model,
                 "Model family: " + family_names() +
                     ", or auto (every family, chosen by cross-validation); default boucwen, the thesis model");
  cmd.add_option("--current-lag-hz", s.fit.current_lag_hz,
                 "Runs with a current channel: fix the coil's lag behind the driver (corner "
                 "frequency eta/2pi, Hz; default: fitted)")
      ->check(CLI::PositiveNumber);
}

// --degree NAME=D (repeatable): a family parameter's polynomial degree in the current.
inline std::map<std::string, int> parse_degrees(const std::vector<std::string>& items) {
  std::map<std::string, int> out;
  for (const std::string& item : items) {
    const auto eq = item.find('=');
    int d = -1;
    try {
      if (eq != std::string::npos) d = std::stoi(item.substr(eq + 1));
    } catch (const std::exception&) {
    }
    if (eq == std::string::npos || eq == 0 || d < 0 || d > 6)
      throw Error("--degree '" + item + "': expected NAME=D with D between 0 and 6");
    out[item.substr(0, eq)] = d;
  }
  return out;
}

}  // namespace mrid::cli
