// `--model auto`'s second stage: the chosen family's current dependence,
// chosen by the same cross-validation as the family. Each parameter's
// polynomial in I defaults to its family's degree (cubic for most), which
// five currents allow but the data may not support: on the real campaign
// (fixtures/real), boucwen-tanh's cubic c0(I), fitted to strokes up to
// 63 mm/s, predicted the 123 mm/s stroke at 1 A 21 % off; with c0 the same
// at every current, 5 %.
//
// Greedy backward search: each round tries, for every parameter, its degree
// lowered by one and lowered to 0 (one parameter at a time), refits the
// folds' joint models, and keeps the trial with the lowest mean held-out
// NRMSE when it is within 1 % of the best layout scored so far (as in the
// family choice, a simpler model the data cannot tell from the best is
// preferred: every trial is simpler than the layout it lowers, and the
// simpler one extrapolates less wildly). It stops when no trial qualifies.
// A trial more than 10 % above the best is not tried again in later rounds.
// Parameters whose degree the user set are not searched.
#pragma once
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "fit/folds.h"

namespace mrid {

struct DegreeTrial {
  int round = 0;           // 1, 2, …
  std::string parameter;   // the parameter whose degree the trial lowers
  int degree = 0;          // to this
  int coefficients = 0;    // of the trial's joint model (campaign's currents)
  double cv_nrmse = 0.0, cv_nrmse_worst = 0.0;
  bool accepted = false;
  std::string error;       // a fold that could not be fitted (trial not scored)
};

struct DegreeSearch {
  std::map<std::string, int> start, chosen;  // every parameter's degree
  std::vector<std::string> fixed;            // set by the user: not searched
  int start_coefficients = 0, coefficients = 0;
  double start_cv_nrmse = 0.0, start_cv_nrmse_worst = 0.0;
  double cv_nrmse = 0.0, cv_nrmse_worst = 0.0;  // of the chosen layout
  std::vector<DegreeTrial> trials;
  double seconds = 0.0;  // wall
  // Why the search's degrees were not applied (the campaign's refit failed,
  // or thesis-model options need the thesis fitter); `chosen` is `start` then.
  std::string note;
  bool changed() const { return chosen != start; }
  // Back to the family's degrees, saying why.
  void revert(const std::string& why) {
    note = why;
    chosen = start;
    coefficients = start_coefficients;
    cv_nrmse = start_cv_nrmse;
    cv_nrmse_worst = start_cv_nrmse_worst;
  }
};

// `start`: the family's folds as the family choice scored them (per fold:
// its training runs' fits, joint model and held-out scores). Each trial's
// fold fits start from the fold's model of the layout it lowers.
DegreeSearch search_degrees(const Family& family, const std::vector<Fold>& folds,
                            const std::vector<FoldResult>& start, const std::vector<double>& currents,
                            const FamilyFitOptions& options);

// The parameters of `layout` whose degree is above 0, in `family`'s
// parameter order (names it does not have, or every name without a family,
// in the layout's order): what the summaries list.
std::vector<std::pair<std::string, int>> varying_degrees(const std::map<std::string, int>& layout,
                                                         const Family* family);

// Fit options whose degrees are `degrees` (with the options' own).
FamilyFitOptions with_degrees(FamilyFitOptions options, const std::map<std::string, int>& degrees);

}  // namespace mrid
