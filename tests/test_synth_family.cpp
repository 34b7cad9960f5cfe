// Every family's synthetic campaign (mrid synth --model NAME: the bench's
// stroke, currents and noise), fitted with that family from the written .mat
// files: the targets — identifiable parameters within 2 % and the
// joint model's steady loops within 0.5 % of peak force of the truth's.
#include <catch2/catch.hpp>
#include <cmath>

#include "fit/family_fit.h"
#include "fit/pipeline.h"
#include "model/family/family.h"
#include "synthetic/family_synth.h"
#include "test_io_support.h"

using namespace mrid;

namespace {

// The last of 12 cycles of the 4 Hz, 4 mm stroke at 4 kHz from rest.
Eigen::VectorXd steady_loop(const Family& f, const std::vector<double>& theta) {
  const double fs = 4000.0, w = 2 * M_PI * 4.0;
  const Eigen::Index cycle = 1000, n = 12 * cycle + 1;
  Eigen::VectorXd x(n), v(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    x[k] = 4.0 * std::sin(w * k / fs);
    v[k] = 4.0 * w * std::cos(w * k / fs);
  }
  return simulate_force(f, theta, {x.data(), v.data(), n, n - cycle, 1.0 / fs});
}

}  // namespace

TEST_CASE("each family's synthetic campaign is recovered by its own fit") {
  for (const Family* f : model_families()) {
    INFO(f->name());
    const FamilyModel truth = default_family_truth(*f);
    SynthOptions o;  // the fixtures' bench: 800 Hz, 2.5 s, 12 currents, bench noise
    if (f->name() == "spencer") o.currents_a = {0.0, 0.2, 0.4, 0.6, 0.8, 1.0};  // CVODES truth is slow
    mrid::testing::TempDir dir;
    write_family_campaign(truth, o, dir.path() / f->name());
    CampaignSettings s;
    s.fit.model = f->name();
    const FitRecord r = fit_campaign_record(load_campaign(dir.path() / f->name()), s, "test");
    // The thesis model keeps its own fitter; seen through the family interface.
    const FamilyFitSummary fit = r.family ? *r.family : as_family_summary(r.summary);
    CHECK(fit.all_converged());
    for (const FamilyRunFit& run : fit.runs) {
      const std::vector<double> t = truth.at(run.current_a);
      // Peak force of this run's truth loop: the scale the 0.5 % is of.
      const Eigen::VectorXd loop_truth = steady_loop(*f, t);
      const Eigen::VectorXd loop_joint = steady_loop(*f, fit.joint.model.at(run.current_a));
      const double peak = loop_truth.cwiseAbs().maxCoeff();
      INFO("I = " << run.current_a);
      CHECK((loop_joint - loop_truth).cwiseAbs().maxCoeff() < 0.005 * peak);
      // Parameters the data identify (no identifiability warning naming them,
      // and a size that matters) within 2 % or 3 standard errors: the bench
      // noise (3 N white, 2 N hum) leaves errors of a few tenths of a percent
      // on the well-determined ones.
      for (int j = 0; j < f->parameter_count(); ++j) {
        const ParameterSpec& spec = f->parameters()[static_cast<std::size_t>(j)];
        bool flagged = false;
        for (const std::string& why : run.identifiability.problems)
          flagged = flagged || why.rfind(spec.name + ":", 0) == 0 || why.rfind(spec.name + " and", 0) == 0 ||
                    why.find(" and " + spec.name + ":") != std::string::npos;
        if (flagged || !spec.size_matters) continue;
        INFO(spec.name << " fitted " << run.value[j] << " ± " << run.std_error[j] << ", truth " << t[j]);
        CHECK(std::abs(run.value[j] - t[j]) < std::max(0.02 * std::abs(t[j]), 3 * run.std_error[j]));
      }
    }
  }
}

