// loop.toml: the seat, the controller rate, the current range, and which
// controllers and excitations `mrid loop` runs (docs/loop.md):
//
//   rate_hz = 1000            # controller rate
//   substeps = 5              # integration steps per controller sample
//   current_range = [0, 1]    # A; default: the fitted runs' currents
//   controllers = ["min", "max", "skyhook:alpha=0.9", "clipped-optimal:q=100;1,r=0.1"]
//   excitations = ["harmonic:f=4,g=0.12", "step:mm=50"]
//   [seat]
//   mass_kg = 80
//   stiffness_n_mm = 13
//
// Every key is checked: an unknown one is an error naming the file, the line
// and the key it most likely misspells.
#pragma once
#include <filesystem>

#include "loop/loop.h"

namespace mrid {

// Applies the manifest's keys on top of `options` (what it leaves out keeps
// its value). Throws mrid::Error naming the file, the line and the key.
void read_loop_manifest(const std::filesystem::path& file, ClosedLoopOptions& options);

}  // namespace mrid
