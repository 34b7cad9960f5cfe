// `--model auto`'s degree search (fit/degree_search.h) on the real recordings
// in fixtures/real: boucwen-tanh, leave one stroke out. Every family default
// is cubic in I; fitted to two strokes, its cubic c0(I) predicts the third
// (the 123 mm/s stroke, beyond the others' 63 mm/s) 21 % off at 1 A.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "fit/degree_search.h"
#include "fit/fit_json.h"
#include "fit/pipeline.h"
#include "fit/validate.h"

using namespace mrid;

namespace {

const std::filesystem::path kReal = std::filesystem::path(MRID_SOURCE_DIR) / "fixtures" / "real";

}  // namespace

TEST_CASE("real sine recordings: degrees chosen by leave-one-stroke-out predict held-out strokes better",
          "[real][fit]") {
  const Family& family = *find_family("boucwen-tanh");
  const std::vector<ConditionedRun> runs = condition_campaign(load_campaign(kReal), condition_options({}));
  FamilyFitOptions o;
  std::vector<FamilyRunFit> run_fits;
  for (const ConditionedRun& r : runs) run_fits.push_back(fit_family_run(family, r, o));
  const std::vector<Fold> folds = stroke_folds(runs);
  REQUIRE(folds.size() == 3);
  std::vector<FoldResult> start;
  for (const Fold& f : folds) {
    bool converged = true;
    start.push_back(fit_fold(family, f, fold_train_fits(family, f, run_fits, o, converged), o, nullptr));
  }
  const DegreeSearch d = search_degrees(family, folds, start, currents_of(runs), o);
  INFO("start " << 100 * d.start_cv_nrmse << " %, worst " << 100 * d.start_cv_nrmse_worst << " %; chosen "
                << 100 * d.cv_nrmse << " %, worst " << 100 * d.cv_nrmse_worst << " %");
  // Measured: mean 9.20 → 8.80 %, worst 21.0 → 16.3 % (c0 and k0 constant,
  // A and c2 linear, α cubic). The bounds leave room for other machines'
  // rounding in ~30 greedy fits without letting the c0 extrapolation back.
  CHECK(d.changed());
  CHECK(d.cv_nrmse < d.start_cv_nrmse - 0.002);
  CHECK(d.cv_nrmse_worst < 0.18);
  CHECK(d.start_cv_nrmse_worst > 0.20);
  CHECK(d.chosen.at("c0") == 0);  // the parameter that extrapolated wildly
  CHECK(d.coefficients < d.start_coefficients);
  for (const auto& [name, degree] : d.chosen) CHECK(degree <= d.start.at(name));

  // A user reproduces the score with `mrid fit --degree …` on two strokes and
  // `mrid validate` on the third: cold starts, the campaign's tolerance. The
  // search's warm-started trial folds stop at a relative cost change of 1e-4;
  // the held-out NRMSE of the two agree to 0.001 of a point (measured); the
  // margins, 0.05 and 0.2 of a point, leave room for other machines' rounding.
  const FamilyFitOptions chosen = with_degrees(o, d.chosen);
  std::vector<double> held;
  for (const Fold& f : folds) {
    std::vector<FamilyRunFit> train;
    for (std::size_t i : f.train_index) train.push_back(run_fits[i]);
    const FamilyJointFit joint = fit_family_joint_stage(family, f.train, train, chosen);
    for (const ConditionedRun& t : f.test) held.push_back(validate_run(joint.model, t).scores.nrmse);
  }
  CHECK(mean_of(held) == Approx(d.cv_nrmse).margin(5e-4));
  CHECK(*std::max_element(held.begin(), held.end()) == Approx(d.cv_nrmse_worst).margin(2e-3));
}

TEST_CASE("fit.json keeps the degree search for mrid report", "[fit]") {
  ModelSelection sel;
  sel.method = "leave one stroke out";
  sel.folds = 3;
  sel.chosen = "boucwen-tanh";
  DegreeSearch d;
  d.start = {{"A", 3}, {"c0", 3}, {"f0", 0}};
  d.chosen = {{"A", 1}, {"c0", 0}, {"f0", 0}};
  d.fixed = {"f0"};
  d.start_coefficients = 9, d.coefficients = 4;
  d.start_cv_nrmse = 0.0931, d.start_cv_nrmse_worst = 0.2109, d.cv_nrmse = 0.0894, d.cv_nrmse_worst = 0.1668;
  d.trials = {{1, "c0", 0, 6, 0.0899, 0.158, true, ""}, {1, "A", 2, 8, 0.0934, 0.211, false, "a fold failed"}};
  d.seconds = 2.5;
  sel.degrees = d;
  FitRecord r;
  r.campaign_name = "c";
  r.selection = sel;
  r.family = FamilyFitSummary{};
  r.family->family = find_family("boucwen-tanh");
  r.family->joint.model.family = r.family->family;
  for (const ParameterSpec& p : r.family->family->parameters()) {
    r.family->joint.model.coefficients.push_back({1.0});
    r.family->joint.model.log_link.push_back(p.log_link);
  }
  const FitRecord back = fit_record_from_json(to_json(r), "fit.json");
  REQUIRE(back.selection);
  REQUIRE(back.selection->degrees);
  const DegreeSearch& b = *back.selection->degrees;
  CHECK(b.start == d.start);
  CHECK(b.chosen == d.chosen);
  CHECK(b.fixed == d.fixed);
  CHECK(b.coefficients == 4);
  CHECK(b.cv_nrmse_worst == d.cv_nrmse_worst);
  REQUIRE(b.trials.size() == 2);
  CHECK(b.trials[0].accepted);
  CHECK(b.trials[1].parameter == "A");
  CHECK(b.trials[1].error == "a fold failed");
  CHECK(b.trials[1].cv_nrmse == d.trials[1].cv_nrmse);
}
