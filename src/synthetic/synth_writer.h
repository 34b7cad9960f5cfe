// Writes synthetic campaigns (model/synth.h) as folders mrid can load: the
// reference bench's .mat files and a CSV rig described by campaign.toml, each
// with a truth.json holding the parameters they were generated from. Used by
// tools/mrid_synth and `mrid synth`; the fixtures/ folder is its output.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "model/synth.h"

namespace mrid {

// The CSV rig derived from the bench options: 1000 Hz, 2 mm/V and 500 N/V,
// seed + 1 (independent noise); everything else as given. The differences from
// the bench defaults make sure a loader really reads the manifest.
SynthOptions csv_campaign_options(const SynthOptions& bench);

// File name of a CSV run: "run_<mA>mA.csv" (0.1 A → "run_100mA.csv").
std::string csv_run_file_name(double current_a);

// truth.json text: options, seed, stroke, noise levels, the truth polynomials
// (ascending powers) and, per run, its file, parameters, hum phase, the
// gauge-free hysteretic force amplitude α·(A/(β+γ))^(1/n) and the noise-free
// force range (whole run, and the last whole stroke cycle = steady state).
std::string synth_truth_json(const SynthOptions& options, const std::vector<SynthRun>& runs,
                             const std::vector<std::string>& run_files);

// out_dir/bench/<I>A<f>Hz.mat (C1V, C2V column vectors, MAT v5) + truth.json, and
// out_dir/csv/campaign.toml + run_<mA>mA.csv (time_s, lvdt_V, loadcell_V) +
// truth.json. Every file is written atomically; existing other files are left alone.
void write_synthetic_campaigns(const SynthOptions& bench, const std::filesystem::path& out_dir);

}  // namespace mrid
