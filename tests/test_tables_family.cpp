// Tables of any model family (tables/build_family.cpp) against the thesis
// model's own builder, which reads the steady loop through a different path
// (model/boucwen: steady_branch_states, exact phases only) — the two must
// agree where they describe the same model.
#include <catch2/catch.hpp>
#include <cmath>

#include "fit/family_fit.h"
#include "model/family/family.h"
#include "tables/tables.h"

using namespace mrid;

namespace {

CurrentModel varying_model() {
  CurrentModel m;
  m.shape = {0.5 * 1.3 * 1.4, 0.5 * 1.3 * -0.4, 1.3, 2.0};  // A = 1.3 /mm, r = 0.4
  m.log_A.coefficients = {std::log(1.3), -0.2, 0.05, 0.0};
  m.c0_poly.coefficients = {2.3, 0.4, -0.1, 0.0};
  m.c0 = 2.3;
  m.f0 = -29.5;
  m.alpha.coefficients = {190.0, 40.0, 18.0, -2.0};
  m.k0.coefficients = {1.9, -1.4, 0.16, 0.01};
  return m;
}

TableOptions coarse() {
  TableOptions o;
  o.current_a = {0.0, 1.1, 0.1};
  o.velocity_mm_s = {-110.0, 110.0, 5.0};
  o.force_n = {-500.0, 500.0, 25.0};
  return o;
}

double max_abs_difference(const Grid& a, const Grid& b) {
  REQUIRE(a.values.size() == b.values.size());
  double d = 0.0;
  for (std::size_t i = 0; i < a.values.size(); ++i) d = std::max(d, std::abs(a.values[i] - b.values[i]));
  return d;
}

}  // namespace

TEST_CASE("family tables of the thesis model equal the thesis model's own tables") {
  const CurrentModel m = varying_model();
  const Stroke stroke{4.0, 4.0};
  const TableSet a = build_tables(m, stroke, coarse());
  const TableSet b = build_tables(boucwen_family_model(m), stroke, coarse());
  // Both read z from the same exact periodic branch states (the family's
  // closed form is the thesis model's; the next test holds it to a simulated
  // loop), through differently arranged force formulas (A, r and the
  // polynomials in ln A vs γ, β): forces agree to rounding (measured
  // 1.1e-13 N of ~300 N); 1e-9 N leaves room for another compiler's rounding.
  CHECK(max_abs_difference(a.force_accel_n, b.force_accel_n) < 1e-9);
  CHECK(max_abs_difference(a.force_decel_n, b.force_decel_n) < 1e-9);
  CHECK(a.force_accel_flags.values == b.force_accel_flags.values);
  // Inverse cells: both invert the forward grid linearly in I for a varying shape.
  CHECK(max_abs_difference(a.current_accel_a, b.current_accel_a) < 1e-5);
  CHECK(a.current_decel_saturation.values == b.current_decel_saturation.values);
}

TEST_CASE("a thesis-mode model (no gauge) converts to the same force as the boucwen family") {
  CurrentModel m;
  m.shape = {2.0915, -0.4165, 31.7313, 2.0};  // the seed's shape, z saturating at 4.35
  m.c0 = 2.3264;
  m.f0 = -29.483;
  m.alpha.coefficients = {44.0, 8.1, 5.1, -0.23};
  m.k0.coefficients = {1.9, -1.4, 0.16, 0.01};
  const Stroke stroke{4.0, 4.0};
  const TableSet a = build_tables(m, stroke, coarse());
  const TableSet b = build_tables(boucwen_family_model(m), stroke, coarse());
  // As above; the rescaling by z_sat is exact up to rounding.
  CHECK(max_abs_difference(a.force_accel_n, b.force_accel_n) < 1e-3);
  CHECK(max_abs_difference(a.force_decel_n, b.force_decel_n) < 1e-3);
}

