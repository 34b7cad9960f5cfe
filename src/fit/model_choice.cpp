#include "fit/model_choice.h"

#include <chrono>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>

#include "core/parallel.h"
#include "core/error.h"
#include "fit/folds.h"
#include "fit/pipeline.h"
#include "fit/validate.h"

namespace mrid {

namespace {

// The fold's per-run fits (fitted here for held-out cycles) and its joint
// model, scored on the held-out runs.
FoldResult run_fold(const Family& family, const Fold& fold, const std::vector<FamilyRunFit>& run_fits,
                    const FamilyFitOptions& o, const FamilyModel* nested_joint) {
  bool runs_converged = true;
  std::vector<FamilyRunFit> train = fold_train_fits(family, fold, run_fits, o, runs_converged);
  FoldResult r = fit_fold(family, fold, std::move(train), o, nested_joint);
  r.converged = r.converged && runs_converged;
  return r;
}

// Job indices 0 … count−1 by decreasing estimated cost.
template <class Cost>
std::vector<std::size_t> longest_first(std::size_t count, Cost&& cost) {
  std::vector<std::size_t> order(count);
  std::vector<double> c(count);
  for (std::size_t q = 0; q < count; ++q) order[q] = q, c[q] = cost(q);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return c[a] > c[b]; });
  return order;
}

std::string layout_text(const std::map<std::string, int>& layout, const Family* family) {
  std::string t;
  for (const auto& [name, degree] : varying_degrees(layout, family))
    t += (t.empty() ? "" : " ") + name + "=" + std::to_string(degree);
  return t.empty() ? "none" : t;
}

std::string degree_report(const DegreeSearch& d, const std::string& chosen) {
  const Family* family = find_family(chosen);
  std::ostringstream o;
  char line[256];
  std::string fixed;
  for (const std::string& name : d.fixed) fixed += (fixed.empty() ? "; kept as set: " : ", ") + name;
  std::snprintf(line, sizeof line, "degrees in I of %s by the same cross-validation (%zu trials, %.2f s%s):\n",
                chosen.c_str(), d.trials.size(), d.seconds, fixed.c_str());
  o << line;
  std::snprintf(line, sizeof line, "  start   %-40s %3d coeffs  cv %.3f %%, worst %.3f %%\n",
                layout_text(d.start, family).c_str(), d.start_coefficients, 100 * d.start_cv_nrmse,
                100 * d.start_cv_nrmse_worst);
  o << line;
  for (const DegreeTrial& t : d.trials)
    if (t.accepted) {
      std::snprintf(line, sizeof line, "  round %d: %s -> %d%*s cv %.3f %%, worst %.3f %%\n", t.round,
                    t.parameter.c_str(), t.degree, std::max(1, 30 - static_cast<int>(t.parameter.size())),
                    "", 100 * t.cv_nrmse, 100 * t.cv_nrmse_worst);
      o << line;
    }
  std::snprintf(line, sizeof line, "  chosen  %-40s %3d coeffs  cv %.3f %%, worst %.3f %%\n",
                layout_text(d.chosen, family).c_str(), d.coefficients, 100 * d.cv_nrmse, 100 * d.cv_nrmse_worst);
  o << line;
  if (!d.note.empty()) o << "  not applied: " << d.note << "\n";
  return o.str();
}

// Records without a stroke, or with a varying current, are cut into this
// many time blocks of at least a second each: many times the slowest
// dynamics a family has (the current driver's lag, ~5 ms), and the band of a
// white-noise stroke (≥ 0.5 Hz) visited within each.
constexpr int kTimeBlocks = 5;
constexpr double kMinBlockSeconds = 1.0;

std::vector<Fold> choice_folds(const std::vector<ConditionedRun>& runs, std::string& method) {
  const bool strokes_only = std::none_of(runs.begin(), runs.end(), blocked_run);
  const bool blocks_only = std::all_of(runs.begin(), runs.end(), blocked_run);
  std::vector<Fold> folds;
  if (!strokes_only) {
    folds = time_block_folds(runs, kTimeBlocks, kMinBlockSeconds);
    method = std::to_string(kTimeBlocks) + " time blocks";
    if (blocks_only) return folds;
    method += " and ";
  }
  if (distinct_strokes(runs).size() > 1) {
    method += "leave one stroke out";
    for (Fold& f : stroke_folds(runs)) folds.push_back(std::move(f));
  } else {
    method += "held-out cycles";
    folds.push_back(cycle_fold(runs));
  }
  return folds;
}

}  // namespace