TEST_CASE("model auto picks the family a synthetic campaign was made with") {
  // Six currents keep the five families' fits and cross-validation short; the
  // held-out half of every run's cycles is predicted by each joint model.
  // boucwen-power extends boucwen-tanh by one parameter (m, 0.6 in its
  // truth): the choice must see the bend, and not just take the larger model
  // (on boucwen-tanh's own campaign it ties, and the fewer coefficients win).
  for (const char* name : {"tanh", "boucwen-tanh", "boucwen-power"}) {
    INFO(name);
    const Family* f = find_family(name);
    REQUIRE(f);
    SynthOptions o;
    o.currents_a = {0.0, 0.2, 0.4, 0.6, 0.8, 1.0};
    mrid::testing::TempDir dir;
    write_family_campaign(default_family_truth(*f), o, dir.path() / name);
    CampaignSettings s;
    s.fit.model = "auto";
    const FitRecord r = fit_campaign_record(load_campaign(dir.path() / name), s, "test");
    REQUIRE(r.selection);
    CHECK(r.selection->method == "held-out cycles");
    CHECK(r.selection->chosen == name);
    REQUIRE(r.family);
    CHECK(r.family->family == f);
    CHECK(r.selection->scores.size() == model_families().size());
    // The degree search (fit/degree_search.h) lowers degrees the data do not
    // need, never below what the truth's loops need: α varies by 30 % over
    // the currents, and the joint model of the chosen degrees still meets
    // the 0.5 %-of-peak target against the truth's steady loops.
    REQUIRE(r.selection->degrees);
    const DegreeSearch& d = *r.selection->degrees;
    CHECK(d.chosen.at("alpha") >= 1);
    // Measured: tanh 15 → 10 (the truth's c, k, α are of degree 1, 2, 2),
    // boucwen-power 24 → 15.
    CHECK(d.coefficients < d.start_coefficients);
    const FamilyModel truth = default_family_truth(*f);
    for (const FamilyRunFit& run : r.family->runs) {
      const Eigen::VectorXd loop_truth = steady_loop(*f, truth.at(run.current_a));
      const Eigen::VectorXd loop_joint = steady_loop(*f, r.family->joint.model.at(run.current_a));
      INFO("I = " << run.current_a);
      CHECK((loop_joint - loop_truth).cwiseAbs().maxCoeff() < 0.005 * loop_truth.cwiseAbs().maxCoeff());
    }
  }
}

TEST_CASE("a joint fit with each run's residuals compressed by QR takes the same steps as one with them all") {
  // The compression keeps the cost, gradient and normal equations at every
  // Jacobian point, so Levenberg-Marquardt's path is the same up to rounding
  // in the order of sums (≈ 1e-12 relative per iteration, amplified by the
  // conditioning of the cubic-in-I coefficients: 1e-6 relative is far above
  // that and far below any change a different path would make).
  const Family& f = *find_family("boucwen-power");
  SynthOptions o;
  o.currents_a = {0.0, 0.2, 0.4, 0.6, 0.8, 1.0};
  mrid::testing::TempDir dir;
  write_family_campaign(default_family_truth(f), o, dir.path() / "c");
  const std::vector<ConditionedRun> runs = condition_campaign(load_campaign(dir.path() / "c"), condition_options({}));
  FamilyFitOptions full;
  full.compress_joint_residuals = false;
  const FamilyFitSummary a = fit_family_campaign(f, runs, FamilyFitOptions{});
  const FamilyFitSummary b = fit_family_campaign(f, runs, full);
  REQUIRE(a.joint.converged);
  REQUIRE(b.joint.converged);
  // The compression did happen: p + 1 residuals per run, against every sample.
  long samples = 0;
  for (const ConditionedRun& run : runs) samples += static_cast<long>(run.span.count);
  CHECK(a.joint.solver_residuals == static_cast<long>(runs.size()) * (f.parameter_count() + 1));
  CHECK(b.joint.solver_residuals == samples);
  CHECK(a.joint.iterations == b.joint.iterations);
  CHECK(a.joint.rmse_n == Approx(b.joint.rmse_n).epsilon(1e-9));
  const std::vector<double> ca = a.joint.model.flat(), cb = b.joint.model.flat();
  REQUIRE(ca.size() == cb.size());
  for (std::size_t k = 0; k < ca.size(); ++k) CHECK(ca[k] == Approx(cb[k]).epsilon(1e-6).margin(1e-9));
}

TEST_CASE("a family campaign whose force would clip the ADC is refused, and nothing is written") {
  testing::TempDir dir;
  SynthOptions o;
  o.newton_per_volt = 20.0;  // the top currents' ~1 kN forces are 50 V: clipped
  const auto folder = dir / "campaign";
  CHECK_THROWS_WITH(write_family_campaign(default_family_truth(*find_family("tanh")), o, folder),
                    Catch::Contains("force reaches") && Catch::Contains(" A)") &&
                        Catch::Contains("newton_per_volt"));
  CHECK_FALSE(std::filesystem::exists(folder));
}
