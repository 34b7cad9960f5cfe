// The flags of `mrid fit` that set what is fitted and how (everything but
// the campaign, -o and the output switches), and their mapping onto
// CampaignSettings: shared by the command and the Python module's mrid.fit,
// so both accept, check and spell the same options.
#pragma once
#include <CLI/CLI.hpp>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "cli/selection_flags.h"
#include "cli/settings_flags.h"
#include "core/error.h"
#include "fit/pipeline.h"
#include "io/run_selection.h"
#include "model/family/family.h"

namespace mrid::cli {

struct FitFlags {
  CampaignSettings settings;
  RunSelection selection;
  bool causal = false;
  std::vector<std::string> start, lower, upper;  // name=value
  std::vector<std::string> degrees;              // name=degree
};

inline void add_fit_flags(CLI::App& cmd, FitFlags& f) {
  add_settings_flags(cmd, f.settings, f.causal);
  add_selection_flags(cmd, f.selection);
  cmd.add_option("--first-sample", f.settings.span.first_sample, "First sample of the span (0-based)");
  cmd.add_option("--last-sample", f.settings.span.last_sample, "Last sample of the span (inclusive)");
  cmd.add_option("--start", f.start, "Start value NAME=VALUE (repeatable)");
  cmd.add_option("--lower", f.lower, "Lower bound NAME=VALUE (repeatable)");
  cmd.add_option("--upper", f.upper, "Upper bound NAME=VALUE (repeatable)");
  cmd.add_option("--degree", f.degrees, "Polynomial degree in the current of a family parameter NAME=D (repeatable)");
  cmd.add_option("--threads", f.settings.threads, "Threads (default: all cores)");
}

// --start/--lower/--upper NAME=VALUE: NAME a parameter of the thesis model or
// of any family (the chosen family checks its own).
inline std::map<std::string, double> parse_assignments(const std::vector<std::string>& items, const char* flag) {
  std::set<std::string> known = {"gamma", "beta", "A", "c0", "k0", "alpha", "f0", "n"};
  for (const Family* family : model_families())
    for (const ParameterSpec& p : family->parameters()) known.insert(p.name);
  std::map<std::string, double> out;
  for (const std::string& item : items) {
    const auto eq = item.find('=');
    const std::string key = item.substr(0, eq);
    if (eq == std::string::npos || !known.count(key))
      throw Error(std::string(flag) + " '" + item +
                  "': expected NAME=VALUE with NAME a model parameter (gamma, beta, A, c0, k0, "
                  "alpha, f0, n of the thesis model, or another family's)");
    try {
      out[key] = std::stod(item.substr(eq + 1));
    } catch (const std::exception&) {
      throw Error(std::string(flag) + " '" + item + "': value is not a number");
    }
  }
  return out;
}

// The settings the parsed flags ask for (over the manifest's, see merge_settings).
inline CampaignSettings fit_settings(const FitFlags& f) {
  CampaignSettings s = f.settings;
  if (f.causal) s.filter.zero_phase = false;
  s.fit.start = parse_assignments(f.start, "--start");
  s.fit.lower = parse_assignments(f.lower, "--lower");
  s.fit.upper = parse_assignments(f.upper, "--upper");
  s.fit.degrees = parse_degrees(f.degrees);
  return s;
}

}  // namespace mrid::cli
