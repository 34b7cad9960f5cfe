// Synthetic bench campaigns of any model family with known truth
// (`mrid synth --model NAME`): the bench's stroke, currents, sample rate and
// noise (model/synth.h), the force from the family's current-dependent truth.
#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "model/family/family.h"
#include "model/synth.h"

namespace mrid {

// Realistic current-dependent truth for a family: forces of the reference
// bench's size (a few hundred N at 4 mm, 4 Hz), the thesis model's from the
// seed's eq. 3.4/3.5 values in mrid's gauge.
FamilyModel default_family_truth(const Family& family);

// The truth force of one run along x(t) = X·sin(2πft) sampled at the
// options' rate, from the family's rest state at t = 0. Computed on an 8×
// finer path and decimated (Spencer: with the CVODES reference integrator),
// so it does not share the fitter's discretisation.
Eigen::VectorXd family_truth_force(const FamilyModel& truth, double current_a, const SynthOptions& o);

// truth.json's "truth" (each parameter's polynomial and link) and a
// parameter vector by name.
nlohmann::ordered_json truth_polynomials_json(const FamilyModel& truth);
nlohmann::ordered_json named_parameters_json(const Family& family, const std::vector<double>& theta);

// dir/<I>A<f>Hz.mat (C1V, C2V) for each current and dir/truth.json (family,
// per-parameter polynomials, per-run parameter values). Atomic files.
void write_family_campaign(const FamilyModel& truth, const SynthOptions& options,
                           const std::filesystem::path& dir);

}  // namespace mrid
