// The flags of `mrid validate` that set which runs are predicted and how
// they are conditioned and scored: shared by the command and the Python
// module's Fit.validate, so both accept, check and spell the same options.
#pragma once
#include <CLI/CLI.hpp>
#include <optional>

#include "cli/selection_flags.h"
#include "cli/settings_flags.h"
#include "fit/pipeline.h"
#include "io/run_selection.h"

namespace mrid::cli {

struct ValidateFlags {
  CampaignSettings settings;
  RunSelection selection;
  bool causal = false;
  std::optional<double> calibrate_level_s;
};

inline void add_validate_flags(CLI::App& cmd, ValidateFlags& f) {
  add_settings_flags(cmd, f.settings, f.causal);
  add_selection_flags(cmd, f.selection);
  cmd.add_option("--first-sample", f.settings.span.first_sample, "First sample of the scoring window (0-based)");
  cmd.add_option("--last-sample", f.settings.span.last_sample, "Last sample of the scoring window (inclusive)");
  cmd.add_option("--calibrate-level", f.calibrate_level_s,
                 "Fit each run's gain and offset on the first SECONDS of its window and score the "
                 "prediction, with them, on the rest (re-checking a damper in a new session)")
      ->type_name("SECONDS")
      ->check(CLI::PositiveNumber);
}

// The settings the parsed flags ask for (over the campaign's manifest).
inline CampaignSettings validate_settings(const ValidateFlags& f) {
  CampaignSettings s = f.settings;
  if (f.causal) s.filter.zero_phase = false;
  return s;
}

}  // namespace mrid::cli
