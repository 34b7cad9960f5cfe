// Building the grids from the current-dependent model.
#include <algorithm>
#include <vector>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/parallel.h"
#include "tables/tables.h"

namespace mrid {

namespace {

// p(x) with ascending coefficients.
double eval_poly(const std::vector<double>& c, double x) {
  double y = 0.0;
  for (auto it = c.rbegin(); it != c.rend(); ++it) y = y * x + *it;
  return y;
}

std::vector<double> derivative(const std::vector<double>& c) {
  std::vector<double> d;
  for (std::size_t k = 1; k < c.size(); ++k) d.push_back(static_cast<double>(k) * c[k]);
  return d;
}

// A root of the continuous f on [a, b] given f(a)·f(b) ≤ 0, to machine precision.
double bisect(const std::function<double(double)>& f, double a, double b) {
  double fa = f(a);
  for (int it = 0; it < 200 && b - a > 4 * std::numeric_limits<double>::epsilon() * (1 + b);
       ++it) {
    const double m = 0.5 * (a + b);
    const double fm = f(m);
    if (fm == 0.0) return m;
    if ((fm < 0) == (fa < 0)) {
      a = m;
      fa = fm;
    } else {
      b = m;
    }
  }
  return 0.5 * (a + b);
}

// Real roots of the polynomial c in the open interval (lo, hi), ascending.
// Exact for any degree: the roots of c' split [lo, hi] into pieces where c is
// monotone, so each piece holds at most one root, found by bisection.
std::vector<double> roots_in(std::vector<double> c, double lo, double hi) {
  while (!c.empty() && c.back() == 0.0) c.pop_back();
  if (c.size() < 2) return {};
  std::vector<double> pieces{lo};
  for (double r : roots_in(derivative(c), lo, hi)) pieces.push_back(r);
  pieces.push_back(hi);
  const auto p = [&](double x) { return eval_poly(c, x); };
  std::vector<double> roots;
  for (std::size_t k = 0; k + 1 < pieces.size(); ++k) {
    const double fa = p(pieces[k]), fb = p(pieces[k + 1]);
    if (fa == 0.0 && k > 0) roots.push_back(pieces[k]);
    else if (fa * fb < 0.0) roots.push_back(bisect(p, pieces[k], pieces[k + 1]));
  }
  return roots;
}

// Coefficients (ascending in I) of F(I) = c0·v + f0 + k0(I)·x + α(I)·z.
std::vector<double> force_polynomial(const CurrentModel& m, double v, double x, double z) {
  const auto& a = m.alpha.coefficients;
  const auto& k = m.k0.coefficients;
  std::vector<double> c(std::max<std::size_t>({a.size(), k.size(), 1}), 0.0);
  for (std::size_t i = 0; i < k.size(); ++i) c[i] += k[i] * x;
  for (std::size_t i = 0; i < a.size(); ++i) c[i] += a[i] * z;
  c[0] += m.c0 * v + m.f0;
  return c;
}

void check_model(const CurrentModel& m, const Stroke& stroke) {
  const bool finite = std::isfinite(m.c0) && std::isfinite(m.f0) && std::isfinite(m.shape.A) &&
                      std::isfinite(m.shape.beta) && std::isfinite(m.shape.gamma) &&
                      std::isfinite(m.shape.n);
  if (!finite) throw Error("build_tables: the model has a non-finite shared parameter");
  for (const auto* p : {&m.alpha, &m.k0})
    for (double c : p->coefficients)
      if (!std::isfinite(c)) throw Error("build_tables: the model has a non-finite polynomial coefficient");
  if (!(stroke.frequency_hz > 0) || !(stroke.amplitude_mm > 0))
    throw Error("build_tables: the stroke needs a positive frequency and amplitude (got " +
                std::to_string(stroke.frequency_hz) + " Hz, " +
                std::to_string(stroke.amplitude_mm) + " mm)");
}

struct BranchState {
  std::vector<double> x, z;
};

// The forward cells of a branch (and its inverse cells, `inverse`, which
// need the force axis: with a fitted one they come in a second call).
void fill_model_branch(const CurrentModel& m, const TableSet& t, const BranchState& s,
                       const std::vector<bool>& clamped, Grid& force, FlagGrid<std::uint8_t>& flags,
                       Grid& current, FlagGrid<std::uint8_t>& saturation, bool forward, bool inverse) {
  const std::size_t ni = t.current_a.size(), nv = t.velocity_mm_s.size(), nf = t.force_n.size();
  if (forward) {
    force = {ni, nv, std::vector<double>(ni * nv)};
    flags = {ni, nv, std::vector<std::uint8_t>(ni * nv, kForwardExact)};
  }
  if (inverse) {
    current = {nv, nf, std::vector<double>(nv * nf)};
    saturation = {nv, nf, std::vector<std::uint8_t>(nv * nf, kAchieved)};
  }
  const double lo = t.current_a.front(), hi = t.current_a.back();
  for (std::size_t j = 0; j < nv; ++j) {
    // Beyond the stroke's peak the cell holds the peak-velocity value (the
    // state is clamped there too): never an extrapolation of the c0·v term.
    const double peak = t.peak_velocity_mm_s;
    const double v = std::clamp(t.velocity_mm_s[j], -peak, peak);
    const std::vector<double> c = force_polynomial(m, v, s.x[j], s.z[j]);
    const auto F = [&c](double I) { return eval_poly(c, I); };
    if (forward)
      for (std::size_t i = 0; i < ni; ++i) {
        force.values[i * nv + j] = F(t.current_a[i]);
        if (clamped[j]) flags.values[i * nv + j] = kBeyondPeakVelocity;
      }
    if (!inverse) continue;
    std::vector<double> breaks{lo};
    for (double r : roots_in(derivative(c), lo, hi)) breaks.push_back(r);
    breaks.push_back(hi);
    for (std::size_t k = 0; k < nf; ++k) {
      const InverseResult r = solve_current(F, breaks, t.force_n[k]);
      current.values[j * nf + k] = r.current_a;
      saturation.values[j * nf + k] = r.saturation;
    }
  }
}

// A shape that varies with current: one steady loop per grid current (the
// state x at a velocity is the stroke's, z the shape's), forward cells exact
// at the grid currents; the inverse inverts F(I) linear between them — the
// interpolation a controller applies to the forward grid.
void fill_varying_forward(const CurrentModel& m, TableSet& t, const std::vector<BranchStates>& states,
                          bool accelerating) {
  const std::size_t ni = t.current_a.size(), nv = t.velocity_mm_s.size();
  Grid& force = accelerating ? t.force_accel_n : t.force_decel_n;
  FlagGrid<std::uint8_t>& flags = accelerating ? t.force_accel_flags : t.force_decel_flags;
  force = {ni, nv, std::vector<double>(ni * nv)};
  flags = {ni, nv, std::vector<std::uint8_t>(ni * nv, kForwardExact)};
  const double peak = t.peak_velocity_mm_s;
  for (std::size_t i = 0; i < ni; ++i) {
    const BranchStates& s = states[i];
    const BoucWenParams p = m.at(t.current_a[i]);
    for (std::size_t j = 0; j < nv; ++j) {
      const double v = std::clamp(t.velocity_mm_s[j], -peak, peak);
      const double x = accelerating ? s.x_accel_mm[j] : s.x_decel_mm[j];
      const double z = accelerating ? s.z_accel[j] : s.z_decel[j];
      force.values[i * nv + j] = p.c0 * v + p.f0 + p.k0 * x + p.alpha * z;
      if (s.clamped[j]) flags.values[i * nv + j] = kBeyondPeakVelocity;
    }
  }
}

void fill_varying_shape(const CurrentModel& m, const Stroke& stroke, const TableOptions& options,
                        TableSet& t) {
  std::vector<HysteresisShape> shapes;
  for (double I : t.current_a) shapes.push_back(m.shape_at(I));
  const std::vector<BranchStates> states =
      steady_branch_states(shapes, stroke, t.velocity_mm_s, options.steps_per_cycle);
  // The two branches fill disjoint grids: in parallel where cores allow.
  parallel_for(2, thread_count(0, 2), [&](std::size_t k) { fill_varying_forward(m, t, states, k == 0); });
  apply_forward_force_axis(t, options);
  parallel_for(2, thread_count(0, 2), [&](std::size_t k) {
    if (k == 0) fill_inverse_from_forward(t, t.force_accel_n, t.current_accel_a, t.current_accel_saturation);
    else fill_inverse_from_forward(t, t.force_decel_n, t.current_decel_a, t.current_decel_saturation);
  });
}

}  // namespace

std::vector<double> axis_values(const AxisRange& r, const std::string& axis) {
  // The flags (and a batch's [tables] keys) that set the axis, for the message.
  const std::string prefix = axis == "velocity" ? "v" : axis == "current" ? "i" : axis == "force" ? "f" : "";
  const std::string name = "'" + axis + "'" +
      (prefix.empty() ? "" : " (--" + prefix + "-min, --" + prefix + "-max, --" + prefix + "-step)");
  if (!std::isfinite(r.min) || !std::isfinite(r.max) || !std::isfinite(r.step))
    throw Error("table axis " + name + ": min, max and step must be finite numbers");
  if (!(r.step > 0)) throw Error("table axis " + name + ": step must be positive");
  if (!(r.max > r.min)) throw Error("table axis " + name + ": max must exceed min");
  const double steps = (r.max - r.min) / r.step;
  const double whole = std::round(steps);
  if (std::abs(steps - whole) > 1e-6)
    throw Error("table axis " + name + ": max − min = " + std::to_string(r.max - r.min) +
                " is not a whole number of steps of " + std::to_string(r.step));
  if (whole > 1e5) throw Error("table axis " + name + ": more than 100000 points");
  std::vector<double> v(static_cast<std::size_t>(whole) + 1);
  // min + k·step, rounded to 1e-9 so that e.g. 0.07 A reads back as 0.07, not 0.07000000000000001.
  for (std::size_t k = 0; k < v.size(); ++k)
    v[k] = std::round((r.min + static_cast<double>(k) * r.step) * 1e9) / 1e9;
  v.back() = r.max;
  return v;
}

InverseResult solve_current(const std::function<double(double)>& F,
                            const std::vector<double>& breaks, double target) {
  if (breaks.empty()) throw Error("solve_current: no current range");
  const auto g = [&](double I) { return F(I) - target; };
  // Smallest current that achieves the demand: the first monotone piece whose
  // ends straddle it (a controller should not spend more current than needed).
  for (std::size_t k = 0; k + 1 < breaks.size(); ++k) {
    const double ga = g(breaks[k]), gb = g(breaks[k + 1]);
    if (ga == 0.0) return {breaks[k], kAchieved};
    if (ga * gb < 0.0) return {bisect(g, breaks[k], breaks[k + 1]), kAchieved};
  }
  if (g(breaks.back()) == 0.0) return {breaks.back(), kAchieved};
  // Unreachable: F − F* has one sign on the whole range, so |F − F*| is
  // smallest at an end of a monotone piece. Ties go to the smaller current.
  std::size_t best = 0;
  for (std::size_t k = 1; k < breaks.size(); ++k)
    if (std::abs(g(breaks[k])) < std::abs(g(breaks[best]))) best = k;
  return {breaks[best], g(breaks[best]) > 0 ? kBelowAchievable : kAboveAchievable};
}

TableSet model_table_axes(const Stroke& stroke, const TableOptions& options) {
  if (options.steps_per_cycle < 64)
    throw Error("build_tables: steps_per_cycle must be at least 64");
  TableSet t;
  t.velocity_mm_s = axis_values(options.velocity_mm_s, "velocity");
  t.current_a = axis_values(options.current_a, "current");
  t.force_n = axis_values(options.force_n, "force");
  t.peak_velocity_mm_s = stroke.peak_velocity_mm_s();
  t.source = "model";
  return t;
}

TableSet build_tables(const CurrentModel& model, const Stroke& stroke,
                      const TableOptions& options) {
  check_model(model, stroke);
  TableSet t = model_table_axes(stroke, options);
  if (model.shape_varies()) {
    fill_varying_shape(model, stroke, options, t);
    return t;
  }
  // z depends on the shape only, so one steady loop serves every current.
  const BranchStates s =
      steady_branch_states(model.shape, stroke, t.velocity_mm_s, options.steps_per_cycle);
  const auto fill = [&](bool forward, bool inverse) {
    parallel_for(2, thread_count(0, 2), [&](std::size_t k) {
      if (k == 0)
        fill_model_branch(model, t, {s.x_accel_mm, s.z_accel}, s.clamped, t.force_accel_n, t.force_accel_flags,
                          t.current_accel_a, t.current_accel_saturation, forward, inverse);
      else
        fill_model_branch(model, t, {s.x_decel_mm, s.z_decel}, s.clamped, t.force_decel_n, t.force_decel_flags,
                          t.current_decel_a, t.current_decel_saturation, forward, inverse);
    });
  };
  if (options.force_from_forward) {
    fill(true, false);
    apply_forward_force_axis(t, options);
    fill(false, true);
  } else {
    fill(true, true);
  }
  return t;
}

}  // namespace mrid
