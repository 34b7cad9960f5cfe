// The closed loop (src/loop/): the ISO 2631-1 W_k weighting against the
// standard's table, the seat against the closed form of a base-excited
// linear oscillator, the LQR against closed-form Riccati solutions, the
// fuzzy skyhook's rule base, and the seed's qualitative result (Table 6.1)
// with the thesis damper.
#include <catch2/catch.hpp>

#include <cmath>
#include <complex>
#include <numbers>

#include "damper/damper.h"
#include "fit/fit_json.h"
#include "loop/controllers.h"
#include "loop/excitation.h"
#include "loop/loop.h"
#include "loop/metrics.h"
#include "loop/plant.h"
#include "loop/simulate.h"
#include "loop/weighting.h"
#include "report/truth_compare.h"
#include "tables/tables.h"

namespace {

using namespace mrid;
constexpr double kPi = std::numbers::pi;

// ISO 2631-1:1997 Table 3, W_k (factors × 1000) at the nominal one-third-octave centres.
constexpr double kCentresHz[] = {0.5, 0.63, 0.8, 1, 1.25, 1.6, 2, 2.5, 3.15, 4, 5, 6.3,
                                 8,   10,   12.5, 16, 20, 25, 31.5, 40, 50, 63, 80};
constexpr double kWk1000[] = {418, 459, 477, 482, 484, 494, 531, 631, 804, 967, 1039, 1054,
                              1036, 988, 902, 768, 636, 513, 405, 314, 246, 186, 132};

// A table set for a damper F = c·v at every current (both branches), with
// its inverse grids, so controllers that look up either work on it.
TableSet linear_tables(double c_n_s_mm) {
  TableOptions o;
  o.velocity_mm_s = {-500.0, 500.0, 5.0};
  o.current_a = {0.0, 1.0, 0.5};
  o.force_n = {-2000.0, 2000.0, 20.0};
  TableSet t = model_table_axes(Stroke{4.0, 4.0}, o);
  for (Grid* g : {&t.force_accel_n, &t.force_decel_n}) {
    g->rows = t.current_a.size();
    g->cols = t.velocity_mm_s.size();
    for (std::size_t r = 0; r < g->rows; ++r)
      for (double v : t.velocity_mm_s) g->values.push_back(c_n_s_mm * v);
  }
  for (auto* f : {&t.force_accel_flags, &t.force_decel_flags})
    *f = {t.current_a.size(), t.velocity_mm_s.size(), std::vector<std::uint8_t>(t.force_accel_n.values.size(), 0)};
  fill_inverse_from_forward(t, t.force_accel_n, t.current_accel_a, t.current_accel_saturation);
  fill_inverse_from_forward(t, t.force_decel_n, t.current_decel_a, t.current_decel_saturation);
  return t;
}

FitRecord thesis_record() {
  FitRecord rec;
  rec.summary.joint.model = truth_current_model();
  for (int i = 0; i <= 11; ++i) {
    RunFit run;
    run.current_a = 0.1 * i;
    rec.summary.runs.push_back(run);
  }
  return rec;
}

// The base-excited 1-DOF oscillator's transmissibility |X/Y| at r = ω/ωn.
double transmissibility(double r, double zeta) {
  const double tz = 2.0 * zeta * r;
  return std::sqrt((1.0 + tz * tz) / ((1.0 - r * r) * (1.0 - r * r) + tz * tz));
}

}  // namespace

TEST_CASE("W_k weighting factors match ISO 2631-1 Table 3 within 1 percent from 0.5 to 80 Hz") {
  for (std::size_t i = 0; i < std::size(kCentresHz); ++i) {
    INFO(kCentresHz[i] << " Hz");
    CHECK(std::abs(wk_response(kCentresHz[i])) == Approx(kWk1000[i] / 1000.0).epsilon(0.01));
  }
  // The three checks, to the table's three digits.
  CHECK(std::abs(wk_response(1.0)) == Approx(0.482).margin(0.0006));
  CHECK(std::abs(wk_response(6.3)) == Approx(1.054).margin(0.0006));
  CHECK(std::abs(wk_response(80.0)) == Approx(0.132).epsilon(0.005));
}

