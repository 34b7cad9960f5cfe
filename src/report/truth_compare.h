// Fidelity of a fit against a known truth (synthetic campaigns' truth.json, or
// a reference model): steady-state loops under the campaign's stroke, compared
// RMS as a fraction of the truth loop's peak force. Used by tests, bench/run
// and `mrid compare`.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "fit/fit_json.h"
#include "model/family/family.h"
#include "model/synth.h"

namespace mrid {

// One run's truth: the thesis model's parameters (truth.json of the bench
// fixtures), or a family's (`mrid synth --model NAME`: `family` set, θ in
// its parameter order).
struct TruthRun {
  double current_a = 0.0;
  BoucWenParams params;
  const Family* family = nullptr;
  std::vector<double> theta;
};

// `truth` as a current-dependent model: what a perfect joint fit of a
// campaign generated from it returns (the default: the thesis truth).
CurrentModel truth_current_model(const SynthTruth& truth = {});

// truth.json as written by synthetic/synth_writer.h. Throws mrid::Error naming the file.
std::vector<TruthRun> read_truth_json(const std::filesystem::path& file);

// RMS of the difference of the two steady-state loops / peak |F| of `truth`.
double loop_error_fraction(const BoucWenParams& truth, const BoucWenParams& model,
                           const Stroke& stroke);

struct RunFidelity {
  double current_a = 0.0;
  double run_loop_error = 0.0;    // per-run model vs truth (fraction of peak)
  double joint_loop_error = 0.0;  // joint model at this current vs truth
  // Thesis-model fits against a thesis truth only (NaN otherwise):
  double k0_error = 0.0;          // joint k0(I) − truth [N/mm]
  double amplitude_error = 0.0;   // joint α·z_sat relative to truth's (fraction)
};

struct Fidelity {
  std::vector<RunFidelity> runs;
  double worst_run_loop_error = 0.0, worst_joint_loop_error = 0.0;
  double worst_abs_k0_error = 0.0, worst_abs_amplitude_error = 0.0;
  std::string Report() const;
};

// Matches runs by current (within 1e-6 A); throws mrid::Error if a fitted
// current has no truth. Any fit (the thesis model's or a family's) against
// any truth: each loop under its own model, at the run's stroke.
Fidelity compare_with_truth(const FitRecord& fit, const std::vector<TruthRun>& truth);

}  // namespace mrid