TEST_CASE("family tables hold the stateless tanh model's closed form") {
  const Family* tanh = find_family("tanh");
  REQUIRE(tanh);
  FamilyModel m;
  m.family = tanh;
  m.coefficients = {{1.8, 0.5}, {1.2}, {180.0, 60.0}, {std::log(0.08)}, {0.4}, {-15.0}};
  m.log_link = {false, false, false, true, false, false};
  const Stroke stroke{4.0, 4.0};
  const TableOptions o = coarse();
  const TableSet t = build_tables(m, stroke, o);
  const double X = 4.0, w = 2 * M_PI * 4.0, peak = X * w;
  for (std::size_t i = 0; i < t.current_a.size(); ++i)
    for (std::size_t j = 0; j < t.velocity_mm_s.size(); ++j) {
      const std::vector<double> p = m.at(t.current_a[i]);
      const double v = std::clamp(t.velocity_mm_s[j], -peak, peak);
      // Accelerating branch: x < 0 (φ in (π, 2π)), decelerating x > 0, x = ±√(X² − (v/ω)²).
      const double xa = -std::sqrt(std::max(0.0, X * X - (v / w) * (v / w)));
      const auto F = [&](double x) {
        const double sx = x > 0 ? 1.0 : (x < 0 ? -1.0 : 0.0);
        return p[0] * v + p[1] * x + p[2] * std::tanh(p[3] * v + p[4] * sx) + p[5];
      };
      const std::size_t c = i * t.velocity_mm_s.size() + j;
      // At the peak velocity x = 0: each branch holds its own limit there,
      // sgn(x) = −1 accelerating and +1 decelerating.
      const double side = std::max(-xa, 1e-300);
      CHECK(t.force_accel_n.values[c] == Approx(F(-side)).margin(1e-6));
      CHECK(t.force_decel_n.values[c] == Approx(F(side)).margin(1e-6));
    }
}

TEST_CASE("a family's closed-form steady branches equal its simulated steady loop") {
  // The closed forms (Bouc-Wen's periodic z, or no state) against the loop
  // the table builder simulates for families without one: N uniform phases,
  // cycles from rest until two agree to 1e-9 of the force.
  const auto [name, theta] = GENERATE(table<std::string, std::vector<double>>({
      {"boucwen", {1.3, 0.4, 2.3, 1.9, 190.0, -29.5}},
      {"boucwen-tanh", {1.3, 0.4, 2.3, 1.9, 190.0, 40.0, 8.0, -29.5}},
      {"boucwen-tanh", {0.2, -0.3, 0.8, -0.5, 60.0, 150.0, 3.0, 12.0}},
      {"boucwen-power", {1.3, 0.4, 2.3, 0.6, 1.9, 190.0, 40.0, 8.0, -29.5}},
      {"tanh", {1.8, 1.2, 180.0, 0.08, 0.4, -15.0}},
  }));
  const Family* family = find_family(name);
  REQUIRE(family);
  const Stroke stroke{4.0, 4.0};
  constexpr int N = 64;
  const Eigen::VectorXd loop = family_steady_loop(*family, theta, stroke, N);
  // Velocities whose branch phases are loop phases: φ_k = 2πk/N decelerates
  // (0 ≤ φ ≤ π), 2π − φ_k accelerates; then ±1.5 times the peak, held at the
  // peak (φ = 0 and π). The ends (k = 0, N/2 and beyond the peak) are where
  // x = 0: the stateless tanh holds each branch's own limit of sgn x there,
  // the loop sgn 0 (the stateless test checks those cells).
  const double peak = stroke.peak_velocity_mm_s();
  std::vector<double> velocities;
  std::vector<int> phase;  // k of each velocity's decelerating phase
  for (int k = 0; k <= N / 2; ++k) {
    velocities.push_back(peak * std::cos(2 * M_PI * k / N));
    phase.push_back(k);
  }
  velocities.push_back(1.5 * peak);
  phase.push_back(0);
  velocities.push_back(-1.5 * peak);
  phase.push_back(N / 2);
  std::vector<double> accel, decel;
  REQUIRE(family->exact_steady_branches({theta}, stroke, velocities, accel, decel));
  REQUIRE(accel.size() == velocities.size());
  // Both step z exactly (Riccati) between the same displacements, so only the
  // loop's settling (1e-9 of ~400 N: 4e-7 N) and the phases' rounding (acos
  // of a cosine, ~1e-15 rad) separate them: 1e-6 N.
  for (std::size_t j = 0; j < velocities.size(); ++j) {
    const int k = phase[j];
    if (name == "tanh" && (k == 0 || k == N / 2)) continue;
    INFO("velocity " << velocities[j] << " mm/s, phase " << k << "/" << N);
    CHECK(accel[j] == Approx(loop[(N - k) % N]).margin(1e-6));
    CHECK(decel[j] == Approx(loop[k]).margin(1e-6));
  }
}