TEST_CASE("the discrete W_k filter's measured gain on sines matches the table within 1 percent") {
  const double fs = 5000.0;  // the loop's default integration rate
  for (std::size_t i = 0; i < std::size(kCentresHz); ++i) {
    const double f = kCentresHz[i];
    WkFilter wk(fs);
    // Settle for 20 cycles (the 0.4 Hz high-pass's transient decays as
    // e^{−2π·0.4·t/√2}: 40 s at 0.5 Hz leaves 1e-31), then measure the
    // output's first harmonic over 10 whole cycles.
    const std::size_t settle = static_cast<std::size_t>(std::llround(20.0 * fs / f));
    const std::size_t n = static_cast<std::size_t>(std::llround(10.0 * fs / f));
    std::vector<double> t, y;
    for (std::size_t k = 0; k < settle + n; ++k) {
      const double tk = static_cast<double>(k) / fs;
      const double out = wk(std::sin(2.0 * kPi * f * tk));
      if (k >= settle) t.push_back(tk), y.push_back(out);
    }
    INFO(f << " Hz");
    CHECK(harmonic_amplitude(t, y, 0, f) == Approx(kWk1000[i] / 1000.0).epsilon(0.01));
  }
  CHECK_THROWS_WITH(WkFilter(500.0), Catch::Contains("at least 1000 Hz"));
}

TEST_CASE("the seat on a linear viscous damper has the closed-form base-excitation transmissibility") {
  const Seat seat;  // 80 kg, 13 N/mm: ωn = 12.75 rad/s
  const double wn = std::sqrt(1000.0 * seat.stiffness_n_mm / seat.mass_kg);
  const double zeta = 0.2, c = 2.0 * zeta * wn * seat.mass_kg / 1000.0;  // N·s/mm
  LinearDamper damper(c);
  const TableSet tables = linear_tables(c);
  LoopOptions o;
  o.current = {0.0, 1.0};
  for (const double f : {1.0, 2.03, 4.0, 8.0}) {
    ExcitationSpec e;
    e.name = "harmonic";
    e.frequency_hz = f;
    e.amplitude_mm = 2.0;
    e.duration_s = 12.0;
    const LoopSeries s = simulate_loop(damper, parse_controller("min"), tables, base_motion(e, 2e-4), o);
    // After 8 s the start transient has decayed by e^{−ζωn·8} = 1e-9; the
    // second-order step's phase error at ωh ≤ 1e-2 is below 1e-4: allow 2e-4.
    const LoopMetrics m = loop_metrics(s, 8.0, f);
    const double Y_accel_g = 2.0 * std::pow(2.0 * kPi * f, 2) / kStandardGravity;
    INFO(f << " Hz");
    CHECK(m.accel_at_frequency_g / Y_accel_g == Approx(transmissibility(2.0 * kPi * f / wn, zeta)).epsilon(2e-4));
    // The forward table as the plant (--table-plant): F = c·v is linear, so
    // the table's interpolation is exact and the answer the same.
    TableDamper table_plant(tables);
    const LoopSeries t = simulate_loop(table_plant, parse_controller("min"), tables, base_motion(e, 2e-4), o);
    CHECK(loop_metrics(t, 8.0, f).accel_at_frequency_g == Approx(m.accel_at_frequency_g).epsilon(1e-9));
  }
}

TEST_CASE("every exported sample satisfies the equation of motion and the seat starts at its static stroke") {
  const Seat seat;
  LinearDamper damper(1.0, 2.0, -30.0);  // with an offset force, as the thesis damper's f0
  CHECK(static_stroke(seat, damper, 0.0) == Approx(30.0 / (13.0 + 2.0)).epsilon(1e-9));
  const TableSet tables = linear_tables(1.0);
  LoopOptions o;
  o.current = {0.0, 1.0};
  ExcitationSpec e = with_default_timing(default_excitations()[0]);
  const LoopSeries s = simulate_loop(damper, parse_controller("skyhook-onoff"), tables, base_motion(e, 2e-4), o);
  double peak = 0.0, worst = 0.0;
  for (std::size_t k = 0; k < s.size(); ++k) {
    peak = std::max(peak, std::abs(s.delivered_n[k]));
    const double residual =
        seat.mass_kg * 1e-3 * s.a_mm_s2[k] + seat.stiffness_n_mm * (s.x_mm[k] - s.y_mm[k]) + s.delivered_n[k];
    worst = std::max(worst, std::abs(residual));
  }
  CHECK(worst <= 1e-6 * peak);
  CHECK(s.x_mm[0] - s.y_mm[0] == Approx(2.0).epsilon(1e-9));
}

