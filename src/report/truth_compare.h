// Fidelity of a fit against a known truth (synthetic campaigns' truth.json, or
// a reference model): steady-state loops under the campaign's stroke, compared
// RMS as a fraction of the truth loop's peak force. Used by tests, bench/run
// and `mrid compare`.
#pragma once
#include <filesystem>
#include <optional>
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

// truth.json of a synthetic white-noise test (`mrid synth --white-noise`):
// the generating family's current-dependent model, the current levels the
// record switches between and the coil's lag. nullopt for a sine truth.
// Throws mrid::Error naming the file.
struct WhiteNoiseTruth {
  FamilyModel model;
  std::vector<double> levels_a;
  double eta_per_s = 0.0;
};
std::optional<WhiteNoiseTruth> read_white_noise_truth(const std::filesystem::path& file);

// A fit of such a record (its joint model and η; no per-run fits) against it:
// each parameter at each level, and, given a stroke (white noise has none),
// the joint model's steady loop against the truth's there.
struct WhiteNoiseFidelity {
  struct Level {
    double current_a = 0.0;
    std::vector<double> value, truth;  // θ of the joint model and of the truth
    std::vector<double> error;         // value/truth − 1 (value − truth where the truth is 0)
    double loop_error = NAN;           // fraction of peak; NaN without a stroke
  };
  const Family* family = nullptr;
  std::vector<Level> levels;
  double eta_per_s = 0.0, eta_truth_per_s = 0.0;
  std::optional<Stroke> stroke;
  double worst_loop_error = NAN;
  std::string Report() const;
};

// Throws mrid::Error unless `fit` is of the truth's family with a fitted lag.
WhiteNoiseFidelity compare_with_white_noise_truth(const FitRecord& fit, const WhiteNoiseTruth& truth,
                                                  const std::optional<Stroke>& stroke);

}  // namespace mrid