ModelSelection choose_model(const std::vector<ConditionedRun>& runs, const FamilyFitOptions& o,
                            std::vector<FamilyFitSummary>& fits) {
  const auto t0 = std::chrono::steady_clock::now();
  ModelSelection sel;
  const std::vector<Fold> folds = choice_folds(runs, sel.method);
  sel.folds = static_cast<int>(folds.size());
  const auto& families = model_families();
  fits.assign(families.size(), FamilyFitSummary{});
  sel.scores.resize(families.size());
  auto nested_index = [&](std::size_t k) -> std::optional<std::size_t> {
    for (std::size_t i = 0; i < families.size(); ++i)
      if (families[i] == families[k]->nested() && sel.scores[i].error.empty()) return i;
    return std::nullopt;
  };
  const std::size_t n = runs.size(), n_folds = folds.size();
  std::vector<FoldResult> results(families.size() * n_folds);
  std::vector<std::string> errors(results.size());
  FamilyFitOptions single = o;
  single.threads = 1;
  // Every fit is a job of one thread, and the jobs of a stage run together:
  // per family, 15 per-run fits of very different lengths on 2 threads, or
  // 3 folds, would leave a core idle. Families that extend another start
  // from its fits: those go second.
  for (const bool second : {false, true}) {
    std::vector<std::size_t> phase;
    for (std::size_t k = 0; k < families.size(); ++k)
      if ((families[k]->nested() != nullptr) == second) phase.push_back(k);
    for (std::size_t k : phase) {
      sel.scores[k].family = families[k]->name();
      sel.scores[k].parameters = families[k]->parameter_count();
      fits[k].family = families[k];
      fits[k].runs.resize(n);
    }
    std::vector<std::string> run_errors(phase.size() * n);
    // Longest first, so that no long fit starts last while a core idles.
    const auto by_length = longest_first(run_errors.size(), [&](std::size_t q) {
      return static_cast<double>(runs[q % n].span.count);
    });
    parallel_for(run_errors.size(), thread_count(o.threads, run_errors.size()), [&](std::size_t job) {
      const std::size_t q = by_length[job], k = phase[q / n], i = q % n;
      const auto inner = nested_index(k);
      try {
        fits[k].runs[i] = fit_family_run(*families[k], runs[i], single, inner ? &fits[*inner].runs[i] : nullptr);
      } catch (const std::exception& e) {
        run_errors[q] = e.what();
      }
    });
    for (std::size_t q = 0; q < run_errors.size(); ++q)
      if (!run_errors[q].empty() && sel.scores[phase[q / n]].error.empty()) sel.scores[phase[q / n]].error = run_errors[q];
    // The campaign's joint fit (job 0 of a family) and each fold's.
    const std::size_t per_family = 1 + n_folds;
    std::vector<std::string> joint_errors(phase.size());
    // A joint fit's cost follows its family's per-run fits of the same runs.
    const auto by_cost = longest_first(phase.size() * per_family, [&](std::size_t q) {
      const std::size_t k = phase[q / per_family], f = q % per_family;
      const bool all_runs = f == 0 || folds[f - 1].train_index.empty();  // the campaign, or held-out cycles
      double cost = 0.0;
      if (all_runs)
        for (const FamilyRunFit& r : fits[k].runs) cost += r.seconds;
      else
        for (std::size_t i : folds[f - 1].train_index) cost += fits[k].runs[i].seconds;
      return cost;
    });
    parallel_for(phase.size() * per_family, thread_count(o.threads, phase.size() * per_family), [&](std::size_t job) {
      const std::size_t q = by_cost[job], p = q / per_family, k = phase[p], f = q % per_family;
      if (!sel.scores[k].error.empty()) return;
      const auto inner = nested_index(k);
      if (f == 0) {
        try {
          fits[k].joint = fit_family_joint_stage(*families[k], runs, fits[k].runs, single,
                                                 inner ? &fits[*inner].joint.model : nullptr);
        } catch (const std::exception& e) {
          joint_errors[p] = e.what();
        }
        return;
      }
      const std::size_t j = k * n_folds + f - 1;
      try {
        const std::size_t nj = inner ? *inner * n_folds + f - 1 : 0;
        const FamilyModel* nested = inner && errors[nj].empty() ? &results[nj].model : nullptr;
        results[j] = run_fold(*families[k], folds[f - 1], fits[k].runs, o, nested);
      } catch (const std::exception& e) {
        errors[j] = e.what();
      }
    });
    for (std::size_t p = 0; p < phase.size(); ++p) {
      const std::size_t k = phase[p];
      if (!joint_errors[p].empty() && sel.scores[k].error.empty()) sel.scores[k].error = joint_errors[p];
      fits[k].seconds = fits[k].joint.seconds;
      for (const FamilyRunFit& r : fits[k].runs) fits[k].seconds += r.seconds;
    }
  }
  for (std::size_t k = 0; k < families.size(); ++k) {
    FamilyScore& s = sel.scores[k];
    if (!s.error.empty()) continue;
    std::vector<double> held;
    bool converged = fits[k].all_converged();
    s.seconds = fits[k].seconds;
    for (std::size_t f = 0; f < folds.size(); ++f) {
      const std::size_t j = k * n_folds + f;
      if (!errors[j].empty() && s.error.empty()) s.error = errors[j];
      held.insert(held.end(), results[j].nrmse.begin(), results[j].nrmse.end());
      converged = converged && results[j].converged;
      s.seconds += results[j].seconds;
    }
    s.coefficients = fits[k].joint.model.coefficient_count();
    s.fit_rmse_n = fits[k].joint.rmse_n;
    std::vector<double> per_run;
    for (const auto& r : fits[k].runs) per_run.push_back(r.nrmse);
    s.fit_nrmse = mean_of(per_run);
    s.cv_nrmse = mean_of(held);
    s.cv_nrmse_worst = worst_of(held);
    s.converged = converged;
    if (!std::isfinite(s.cv_nrmse) && s.error.empty()) s.error = "cross-validation gave no finite score";
  }
  const FamilyScore* best = nullptr;
  for (const FamilyScore& s : sel.scores)
    if (s.error.empty() && (!best || s.cv_nrmse < best->cv_nrmse)) best = &s;
  if (!best) throw Error("--model auto: no model family could be fitted and cross-validated");
  const FamilyScore* chosen = best;
  for (const FamilyScore& s : sel.scores)
    if (s.error.empty() && s.cv_nrmse <= 1.01 * best->cv_nrmse && s.coefficients < chosen->coefficients)
      chosen = &s;
  sel.chosen = chosen->family;
  const std::size_t c = static_cast<std::size_t>(chosen - sel.scores.data());
  std::vector<FoldResult> chosen_folds(results.begin() + static_cast<std::ptrdiff_t>(c * n_folds),
                                       results.begin() + static_cast<std::ptrdiff_t>((c + 1) * n_folds));
  const auto inner = nested_index(c);
  sel.degrees = search_degrees(*families[c], folds, chosen_folds, currents_of(runs), o);
  if (sel.degrees->changed()) {
    try {
      fits[c].joint = fit_family_joint_stage(*families[c], runs, fits[c].runs, with_degrees(o, sel.degrees->chosen),
                                             inner ? &fits[*inner].joint.model : nullptr);
    } catch (const std::exception& e) {  // the family's degrees' fit stands
      sel.degrees->revert(std::string("the campaign's joint fit of the chosen degrees failed: ") + e.what());
    }
  }
  sel.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sel;
}