TEST_CASE("the LQR gain solves the Riccati equation: the double integrator's closed form and the seed's seat") {
  // ẍ = u, Q = I, R = 1: P = [√3 1; 1 √3], K = [1 √3].
  Eigen::Matrix2d A;
  A << 0, 1, 0, 0;
  Eigen::Matrix2d P;
  const Eigen::RowVector2d K = lqr_gain(A, Eigen::Vector2d(0, 1), Eigen::Matrix2d::Identity(), 1.0, &P);
  CHECK(K[0] == Approx(1.0).epsilon(1e-12));
  CHECK(K[1] == Approx(std::sqrt(3.0)).epsilon(1e-12));
  CHECK(P(0, 0) == Approx(std::sqrt(3.0)).epsilon(1e-12));
  CHECK(P(0, 1) == Approx(1.0).epsilon(1e-12));

  const Seat seat;
  const ControllerSpec c = parse_controller("clipped-optimal");
  const Eigen::Matrix2d As = seat_lqr_a(seat);
  const Eigen::Vector2d Bs = seat_lqr_b(seat);
  const Eigen::RowVector2d Ks = lqr_gain(As, Bs, c.lqr_q, c.lqr_r, &P);
  const Eigen::Matrix2d residual = As.transpose() * P + P * As - P * Bs * Bs.transpose() * P / c.lqr_r + c.lqr_q;
  // Relative to the equation's largest term (AᵀP + PA), to rounding.
  const double scale = (As.transpose() * P + P * As).norm();
  INFO("P = " << P << ", K = " << Ks);
  CHECK(residual.norm() <= 1e-12 * scale);
  const Eigen::Matrix2d closed = As - Bs * Ks;
  CHECK(closed.eigenvalues().real().maxCoeff() < 0.0);
  CHECK_THROWS_WITH(lqr_gain(A, Eigen::Vector2d(0, 0), Eigen::Matrix2d::Identity(), 1.0),
                    Catch::Contains("no stabilising solution"));
}

TEST_CASE("the fuzzy skyhook follows the seed's rule base") {
  const double V = 50.0, I = 0.2;
  // Rules 1–18: opposite signs give Zero, whatever the magnitudes.
  for (const double sd : {-80.0, -20.0, -1.0})
    for (const double v : {1.0, 25.0, 80.0}) {
      CHECK(fuzzy_skyhook_current(sd, v, V, I) == 0.0);
      CHECK(fuzzy_skyhook_current(-sd, -v, V, I) == 0.0);
    }
  // Equal signs: the output follows ẋ's class alone (rules 19–36):
  // Large at |ẋ| ≥ V, Medium at V/2, Small near 0, for any ṡ.
  for (const double sd : {3.0, 25.0, 70.0}) {
    CHECK(fuzzy_skyhook_current(sd, 60.0, V, I) == Approx(I));
    CHECK(fuzzy_skyhook_current(-sd, -25.0, V, I) == Approx(2.0 * I / 3.0));
    CHECK(fuzzy_skyhook_current(sd, 1e-9, V, I) == Approx(I / 3.0));
  }
  // Between the classes the triangles interpolate linearly: |ẋ| = 3V/4.
  CHECK(fuzzy_skyhook_current(10.0, 37.5, V, I) == Approx(5.0 * I / 6.0));
}

