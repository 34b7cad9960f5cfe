// The tables' axes sized to the damper: from the stroke, the fitted currents
// and the forward grids' forces, on round steps.
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "tables/tables.h"

namespace mrid {

namespace {

// 1, 2 or 5 × 10^k: the smallest at least `x`.
double round_step_at_least(double x) {
  double decade = std::pow(10.0, std::floor(std::log10(x)));
  for (;; decade *= 10)
    for (double m : {1.0, 2.0, 5.0})
      // 1e-9 relative: a range of exactly max_intervals round steps keeps that step.
      if (m * decade >= x * (1 - 1e-9)) return m * decade;
}

// Axis values are written with 9 decimals (axis_values): ends the same.
double clean(double x) { return std::round(x * 1e9) / 1e9; }

std::vector<double> fitted_currents(const FitRecord& record) {
  std::vector<double> currents;
  if (record.family)
    for (const auto& r : record.family->runs) currents.push_back(r.current_a);
  else
    for (const auto& r : record.summary.runs) currents.push_back(r.current_a);
  return currents;
}

AxisRange with_request(AxisRange a, const AxisRequest& r) {
  if (r.min) a.min = *r.min;
  if (r.max) a.max = *r.max;
  if (r.step) a.step = *r.step;
  return a;
}

}  // namespace

AxisRange round_axis(double lo, double hi, const AxisRequest& r, int max_intervals) {
  if (r.min && r.max && r.step) return {*r.min, *r.max, *r.step};
  if (r.min) lo = *r.min;
  if (r.max) hi = *r.max;
  AxisRange a;
  if (r.step) {
    a.step = *r.step;
  } else {
    // A range of zero (one value) still needs a step: one unit of its size.
    const double span = hi > lo ? hi - lo : std::max(1.0, std::abs(hi));
    a.step = round_step_at_least(span / max_intervals);
  }
  if (!(a.step > 0) || !std::isfinite(a.step) || !std::isfinite(lo) || !std::isfinite(hi))
    return {lo, hi, a.step};  // axis_values says what is wrong, naming the axis
  // Outward to whole steps: from the given end when there is one, so that
  // (max − min) is always a whole number of steps.
  const double eps = 1e-9;
  if (r.min)
    a.min = lo;
  else if (r.max)
    a.min = clean(hi - std::ceil((hi - lo) / a.step - eps) * a.step);
  else
    a.min = clean(std::floor(lo / a.step + eps) * a.step);
  if (r.max)
    a.max = hi;
  else
    a.max = clean(a.min + std::max(1.0, std::ceil((hi - a.min) / a.step - eps)) * a.step);
  if (r.max && !r.min && !(a.min < a.max)) a.min = clean(a.max - a.step);
  return a;
}

void resolve_table_axes(const FitRecord& record, const Stroke& stroke, const TableAxesRequest& request,
                        TableOptions& options) {
  options.force_from_forward.reset();
  if (request.thesis_grid) {
    options.velocity_mm_s = with_request(kThesisVelocityAxis, request.velocity_mm_s);
    options.current_a = with_request(kThesisCurrentAxis, request.current_a);
    options.force_n = with_request(kThesisForceAxis, request.force_n);
    return;
  }
  const double peak = stroke.peak_velocity_mm_s();
  options.velocity_mm_s = round_axis(-peak, peak, request.velocity_mm_s, kMaxVelocitySteps);
  const std::vector<double> currents = fitted_currents(record);
  if (currents.empty()) {
    options.current_a = with_request(kThesisCurrentAxis, request.current_a);
  } else {
    const auto [lo, hi] = std::minmax_element(currents.begin(), currents.end());
    // A single fitted current spans no range: the seed's (and its warning
    // that rows beyond the fitted current are extrapolated).
    options.current_a = *hi > *lo ? round_axis(*lo, *hi, request.current_a, kMaxCurrentSteps)
                                  : with_request(kThesisCurrentAxis, request.current_a);
  }
  const AxisRequest& f = request.force_n;
  if (f.min && f.max && f.step)
    options.force_n = {*f.min, *f.max, *f.step};
  else
    options.force_from_forward = f;
}

AxisRange forward_force_axis(const TableSet& t, const AxisRequest& request) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Grid* g : {&t.force_accel_n, &t.force_decel_n})
    for (double f : g->values)
      if (std::isfinite(f)) lo = std::min(lo, f), hi = std::max(hi, f);
  if (!(lo <= hi)) throw Error("build_tables: the forward grids hold no finite force to size the force axis by");
  return round_axis(lo, hi, request, kMaxForceSteps);
}

void apply_forward_force_axis(TableSet& t, const TableOptions& options) {
  if (!options.force_from_forward) return;
  t.force_n = axis_values(forward_force_axis(t, *options.force_from_forward), "force");
}

double saturated_fraction(const FlagGrid<std::uint8_t>& g) {
  if (g.values.empty()) return 0.0;
  const auto n = std::count_if(g.values.begin(), g.values.end(), [](std::uint8_t s) { return s != kAchieved; });
  return static_cast<double>(n) / static_cast<double>(g.values.size());
}

double saturated_fraction(const TableSet& t) {
  const double a = saturated_fraction(t.current_accel_saturation), d = saturated_fraction(t.current_decel_saturation);
  const double na = static_cast<double>(t.current_accel_saturation.values.size());
  const double nd = static_cast<double>(t.current_decel_saturation.values.size());
  return na + nd > 0 ? (a * na + d * nd) / (na + nd) : 0.0;
}

}  // namespace mrid
