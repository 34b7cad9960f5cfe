#include "fit/folds.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/number_text.h"
#include "fit/pipeline.h"
#include "fit/validate.h"

namespace mrid {

std::vector<Fold> stroke_folds(const std::vector<ConditionedRun>& runs) {
  std::vector<Fold> folds;
  for (const Stroke& s : distinct_strokes(runs)) {
    Fold f;
    for (std::size_t i = 0; i < runs.size(); ++i) {
      const bool held = same_stroke({runs[i].stroke_frequency_hz, runs[i].stroke_amplitude_mm}, s);
      (held ? f.test : f.train).push_back(runs[i]);
      if (!held) f.train_index.push_back(i);
    }
    folds.push_back(std::move(f));
  }
  return folds;
}

Fold cycle_fold(const std::vector<ConditionedRun>& runs) {
  Fold f;
  for (const ConditionedRun& r : runs) {
    ConditionedRun train = r, test = r;
    const Eigen::Index cycles = std::max(1, r.span.cycles);
    const Eigen::Index per = r.span.count / cycles;
    const Eigen::Index keep = r.span.cycles >= 2 ? (cycles / 2) * per : r.span.count / 2;
    train.span = {r.span.first, keep, r.span.cycles >= 2 ? static_cast<int>(cycles / 2) : 0};
    test.span = {r.span.first + keep, r.span.count - keep,
                 r.span.cycles >= 2 ? static_cast<int>(cycles - cycles / 2) : 0};
    f.train.push_back(std::move(train));
    f.test.push_back(std::move(test));
  }
  return f;
}

bool blocked_run(const ConditionedRun& run) { return !run.has_stroke || has_varying_current(run); }

std::vector<Fold> time_block_folds(const std::vector<ConditionedRun>& runs, int blocks, double min_block_s) {
  for (const ConditionedRun& r : runs)
    if (blocked_run(r) && r.span.count < blocks * min_block_s * r.sample_rate_hz)
      throw Error(run_name(r) + ": its fitted window of " + general_text(r.span.count / r.sample_rate_hz) +
                  " s is too short for " + std::to_string(blocks) + " cross-validation blocks of at least " +
                  general_text(min_block_s) + " s");
  std::vector<Fold> folds(static_cast<std::size_t>(blocks));
  for (std::size_t b = 0; b < folds.size(); ++b)
    for (std::size_t i = 0; i < runs.size(); ++i) {
      const ConditionedRun& r = runs[i];
      if (!blocked_run(r)) {
        folds[b].train.push_back(r);
        continue;
      }
      const Eigen::Index size = r.span.count / blocks, first = r.span.first;
      const Eigen::Index from = first + static_cast<Eigen::Index>(b) * size;
      const Eigen::Index to = b + 1 == folds.size() ? first + r.span.count : from + size;
      const auto piece = [&](Eigen::Index a, Eigen::Index z) {
        ConditionedRun p = r;
        p.span = {a, z - a, 0};
        return p;
      };
      folds[b].test.push_back(piece(from, to));
      if (from > first) folds[b].train.push_back(piece(first, from));
      if (to < first + r.span.count) folds[b].train.push_back(piece(to, first + r.span.count));
    }
  return folds;
}

namespace {

// A fold's fit only scores the family: it stops at Ceres's default relative
// cost change, 1e-6 (the campaign's own fits go on to 1e-10). On the real
// campaign, the last 14 of a Spencer joint fit's 26 iterations lowered its
// cost by 3.5e-5 in all, sliding along the directions the data barely see.
constexpr double kFoldFunctionTolerance = 1e-6;

FamilyFitOptions fold_options(FamilyFitOptions o) {
  o.threads = 1;  // folds are jobs of one thread each
  o.function_tolerance = std::max(o.function_tolerance, kFoldFunctionTolerance);
  return o;
}

// `m` with each polynomial of higher degree than `degrees` refitted through
// its own values at `currents` (least squares, in the link's space).
FamilyModel lowered(FamilyModel m, const std::vector<int>& degrees, const std::vector<double>& currents) {
  for (std::size_t j = 0; j < m.coefficients.size(); ++j) {
    std::vector<double>& c = m.coefficients[j];
    if (static_cast<int>(c.size()) <= degrees[j] + 1) continue;
    std::vector<double> values;
    for (double I : currents) values.push_back(Polynomial{c}(I));
    c = fit_polynomial(currents, values, std::vector<double>(currents.size(), 1.0), degrees[j]).poly.coefficients;
  }
  return m;
}

}  // namespace

std::vector<FamilyRunFit> fold_train_fits(const Family& family, const Fold& fold,
                                          const std::vector<FamilyRunFit>& run_fits,
                                          const FamilyFitOptions& o, bool& converged) {
  std::vector<FamilyRunFit> fits;
  converged = true;
  if (!fold.train_index.empty()) {
    for (std::size_t i : fold.train_index) fits.push_back(run_fits[i]);
    return fits;
  }
  const FamilyFitOptions single = fold_options(o);
  for (const ConditionedRun& r : fold.train) {
    fits.push_back(fit_family_run(family, r, single));
    converged = converged && fits.back().converged;
  }
  return fits;
}

FoldResult fit_fold(const Family& family, const Fold& fold, std::vector<FamilyRunFit> train_fits,
                    const FamilyFitOptions& o, const FamilyModel* nested_joint, const FamilyModel* warm) {
  FamilyJointFit joint;
  if (warm && fold.train.size() > 1) {
    const std::vector<double> I = distinct_currents(currents_of(fold.train));
    joint = fit_family_joint(fold.train, lowered(*warm, joint_degrees(family, o, I), I), fold_options(o));
  } else {
    joint = fit_family_joint_stage(family, fold.train, train_fits, fold_options(o), nested_joint);
  }
  FoldResult r;
  r.seconds = joint.seconds;
  r.converged = joint.converged;
  r.model = joint.model;
  r.train_fits = std::move(train_fits);
  for (const ConditionedRun& t : fold.test) r.nrmse.push_back(validate_run(joint.model, t).scores.nrmse);
  return r;
}

double worst_of(const std::vector<double>& v) {
  return v.empty() ? NAN : *std::max_element(v.begin(), v.end());
}

double mean_of(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? NAN : s / static_cast<double>(v.size());
}

}  // namespace mrid