TEST_CASE("parsing controllers and excitations: options, and errors that name the text") {
  CHECK(parse_controller("skyhook:alpha=0.7").skyhook_alpha == 0.7);
  CHECK(parse_controller("constant=0.3").current_a == 0.3);
  CHECK(parse_controller("clipped-optimal:q=10;2,r=0.5").lqr_q(1, 1) == 2.0);
  CHECK_THROWS_WITH(parse_controller("skyhok"), Catch::Contains("'skyhok'") && Catch::Contains("unknown controller"));
  CHECK_THROWS_WITH(parse_controller("fuzzy:alpha=1"), Catch::Contains("unknown option 'alpha'"));
  const ExcitationSpec h = parse_excitation("harmonic:f=5,g=0.12");
  CHECK(harmonic_amplitude_mm(h, 5.0) == Approx(0.12 * kStandardGravity / std::pow(10.0 * kPi, 2)));
  CHECK(parse_excitation("step:mm=30,at=2").step_mm == 30.0);
  CHECK_THROWS_WITH(parse_excitation("harmonic:f=x"), Catch::Contains("f=x is not a number"));
  CHECK_THROWS_WITH(parse_excitation("chirp"), Catch::Contains("unknown kind 'chirp'"));
}

TEST_CASE("a random base acceleration has the RMS its PSD gives and is reproducible from its seed") {
  ExcitationSpec e = parse_excitation("random:psd=1:0.02;20:0.02,seed=7,duration=60");
  e = with_default_timing(e);
  const BaseMotion m = base_motion(e, 1e-3);
  double sq = 0.0;
  for (double a : m.a_mm_s2) sq += a * a * 1e-6;
  // ∫S df = 0.02·19 = 0.38 (m/s²)²; 19 Hz·60 s = 1140 bins of two normal
  // amplitudes each: the variance's relative SD is 1/√1140 ≈ 3 %; allow 10 %.
  CHECK(sq / static_cast<double>(m.size()) == Approx(0.38).epsilon(0.10));
  const BaseMotion again = base_motion(e, 1e-3);
  CHECK(again.a_mm_s2 == m.a_mm_s2);
  // ẏ and y are ÿ's integrals: check by central differences inside.
  const std::size_t k = m.size() / 2;
  CHECK((m.v_mm_s[k + 1] - m.v_mm_s[k - 1]) / 2e-3 == Approx(m.a_mm_s2[k]).margin(10.0));  // (ωh)²/6 ≤ 0.3 % at 20 Hz of ~600 mm/s² RMS
}

namespace {

// The thesis damper (NOTES.md's truth, fitted currents 0 … 1.1 A) with the
// tables `mrid tables` builds for it at the bench stroke, and the loop of
// `controllers` under `excitations`.
ClosedLoopSummary thesis_loop(const std::vector<std::string>& controllers,
                              const std::vector<std::string>& excitations) {
  const FitRecord record = thesis_record();
  Damper damper(record);
  TableOptions t;
  t.stroke = Stroke{4.0, 4.0};
  resolve_table_axes(record, *t.stroke, {}, t);
  const TableSet tables = build_tables(record, t);
  ClosedLoopOptions o;
  o.controllers.clear();
  o.excitations.clear();
  for (const std::string& c : controllers) o.controllers.push_back(parse_controller(c));
  for (const std::string& e : excitations) o.excitations.push_back(parse_excitation(e));
  return run_closed_loop(damper, tables, o);
}

}  // namespace

// The seed's Table 6.1 has constant minimum current three times below
// maximum at 4 Hz (0.045 g against 0.145 g). The identified dynamic model
// does not give that, and this test holds what it gives instead, so that a
// change to the plant that alters it is seen: the thesis damper's viscous
// part alone (c0 = 2.33 N·s/mm) exceeds the seat's critical damping
// 2√(km) = 2.04 N·s/mm, and its 0 A yield force (α·z_max = 191 N) exceeds the
// seat's inertia force at 0.12 g (94 N), so at every current the seat rides
// with the base: transmissibility 1.03 (0.124 g of 0.12 g), min and max
// within 2 % of each other. docs/loop.md gives the numbers side by side.
TEST_CASE("the thesis damper at 0.12 g and 4 Hz: the seat rides with the base at minimum and maximum current") {
  const ClosedLoopSummary s = thesis_loop({"min", "max"}, {"harmonic:f=4,g=0.12"});
  const double lo = s.runs[0].metrics.accel_at_frequency_g, hi = s.runs[1].metrics.accel_at_frequency_g;
  INFO("min " << lo << " g, max " << hi << " g");
  CHECK(lo / 0.12 == Approx(1.0).margin(0.05));
  CHECK(hi / 0.12 == Approx(1.0).margin(0.05));
  CHECK(lo / hi == Approx(1.0).margin(0.02));
  // The stroke stays in the damper's pre-yield range (its z reaches half
  // its 4.4 saturation within ~0.1 mm of travel).
  CHECK(s.runs[0].metrics.stroke_peak_mm < 0.5);
}

