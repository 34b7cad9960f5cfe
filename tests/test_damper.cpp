// The damper as a component (damper/damper.h, damper/mrid_damper.h): stepped
// sample by sample it gives what the families' whole-path simulations and
// `mrid validate`'s predictions give (the independent code paths), for every
// family, with a constant and a lagged varying current.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <new>

#include "damper/damper.h"
#include "damper/mrid_damper.h"
#include "fit/fit_json.h"
#include "fit/validate.h"
#include "model/family/family.h"
#include "model/family/varying.h"
#include "synthetic/family_synth.h"

// Counts the allocations made while `counting` (step() must make none).
namespace {
thread_local bool counting = false;
thread_local long allocations = 0;
}  // namespace

void* operator new(std::size_t size) {
  if (counting) ++allocations;
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
// The nothrow forms too (Catch allocates with them): every new of the
// program must be this file's, or its delete frees another allocator's block
// (AddressSanitizer: alloc-dealloc-mismatch).
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  if (counting) ++allocations;
  return std::malloc(size ? size : 1);
}
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept { return operator new(size, tag); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace {

using mrid::Damper;

mrid::FitRecord family_record(const mrid::FamilyModel& model, double eta_per_s) {
  mrid::FitRecord r;
  mrid::FamilyFitSummary f;
  f.family = model.family;
  f.joint.model = model;
  f.joint.eta_per_s = eta_per_s;
  mrid::FamilyRunFit low, high;
  low.current_a = 0.0;
  high.current_a = 1.0;
  f.runs = {low, high};
  r.family = f;
  return r;
}

// A bench-like record: a 4 mm, 3 Hz stroke with a slower 1 mm component (so
// reversals fall between samples at changing places), 800 Hz, 1.5 s, and a
// current that ramps and switches.
struct Record {
  Eigen::VectorXd t, x, v, i;
  double dt = 1.0 / 800;
};

Record bench_record() {
  Record r;
  const Eigen::Index n = 1200;
  r.t = Eigen::VectorXd::LinSpaced(n, 0.0, static_cast<double>(n - 1)) * r.dt;
  r.x.resize(n), r.v.resize(n), r.i.resize(n);
  const double w1 = 2 * M_PI * 3.0, w2 = 2 * M_PI * 0.7;
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = r.t[k];
    r.x[k] = 4.0 * std::sin(w1 * t) + 1.0 * std::sin(w2 * t + 0.3);
    r.v[k] = 4.0 * w1 * std::cos(w1 * t) + 1.0 * w2 * std::cos(w2 * t + 0.3);
    r.i[k] = t < 0.5 ? 0.2 + 1.2 * t : (t < 1.0 ? 0.9 : 0.1);
  }
  return r;
}

double peak(const Eigen::VectorXd& f) { return f.cwiseAbs().maxCoeff(); }

}  // namespace

TEST_CASE("Damper::step gives each family's simulate() and validate's prediction, constant current") {
  const Record r = bench_record();
  for (const mrid::Family* family : mrid::model_families()) {
    INFO(family->name());
    const mrid::FamilyModel truth = mrid::default_family_truth(*family);
    Damper d(family_record(truth, INFINITY));
    CHECK(d.family() == family->name());
    for (double current : {0.0, 0.6, 1.0}) {
      const std::vector<double> theta = truth.at(current);
      mrid::SamplePath path{r.x.data(), r.v.data(), r.x.size(), 0, r.dt};
      const Eigen::VectorXd whole = mrid::simulate_force(*family, theta, path);
      // validate's own route: a conditioned run at this current, from rest.
      mrid::ConditionedRun run;
      run.x_mm = r.x;
      run.v_mm_s = r.v;
      run.current_a = current;
      run.sample_rate_hz = 1.0 / r.dt;
      const Eigen::VectorXd predicted = mrid::predict_force(truth, run);
      d.reset();
      Eigen::VectorXd stepped(r.x.size());
      for (Eigen::Index k = 0; k < r.x.size(); ++k) stepped[k] = d.step(r.x[k], r.v[k], current, r.dt);
      const Damper::Simulation sim = d.simulate(r.t, r.x, r.v, Eigen::VectorXd::Constant(r.x.size(), current));
      REQUIRE(peak(whole) > 10.0);
      CHECK((stepped - whole).cwiseAbs().maxCoeff() <= 1e-9 * peak(whole));
      CHECK((stepped - predicted).cwiseAbs().maxCoeff() <= 1e-9 * peak(whole));
      // simulate()'s steps are t's differences, step()'s the exact dt.
      CHECK((sim.force_n - stepped).cwiseAbs().maxCoeff() <= 1e-9 * peak(whole));
      std::vector<double> p(static_cast<std::size_t>(d.parameter_count()));
      d.parameters(current, p.data());
      for (std::size_t j = 0; j < p.size(); ++j) CHECK(p[j] == Approx(theta[j]).epsilon(1e-14));
    }
  }
}

