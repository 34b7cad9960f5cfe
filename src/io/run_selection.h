// Run selection (`--runs SEL`, `--exclude SEL`): fitting some of a
// campaign's runs and predicting the others without splitting its manifest.
//
// SEL is a comma-separated list of selectors, each one of
//   3, 1-5        run numbers: 1-based, in the manifest's [[run]] order (as its
//                 messages number run[k]); in a bench folder, ascending current
//   0.5A          every run at that coil current (a number, then "A")
//   NAME          every run (all segments) of the file NAME: its file name, or
//                 its path relative to the campaign's folder
//   NAME:K        segment K of that file (the manifest's `segment = K`)
// A bare number is always a run number, never a current or a file.
#pragma once
#include <string>
#include <vector>

#include "io/campaign.h"

namespace mrid {

struct RunSelection {
  std::vector<std::string> runs;     // --runs lists (each comma-separated); empty: every run
  std::vector<std::string> exclude;  // --exclude lists
  bool empty() const { return runs.empty() && exclude.empty(); }
};

// Keeps the runs --runs selects (all when it is empty) that --exclude does
// not, in their order. Throws mrid::Error naming the flag and the selector
// when a selector is malformed or matches no run of the campaign (a typo
// must not silently fit everything), and when no run is left.
void select_runs(Campaign& campaign, const RunSelection& selection);

}  // namespace mrid