TEST_CASE("a family with an internal state and no closed form says so") {
  const Family* spencer = find_family("spencer");
  REQUIRE(spencer);
  std::vector<double> accel, decel;
  const std::vector<double> theta(static_cast<std::size_t>(spencer->parameter_count()), 1.0);
  CHECK_FALSE(spencer->exact_steady_branches({theta}, Stroke{4.0, 4.0}, {0.0, 10.0}, accel, decel));
}

namespace {

// Forces over the last of `cycles` stroke cycles from rest, N samples each.
Eigen::VectorXd last_cycle(const Family& family, const std::vector<double>& theta, const Stroke& stroke,
                           int N, int cycles) {
  const double w = 2 * M_PI * stroke.frequency_hz;
  std::vector<double> x, v;
  for (int k = 0; k < cycles * N; ++k) {
    const double phase = 2 * M_PI * (k % N) / N;
    x.push_back(stroke.amplitude_mm * std::sin(phase));
    v.push_back(stroke.amplitude_mm * w * std::cos(phase));
  }
  const SamplePath p{x.data(), v.data(), static_cast<Eigen::Index>(x.size()),
                     static_cast<Eigen::Index>((cycles - 1) * N), 1.0 / (stroke.frequency_hz * N)};
  return simulate_force(family, theta, p);
}

}  // namespace

TEST_CASE("a slowly settling Spencer loop is simulated until it repeats") {
  const Family* spencer = find_family("spencer");
  REQUIRE(spencer);
  // A, r, α, c0, c1, k0, k1, f0: the internal displacement relaxes with
  // (c0 + c1)/k0 = 0.21 s against a 0.25 s cycle, so a transient from rest
  // decays by only ~3× per cycle (the real fit's state repeats from cycle 2).
  const std::vector<double> theta{1.3, 0.4, 150.0, 2.0, 8.0, 47.0, 0.5, -10.0};
  const Stroke stroke{4.0, 4.0};
  constexpr int N = 256;
  bool settled = false;
  const Eigen::VectorXd loop = family_steady_loop(*spencer, theta, stroke, N, &settled);
  CHECK(settled);
  const double scale = loop.cwiseAbs().maxCoeff();
  // Cycles 2 and 3 still differ: three cycles alone would not have settled.
  CHECK((last_cycle(*spencer, theta, stroke, N, 3) - last_cycle(*spencer, theta, stroke, N, 2)).cwiseAbs().maxCoeff() >
        1e-6 * scale);
  // 200 cycles leave 3^-200 of the transient: the steady loop to rounding.
  // The settled loop stops once two cycles agree to 1e-9 of the force, which
  // leaves at most ~1e-9·ρ/(1 − ρ) of it (ρ ≈ 1/3): 1e-8 of peak covers it.
  const Eigen::VectorXd reference = last_cycle(*spencer, theta, stroke, N, 200);
  CHECK((loop - reference).cwiseAbs().maxCoeff() < 1e-8 * scale);
}
