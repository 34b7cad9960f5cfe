// `--model auto`: every registered family fitted to the campaign and scored by
// cross-validation — the model that fits best is not the one that predicts
// best (real dampers: the thesis model fits a sine to 3.6 % and predicts
// another stroke to 3.8–19.6 %).
//
// Folds: leave one stroke out when the campaign holds several strokes (the
// joint model fitted to the other strokes' runs predicts the held-out runs);
// otherwise held-out cycles (each run's span split in two: the joint model
// fitted to the first half of every run predicts the second); for records
// without a stroke or with a varying current, time blocks (fit/folds.h), and
// for a campaign mixing both kinds of run, both kinds of fold. Predictions
// start from the model's rest state at the record's first sample (as
// `mrid validate`) and are scored as NRMSE over the held-out window.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "fit/degree_search.h"
#include "fit/family_fit.h"

namespace mrid {

struct FamilyScore {
  std::string family;
  int parameters = 0;         // per-run parameters
  int coefficients = 0;       // of the joint current-dependent model
  double fit_rmse_n = 0.0;    // the joint model fitted to every run
  double fit_nrmse = 0.0;     // mean over runs of the per-run fits' NRMSE
  double cv_nrmse = 0.0;      // mean over held-out runs (or windows)
  double cv_nrmse_worst = 0.0;
  bool converged = false;     // every per-run and joint fit, folds included
  double seconds = 0.0;
  std::string error;          // a family that could not be fitted (then not chosen)
};

struct ModelSelection {
  std::string method;  // "leave one stroke out", "held-out cycles", "5 time blocks" or "5 time blocks and …"
  int folds = 0;
  std::vector<FamilyScore> scores;  // in registry order
  std::string chosen;
  // The chosen family's polynomial degrees in I, searched by the same
  // cross-validation (fit/degree_search.h); the family's fit in `fits` is
  // then the joint model of the chosen degrees.
  std::optional<DegreeSearch> degrees;
  double seconds = 0.0;  // the whole choice: every family, the folds, the degree search
  std::string BriefReport() const;
};

// Fits every family (all runs) and cross-validates it. `fits` receives each
// family's full fit in registry order (the thesis model's through the generic
// fitter; callers refit it with its own when it is chosen). The choice: the
// lowest cv_nrmse; a family within 1 % (relative) of it with fewer joint
// coefficients is preferred — the data cannot tell them apart. Then the
// chosen family's degrees are searched (fit/degree_search.h) and its joint
// model refitted with them.
ModelSelection choose_model(const std::vector<ConditionedRun>& runs, const FamilyFitOptions& options,
                            std::vector<FamilyFitSummary>& fits);

}  // namespace mrid