// The seed's other finding holds, if narrowly: under the 50 mm step the
// highest constant current leaves the least stroke. The step's 10 ms rise
// drives ṡ to ~7.8 m/s, where c0·ṡ (~18 kN) dwarfs the current's share of
// the force (α from 44 to 58 N), so the lead is a fraction of a percent.
TEST_CASE("the thesis damper under the 50 mm step: maximum current leaves the least stroke") {
  const ClosedLoopSummary s = thesis_loop({"min", "constant=0.5", "max"}, {"step:mm=50"});
  const double low = s.runs[0].metrics.stroke_peak_mm, mid = s.runs[1].metrics.stroke_peak_mm;
  const double high = s.runs[2].metrics.stroke_peak_mm;
  INFO("peak stroke: min " << low << ", 0.5 A " << mid << ", max " << high << " mm");
  CHECK(high < mid);
  CHECK(mid < low);
}

// Energy: with E = ½mẋ² + ½ks², the equation of motion gives
// dE/dt = −F·ṡ − (k·s + F)·ẏ, so over any span ΔE + ∫F·ṡ dt + ∫(k·s + F)·ẏ dt = 0.
// The exported 1 kHz series integrated by the trapezoidal rule must close
// that balance; the rule's own error at ωh = 0.025 is ~(ωh)²/12 = 5e-5 of the
// power integrals: allow 1e-3 of the dissipated energy.
TEST_CASE("the seat's energy balance closes: stored energy, the damper's dissipation and the base's work") {
  const Seat seat;
  LinearDamper damper(0.8);
  const TableSet tables = linear_tables(0.8);
  LoopOptions o;
  o.current = {0.0, 1.0};
  ExcitationSpec e = with_default_timing(default_excitations()[0]);
  const BaseMotion base = base_motion(e, 1.0 / (o.controller_rate_hz * o.substeps));
  const LoopSeries s = simulate_loop(damper, parse_controller("min"), tables, base, o);
  const auto step = static_cast<std::size_t>(o.substeps);
  // In N·mm: kg·mm²/s² is 1e-3 N·mm.
  const auto energy = [&](std::size_t k) {
    const double sk = s.x_mm[k] - s.y_mm[k];
    return 0.5e-3 * seat.mass_kg * s.v_mm_s[k] * s.v_mm_s[k] + 0.5 * seat.stiffness_n_mm * sk * sk;
  };
  double dissipated = 0.0, base_work = 0.0;
  for (std::size_t k = 0; k + 1 < s.size(); ++k) {
    const double dt = s.t_s[k + 1] - s.t_s[k];
    const auto power = [&](std::size_t j, bool dissipation) {
      const double yd = base.v_mm_s[j * step], sd = s.v_mm_s[j] - yd;
      const double sj = s.x_mm[j] - s.y_mm[j];
      return dissipation ? s.delivered_n[j] * sd : (seat.stiffness_n_mm * sj + s.delivered_n[j]) * yd;
    };
    dissipated += 0.5 * dt * (power(k, true) + power(k + 1, true));
    base_work += 0.5 * dt * (power(k, false) + power(k + 1, false));
  }
  const double residual = energy(s.size() - 1) - energy(0) + dissipated + base_work;
  INFO("dissipated " << dissipated << " N·mm, residual " << residual);
  CHECK(dissipated > 0.0);
  CHECK(std::abs(residual) <= 1e-3 * dissipated);
}
