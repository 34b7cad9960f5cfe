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
  // Both step z exactly along the polyline through the cycle's phases; they
  // visit different phase sets (8192 uniform + grid phases vs grid phases
  // refined), so their paths differ by the chord error X·(2π/8192)²/8 ≈ 3e-7 mm
  // and z by about A times that: forces agree to ~1e-4 N of ~300 N.
  CHECK(max_abs_difference(a.force_accel_n, b.force_accel_n) < 1e-3);
  CHECK(max_abs_difference(a.force_decel_n, b.force_decel_n) < 1e-3);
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
      if (std::abs(xa) > 1e-6) {  // at the stroke's ends sgn(x) is decided by rounding
        CHECK(t.force_accel_n.values[c] == Approx(F(xa)).margin(1e-6));
        CHECK(t.force_decel_n.values[c] == Approx(F(-xa)).margin(1e-6));
      }
    }
}