std::string ModelSelection::BriefReport() const {
  std::ostringstream o;
  char line[256];
  o << "model choice by cross-validation (" << method << ", " << folds << " fold" << (folds == 1 ? "" : "s") << "):\n";
  std::snprintf(line, sizeof line, "  %-14s %6s %6s %10s %9s %9s %10s %9s\n", "family", "params", "coeffs",
                "fit nrmse%", "joint N", "cv nrmse%", "cv worst%", "seconds");
  o << line;
  for (const FamilyScore& s : scores) {
    if (!s.error.empty()) {
      o << "  " << s.family << ": not scored (" << s.error << ")\n";
      continue;
    }
    std::snprintf(line, sizeof line, "  %-14s %6d %6d %10.3f %9.3f %9.3f %10.3f %9.2f%s%s\n", s.family.c_str(),
                  s.parameters, s.coefficients, 100 * s.fit_nrmse, s.fit_rmse_n, 100 * s.cv_nrmse,
                  100 * s.cv_nrmse_worst, s.seconds, s.converged ? "" : "  (not all converged)",
                  s.family == chosen ? "  <- chosen" : "");
    o << line;
  }
  if (degrees) o << degree_report(*degrees, chosen);
  std::snprintf(line, sizeof line, "model choice: %.1f s in all (every family, its folds, the degree search)\n",
                seconds);
  o << line;
  return o.str();
}

}  // namespace mrid
