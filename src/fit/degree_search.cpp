#include "fit/degree_search.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>

#include "core/parallel.h"

namespace mrid {

namespace {

// Within this fraction of the best mean held-out NRMSE, the layout with
// fewer coefficients is kept (as the family choice's rule).
constexpr double kTie = 0.01;

// A trial this much (relative) above the best mean held-out NRMSE is not
// tried again in later rounds: lowering other degrees does not rescue it
// (fixtures/real: α → 0 and c2 → 0 scored 18–21 % against 8.9–9.3 % in every
// round), and each trial costs a joint fit per fold.
constexpr double kHopeless = 0.10;

// A trial's fold fits start next to their optimum (warm) and only rank
// layouts: they stop at a relative cost change of 1e-4 (the family choice's
// folds: 1e-6). On fixtures/real the search chose the same degrees at 1e-6,
// 1e-5 and 1e-4, its held-out scores within 0.005 of a point, in 4.3, 3.3
// and 2.1 s.
constexpr double kTrialFunctionTolerance = 1e-4;

using Layout = std::map<std::string, int>;
using Move = std::pair<std::string, int>;

int coefficient_count(const Layout& layout) {
  int n = 0;
  for (const auto& [name, degree] : layout) n += degree + 1;
  return n;
}

struct Score {
  double mean = NAN, worst = NAN;
  std::string error;
  std::vector<FamilyModel> models;  // per fold: the next round's warm starts
};

// The trials of a round: each searchable parameter's degree lowered by one,
// and to 0, except the hopeless ones.
std::vector<Move> moves(const Family& family, const Layout& layout, const FamilyFitOptions& o,
                        const std::set<Move>& hopeless) {
  std::vector<Move> out;
  auto add = [&](const std::string& name, int degree) {
    if (!hopeless.count({name, degree})) out.emplace_back(name, degree);
  };
  for (const ParameterSpec& p : family.parameters()) {
    const int d = layout.at(p.name);
    if (d == 0 || o.degrees.count(p.name)) continue;
    add(p.name, d - 1);
    if (d > 1) add(p.name, 0);
  }
  return out;
}

// Every layout's folds refitted from `warm` (per fold: the joint model of
// the layout the trials lower), as jobs of one thread on the cores.
std::vector<Score> score_layouts(const Family& family, const std::vector<Layout>& layouts,
                                 const std::vector<Fold>& folds, const std::vector<FoldResult>& start,
                                 const std::vector<FamilyModel>& warm, const FamilyFitOptions& o) {
  const std::size_t n_folds = folds.size(), jobs = layouts.size() * n_folds;
  std::vector<FoldResult> results(jobs);
  std::vector<std::string> errors(jobs);
  parallel_for(jobs, thread_count(o.threads, jobs), [&](std::size_t q) {
    const std::size_t l = q / n_folds, f = q % n_folds;
    try {
      FamilyFitOptions trial = with_degrees(o, layouts[l]);
      trial.function_tolerance = kTrialFunctionTolerance;
      results[q] = fit_fold(family, folds[f], start[f].train_fits, trial, nullptr, &warm[f]);
    } catch (const std::exception& e) {
      errors[q] = e.what();
    }
  });
  std::vector<Score> scores(layouts.size());
  for (std::size_t l = 0; l < layouts.size(); ++l) {
    std::vector<double> held;
    for (std::size_t f = 0; f < n_folds; ++f) {
      const std::size_t q = l * n_folds + f;
      if (!errors[q].empty() && scores[l].error.empty()) scores[l].error = errors[q];
      held.insert(held.end(), results[q].nrmse.begin(), results[q].nrmse.end());
      scores[l].models.push_back(std::move(results[q].model));
    }
    scores[l].mean = mean_of(held);
    scores[l].worst = worst_of(held);
    if (scores[l].error.empty() && !std::isfinite(scores[l].mean)) scores[l].error = "no finite held-out score";
  }
  return scores;
}

}  // namespace

std::vector<std::pair<std::string, int>> varying_degrees(const std::map<std::string, int>& layout,
                                                         const Family* family) {
  std::vector<std::string> order;
  if (family)
    for (const ParameterSpec& p : family->parameters()) order.push_back(p.name);
  for (const auto& [name, degree] : layout)
    if (std::find(order.begin(), order.end(), name) == order.end()) order.push_back(name);
  std::vector<std::pair<std::string, int>> out;
  for (const std::string& name : order) {
    const auto it = layout.find(name);
    if (it != layout.end() && it->second > 0) out.emplace_back(name, it->second);
  }
  return out;
}

FamilyFitOptions with_degrees(FamilyFitOptions o, const std::map<std::string, int>& degrees) {
  for (const auto& [name, degree] : degrees) o.degrees[name] = degree;
  return o;
}

DegreeSearch search_degrees(const Family& family, const std::vector<Fold>& folds,
                            const std::vector<FoldResult>& start, const std::vector<double>& currents,
                            const FamilyFitOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  DegreeSearch s;
  const std::vector<int> degrees = joint_degrees(family, o, currents);
  for (int j = 0; j < family.parameter_count(); ++j) {
    const std::string& name = family.parameters()[static_cast<std::size_t>(j)].name;
    s.start[name] = degrees[static_cast<std::size_t>(j)];
    if (o.degrees.count(name)) s.fixed.push_back(name);
  }
  std::vector<double> held;
  for (const FoldResult& r : start) held.insert(held.end(), r.nrmse.begin(), r.nrmse.end());
  s.start_cv_nrmse = s.cv_nrmse = mean_of(held);
  s.start_cv_nrmse_worst = s.cv_nrmse_worst = worst_of(held);
  s.start_coefficients = s.coefficients = coefficient_count(s.start);
  s.chosen = s.start;
  double best = s.cv_nrmse;
  std::vector<FamilyModel> warm;
  for (const FoldResult& r : start) warm.push_back(r.model);
  std::set<Move> hopeless;
  for (int round = 1; std::isfinite(best); ++round) {
    const std::vector<Move> trial_moves = moves(family, s.chosen, o, hopeless);
    if (trial_moves.empty()) break;
    std::vector<Layout> layouts;
    for (const auto& [name, degree] : trial_moves) {
      layouts.push_back(s.chosen);
      layouts.back()[name] = degree;
    }
    const std::vector<Score> scores = score_layouts(family, layouts, folds, start, warm, o);
    std::size_t pick = layouts.size();
    const std::size_t first = s.trials.size();
    for (std::size_t l = 0; l < layouts.size(); ++l) {
      DegreeTrial t{round, trial_moves[l].first, trial_moves[l].second, coefficient_count(layouts[l]),
                    scores[l].mean, scores[l].worst, false, scores[l].error};
      s.trials.push_back(t);
      if (!t.error.empty() || t.cv_nrmse > (1.0 + kHopeless) * best) {
        hopeless.insert(trial_moves[l]);
        continue;
      }
      // Lowest mean; a tie goes to fewer coefficients, then to the first.
      if (pick == layouts.size() || t.cv_nrmse < scores[pick].mean ||
          (t.cv_nrmse == scores[pick].mean && t.coefficients < coefficient_count(layouts[pick])))
        pick = l;
    }
    if (pick == layouts.size() || !(scores[pick].mean <= (1.0 + kTie) * best)) break;
    s.trials[first + pick].accepted = true;
    s.chosen = layouts[pick];
    warm = scores[pick].models;
    s.cv_nrmse = scores[pick].mean;
    s.cv_nrmse_worst = scores[pick].worst;
    s.coefficients = coefficient_count(s.chosen);
    best = std::min(best, s.cv_nrmse);
  }
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

}  // namespace mrid