TEST_CASE("Damper::step follows a varying current through the coil's lag as simulate_model does") {
  const Record r = bench_record();
  const double eta = 40.0;  // a 6.4 Hz coil
  for (const mrid::Family* family : mrid::model_families()) {
    INFO(family->name());
    const mrid::FamilyModel truth = mrid::default_family_truth(*family);
    mrid::SamplePath path{r.x.data(), r.v.data(), r.x.size(), 0, r.dt};
    path.current_a = r.i.data();
    Eigen::VectorXd whole(r.x.size());
    family->simulate_model(truth, eta, path, whole.data(), nullptr);
    Damper d(family_record(truth, eta));
    CHECK(d.current_lag_per_s() == eta);
    const Damper::Simulation sim = d.simulate(r.t, r.x, r.v, r.i);
    CHECK((sim.force_n - whole).cwiseAbs().maxCoeff() <= 1e-9 * peak(whole));
    const mrid::LaggedCurrent lag = mrid::lag_current(r.i.data(), r.i.size(), r.dt, eta);
    CHECK((sim.coil_current_a - lag.u).cwiseAbs().maxCoeff() <= 1e-12);
    // The lag matters here: without it the force differs well beyond the tolerance.
    Damper instant(family_record(truth, INFINITY));
    CHECK((instant.simulate(r.t, r.x, r.v, r.i).force_n - whole).cwiseAbs().maxCoeff() > 1e-4 * peak(whole));
  }
}

TEST_CASE("Damper::reset(state) continues a record where its first part left the state") {
  const Record r = bench_record();
  const Eigen::Index n = r.x.size(), half = n / 2;
  for (const mrid::Family* family : mrid::model_families()) {
    INFO(family->name());
    Damper d(family_record(mrid::default_family_truth(*family), INFINITY));
    const Eigen::VectorXd i = Eigen::VectorXd::Constant(n, 0.7);
    const Damper::Simulation whole = d.simulate(r.t, r.x, r.v, i);
    const Eigen::RowVectorXd at_half = whole.states.row(half);
    d.reset(at_half.data());
    Eigen::VectorXd rest(n - half);
    for (Eigen::Index k = half; k < n; ++k) rest[k - half] = d.step(r.x[k], r.v[k], 0.7, r.dt);
    CHECK((rest - whole.force_n.tail(n - half)).cwiseAbs().maxCoeff() <= 1e-9 * peak(whole.force_n));
    // From rest instead, a hysteretic model starts elsewhere.
    if (d.state_count() > 0) {
      d.reset();
      CHECK(std::abs(d.step(r.x[half], r.v[half], 0.7, r.dt) - whole.force_n[half]) > 1e-3 * peak(whole.force_n));
    }
  }
}

TEST_CASE("Damper: the thesis model as validate predicts it, n = 2 exactly and n ≠ 2 by its RK4 substeps") {
  const Record r = bench_record();
  for (double n_exp : {2.0, 1.5}) {
    INFO("n = " << n_exp);
    mrid::FitRecord record;
    mrid::CurrentModel& m = record.summary.joint.model;
    m.shape = mrid::saturation_shape(0.9, 0.4, n_exp);
    m.c0 = 1.8;
    m.f0 = 4.0;
    m.alpha.coefficients = {60.0, 310.0};
    m.k0.coefficients = {1.2, 0.4};
    mrid::RunFit a, b;
    a.current_a = 0.25;
    b.current_a = 1.25;
    record.summary.runs = {a, b};
    Damper d(record);
    CHECK(d.family() == "boucwen");
    CHECK(d.current_min_a() == 0.25);
    CHECK(d.current_max_a() == 1.25);
    CHECK(d.parameter_names() == std::vector<std::string>{"gamma", "beta", "A", "n", "c0", "k0", "alpha", "f0"});
    mrid::ConditionedRun run;
    run.x_mm = r.x;
    run.v_mm_s = r.v;
    run.current_a = 0.8;
    run.sample_rate_hz = 1.0 / r.dt;
    const Eigen::VectorXd predicted = mrid::predict_force(m, run);
    d.set_rk4_substeps(d.validate_rk4_substeps(r.x));
    if (n_exp != 2.0) CHECK(d.validate_rk4_substeps(r.x) == mrid::prediction_substeps(m, run));
    const Eigen::VectorXd f = d.simulate(r.t, r.x, r.v, Eigen::VectorXd::Constant(r.x.size(), 0.8)).force_n;
    CHECK((f - predicted).cwiseAbs().maxCoeff() <= 1e-9 * peak(predicted));
    CHECK(d.parameters(0.8)[6] == Approx(60.0 + 310.0 * 0.8).epsilon(1e-15));
  }
}

