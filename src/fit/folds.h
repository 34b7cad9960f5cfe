// Cross-validation folds of a campaign, shared by the family choice and the
// degree search of `--model auto` (fit/model_choice.h): which runs (or which
// part of each run) a fold fits, which it predicts, and the fold's score.
#pragma once
#include <cstddef>
#include <vector>

#include "fit/family_fit.h"

namespace mrid {

struct Fold {
  std::vector<ConditionedRun> train;     // fitted
  std::vector<ConditionedRun> test;      // predicted, scored over their span
  std::vector<std::size_t> train_index;  // into the campaign's runs (stroke folds)
};

// Leave one stroke out: a fold per distinct stroke.
std::vector<Fold> stroke_folds(const std::vector<ConditionedRun>& runs);

// Held-out cycles: every run's span split into a first half (fitted) and the
// rest (predicted).
Fold cycle_fold(const std::vector<ConditionedRun>& runs);

// Time blocks, for records without a stroke or with a varying current (white
// noise, a current channel): each such run's span cut into `blocks`
// contiguous blocks; fold b predicts block b of every such run from a fit on
// the spans before and after it (two training pieces, each simulated from the
// record's start, so the state is warmed up and no held-out force is used).
// Stroke runs at a constant current are fitted whole in every fold. Throws
// when a span is too short for `blocks` blocks of `min_block_s` seconds.
std::vector<Fold> time_block_folds(const std::vector<ConditionedRun>& runs, int blocks, double min_block_s);

// Whether a run is cross-validated by time blocks rather than by strokes.
bool blocked_run(const ConditionedRun& run);

struct FoldResult {
  FamilyModel model;                     // the fold's joint model
  std::vector<FamilyRunFit> train_fits;  // the per-run fits it started from
  std::vector<double> nrmse;             // per test run
  bool converged = false;
  double seconds = 0.0;
};

// The fold's per-run fits: the campaign's (`run_fits`) for the runs a stroke
// fold trains on; fitted here for held-out cycles (halves of every run).
std::vector<FamilyRunFit> fold_train_fits(const Family& family, const Fold& fold,
                                          const std::vector<FamilyRunFit>& run_fits,
                                          const FamilyFitOptions& options, bool& converged);

// The joint model fitted to the fold's training runs (started from their
// per-run fits, or the nested family's joint model of the same fold)
// predicting its test runs. The options' degrees set the joint model's; the
// fit stops at the options' relative cost change or 1e-6, the larger.
// With `warm` (the fold's joint model of higher degrees), the fit starts
// from it instead, each polynomial refitted to the options' degrees through
// its values at the fold's currents: a few iterations from the optimum.
FoldResult fit_fold(const Family& family, const Fold& fold, std::vector<FamilyRunFit> train_fits,
                    const FamilyFitOptions& options, const FamilyModel* nested_joint,
                    const FamilyModel* warm = nullptr);

double mean_of(const std::vector<double>& v);   // NaN when empty
double worst_of(const std::vector<double>& v);  // the largest; NaN when empty

}  // namespace mrid
