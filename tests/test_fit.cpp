// The fitter against known truth: synthetic campaigns from the CVODE
// generator (bench noise: 3 N white + 2 N hum + 16-bit ADC on the load cell,
// 5 µm LVDT noise), conditioned exactly as `mrid fit` does.
#include <catch2/catch.hpp>
#include <cmath>

#include "fit/fit.h"
#include "fit/fit_json.h"
#include "fit/pipeline.h"
#include "model/synth.h"
#include "report/truth_compare.h"

using namespace mrid;

namespace {

RunTrace trace_of(const SynthRun& r, const SynthOptions& o) {
  RunTrace t;
  t.current_a = r.current_a;
  t.file = "synthetic_" + std::to_string(r.current_a) + ".mat";
  t.sample_rate_hz = o.sample_rate_hz;
  t.displacement_mm = r.C1V * o.mm_per_volt;
  t.force_n = r.C2V * o.newton_per_volt;
  return t;
}

std::vector<ConditionedRun> conditioned_campaign(const SynthOptions& o,
                                                 const ConditionOptions& c = {}) {
  std::vector<ConditionedRun> out;
  for (const SynthRun& r : generate_synthetic_campaign(o)) out.push_back(condition_run(trace_of(r, o), c));
  return out;
}

double peak_force(const BoucWenParams& p) {
  return steady_state_loop(p, Stroke{}, 2000).force_n.cwiseAbs().maxCoeff();
}

}  // namespace

TEST_CASE("per-run and joint models reproduce the truth loop within 1 % of peak force") {
  SynthOptions o;  // the thesis truth, bench noise, 2.5 s at 800 Hz
  const auto runs = conditioned_campaign(o);
  const FitSummary s = fit_campaign(runs, {});
  REQUIRE(s.all_converged());
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const BoucWenParams truth = o.truth.at(runs[i].current_a);
    INFO("current " << runs[i].current_a);
    // Issue target 1 %. Noise of 3.3 N over 1600 samples moves the loop by
    // ~σ·sqrt(p/N) ≈ 0.2 N ≈ 0.05 % of the ~450 N peak; 0.3 % leaves room for
    // the filtered displacement and still fails a biased fit (thesis: ~1.8 %).
    CHECK(loop_error_fraction(truth, s.runs[i].params.value, Stroke{}) < 0.003);
    CHECK(loop_error_fraction(truth, s.joint.model.at(runs[i].current_a), Stroke{}) < 0.003);
    // Joint model: k0(I) within 0.15 N/mm, gauge-free amplitude within 2 % (issue).
    CHECK(std::abs(s.joint.model.k0(runs[i].current_a) - truth.k0) < 0.15);
    CHECK(hysteretic_force_amplitude(s.joint.model.at(runs[i].current_a)) ==
          Approx(hysteretic_force_amplitude(truth)).epsilon(0.02));
  }
}

TEST_CASE("gauge: per-run alpha is the hysteretic force amplitude, comparable across runs") {
  SynthOptions o;
  o.currents_a = {0.0, 0.5, 1.1};
  const auto runs = conditioned_campaign(o);
  for (const ConditionedRun& r : runs) {
    const RunFit f = fit_run(r, {});
    REQUIRE(f.converged);
    // z saturates at 1 in mrid's gauge: A = β + γ exactly, α = α_true·z_sat_true.
    CHECK(f.params.value.A == Approx(f.params.value.beta + f.params.value.gamma).epsilon(1e-12));
    CHECK(f.params.value.alpha ==
          Approx(hysteretic_force_amplitude(o.truth.at(r.current_a))).epsilon(0.01));
  }
}

TEST_CASE("spans starting at different stroke phases give the same force model") {
  SynthOptions o;
  o.currents_a = {0.6};
  o.duration_s = 3.0;
  const RunTrace trace = trace_of(generate_synthetic_campaign(o).front(), o);
  const BoucWenParams truth = o.truth.at(0.6);
  std::vector<BoucWenParams> fits;
  // Start at 0, 1/8, 3/8, 5/8 of a cycle after the first full cycle (200 samples).
  for (int offset : {0, 25, 75, 125}) {
    ConditionOptions c;
    c.span.first_sample = 200 + offset;
    c.span.last_sample = 200 + offset + 6 * 200 - 1;  // six whole cycles
    const RunFit f = fit_run(condition_run(trace, c), {});
    REQUIRE(f.converged);
    fits.push_back(f.params.value);
  }
  for (const BoucWenParams& p : fits) {
    // Different samples carry different noise, so the models differ by noise
    // only (~0.05 % of peak); a mid-cycle z = 0 start would cost ~1-2 %.
    CHECK(loop_error_fraction(truth, p, Stroke{}) < 0.003);
    CHECK(loop_error_fraction(fits.front(), p, Stroke{}) < 0.003);
  }
}