TEST_CASE("Damper::step allocates nothing, for any family, with and without the coil's lag") {
  const Record r = bench_record();
  std::vector<Damper> dampers;
  for (const mrid::Family* family : mrid::model_families())
    for (double eta : {double(INFINITY), 40.0}) dampers.emplace_back(family_record(mrid::default_family_truth(*family), eta));
  mrid::FitRecord thesis;
  thesis.summary.joint.model.shape = mrid::saturation_shape(0.9, 0.4, 1.5);
  thesis.summary.joint.model.alpha.coefficients = {100.0};
  thesis.summary.joint.model.k0.coefficients = {1.0};
  dampers.emplace_back(thesis);
  for (Damper& d : dampers) {
    INFO(d.family());
    double sum = 0.0;
    d.reset();
    allocations = 0;
    counting = true;
    for (Eigen::Index k = 0; k < r.x.size(); ++k) sum += d.step(r.x[k], r.v[k], r.i[k], r.dt);
    counting = false;
    CHECK(std::isfinite(sum));
    CHECK(allocations == 0);
  }
  // The counter counts: a vector's buffer is seen.
  allocations = 0;
  counting = true;
  const std::vector<double> copy(r.x.data(), r.x.data() + r.x.size());
  counting = false;
  CHECK(copy.back() == r.x[r.x.size() - 1]);
  CHECK(allocations == 1);
}

TEST_CASE("signal_velocity: exact for a parabola on uneven samples, the conditioning derivative on even ones") {
  Eigen::VectorXd t(6), x(6);
  t << 0.0, 0.1, 0.25, 0.3, 0.5, 0.55;
  for (int k = 0; k < 6; ++k) x[k] = 3.0 * t[k] * t[k] - 2.0 * t[k] + 1.0;
  const Eigen::VectorXd v = mrid::signal_velocity(t, x);
  for (int k = 0; k < 6; ++k) CHECK(v[k] == Approx(6.0 * t[k] - 2.0).margin(1e-12));
  const Eigen::VectorXd te = Eigen::VectorXd::LinSpaced(50, 0.0, 49.0) * 0.01;
  const Eigen::VectorXd xe = (7.0 * te.array()).sin();
  CHECK((mrid::signal_velocity(te, xe) - mrid::differentiate(xe, 0.01)).cwiseAbs().maxCoeff() <= 1e-11);
}

TEST_CASE("Damper refuses bad input with a message, and step() from an unstarted state ignores dt") {
  Damper d(family_record(mrid::default_family_truth(*mrid::find_family("tanh")), INFINITY));
  CHECK_NOTHROW(d.step(0.0, 0.0, 0.5, -1.0));  // the first sample: no interval yet
  CHECK_THROWS_WITH(d.step(0.1, 1.0, 0.5, 0.0), Catch::Contains("time step"));
  CHECK_THROWS_WITH(d.step(NAN, 1.0, 0.5, 0.001), Catch::Contains("finite"));
  const Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(3, 0.0, 0.0);
  CHECK_THROWS_WITH(d.simulate(t, Eigen::VectorXd::Zero(3), Eigen::VectorXd::Zero(3)),
                    Catch::Contains("time must increase"));
  CHECK_THROWS_WITH(Damper::load("/nonexistent/fit.json"), Catch::Contains("/nonexistent/fit.json"));
}

TEST_CASE("The C interface: open and step errors by code and message (success paths: test_tables_package)") {
  mrid_damper* d = reinterpret_cast<mrid_damper*>(1);
  CHECK(mrid_damper_open("/nonexistent/fit.json", &d) == MRID_DAMPER_ERROR_FIT);
  CHECK(d == nullptr);
  CHECK_THAT(mrid_damper_last_error(), Catch::Contains("/nonexistent/fit.json"));
  CHECK(mrid_damper_open(nullptr, &d) == MRID_DAMPER_ERROR_ARGUMENT);
  double f = 0.0;
  CHECK(mrid_damper_step(nullptr, 0, 0, 0, 0.001, &f) == MRID_DAMPER_ERROR_ARGUMENT);
  CHECK_THAT(mrid_damper_last_error(), Catch::Contains("mrid_damper_step"));
  mrid_damper_close(nullptr);
}