TEST_CASE("reported standard errors of c0, k0, f0 are honest over repeated noise") {
  // 16 noise seeds × 4 currents × 3 parameters = 192 cases. If errors are
  // honest |error| < 3σ holds 99.7 % of the time; the issue asks ≥ 95 %.
  int inside = 0, total = 0;
  for (std::uint64_t seed = 100; seed < 116; ++seed) {
    SynthOptions o;
    o.seed = seed;
    o.currents_a = {0.0, 0.4, 0.8, 1.1};
    for (const ConditionedRun& r : conditioned_campaign(o)) {
      const RunFit f = fit_run(r, {});
      const BoucWenParams t = o.truth.at(r.current_a);
      const BoucWenParams& v = f.params.value;
      const BoucWenParams& e = f.params.std_error;
      for (auto [value, truth, se] : {std::tuple{v.c0, t.c0, e.c0}, std::tuple{v.k0, t.k0, e.k0},
                                      std::tuple{v.f0, t.f0, e.f0}}) {
        REQUIRE(se > 0.0);
        inside += std::abs(value - truth) < 3.0 * se;
        ++total;
      }
    }
  }
  INFO(inside << " of " << total << " within 3 standard errors");
  CHECK(inside >= 0.95 * total);
}

TEST_CASE("converges from automatic start values for other truths, rates and strokes") {
  // A stiffer, weaker-hysteresis damper on a different rig: 2 kHz, 6 Hz, 3 mm.
  SynthOptions o;
  o.sample_rate_hz = 2000.0;
  o.stroke = {6.0, 3.0};
  o.duration_s = 2.0;
  o.currents_a = {0.0, 0.5, 1.0};
  o.truth.gamma = 0.9;
  o.truth.beta = 0.3;
  o.truth.A = 12.0;
  o.truth.c0 = 1.2;
  o.truth.f0 = 12.0;
  o.truth.alpha_poly = {20.0, 30.0, 10.0, -2.0};
  o.truth.k0_poly = {3.0, 1.0, 0.0, 0.0};
  const auto runs = conditioned_campaign(o);
  const FitSummary s = fit_campaign(runs, {});
  REQUIRE(s.all_converged());
  for (const ConditionedRun& r : runs) {
    INFO("current " << r.current_a);
    CHECK(loop_error_fraction(o.truth.at(r.current_a), s.joint.model.at(r.current_a), o.stroke) <
          0.003);
  }
}

TEST_CASE("free n recovers n = 2 data") {
  SynthOptions o;
  o.currents_a = {1.0};
  const auto runs = conditioned_campaign(o);
  FitOptions fo;
  fo.free_n = true;
  const RunFit f = fit_run(runs.front(), fo);
  REQUIRE(f.converged);
  // n is weakly determined by one run (σ_n ≈ 0.05 here); 3σ-ish tolerance.
  CHECK(f.params.value.n == Approx(2.0).margin(0.15));
  CHECK(loop_error_fraction(o.truth.at(1.0), f.params.value, Stroke{}) < 0.003);
}

TEST_CASE("thesis mode reproduces the seed's biased procedure") {
  SynthOptions o;
  o.currents_a = {0.0, 1.0};
  ConditionOptions c;
  c.thesis = true;
  const auto runs = conditioned_campaign(o, c);
  FitOptions fo;
  fo.thesis = true;
  const FitSummary s = fit_campaign(runs, fo);
  for (const RunFit& f : s.runs) {
    // 251 samples from z(0) = 0 mid-cycle with a causal (delaying) filter:
    // the seed's own method misses the truth loop by about 1-5 %.
    const double err = loop_error_fraction(o.truth.at(f.current_a), f.params.value, Stroke{});
    CHECK(err > 0.005);
    CHECK(err < 0.2);
  }
}

TEST_CASE("weighted cubic fit recovers an exact cubic and reports residuals") {
  const std::vector<double> I = {0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 1.1};
  std::vector<double> y, se(I.size(), 0.5);
  for (double i : I) y.push_back(44.0 + 8.1 * i + 5.1 * i * i - 0.23 * i * i * i);
  const PolynomialFit p = fit_polynomial(I, y, se);
  REQUIRE(p.poly.coefficients.size() == 4);
  CHECK(p.poly.coefficients[0] == Approx(44.0).epsilon(1e-10));
  CHECK(p.poly.coefficients[3] == Approx(-0.23).epsilon(1e-8));
  for (double r : p.residuals) CHECK(std::abs(r) < 1e-9);
}

TEST_CASE("fit.json round-trips the record") {
  SynthOptions o;
  o.currents_a = {0.0, 0.5, 1.0, 1.1};
  const auto runs = conditioned_campaign(o);
  FitRecord r;
  r.tool_version = "test";
  r.stroke = o.stroke;
  r.cutoff_hz = runs.front().cutoff_hz;
  r.summary = fit_campaign(runs, {});
  const FitRecord back = fit_record_from_json(to_json(r), "memory");
  REQUIRE(back.summary.runs.size() == 4);
  CHECK(back.summary.runs[2].params.value.alpha == r.summary.runs[2].params.value.alpha);
  CHECK(back.summary.joint.model.k0.coefficients == r.summary.joint.model.k0.coefficients);
  CHECK(back.summary.joint.model.shape.A == r.summary.joint.model.shape.A);
  CHECK_THROWS_WITH(fit_record_from_json(nlohmann::json::object(), "x/fit.json"),
                    Catch::Contains("x/fit.json") && Catch::Contains("tool"));
}
