// Building the grids from measured, conditioned runs (the seed's appendix
// method, made cycle-aware), and from a fit.json record.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <sstream>

#include "core/error.h"
#include "core/format.h"
#include "fit/pipeline.h"
#include "io/campaign.h"
#include "tables/tables.h"

namespace mrid {

namespace {

// Force of one run's branch at each grid velocity, with flags.
struct BranchRow {
  std::vector<double> force;
  std::vector<std::uint8_t> flags;
};

// Every time the branch's velocity passes a grid velocity between two
// consecutive samples of the span, the force is interpolated there; the
// crossings of all cycles are averaged. (The seed's interp1 on the raw,
// unsorted samples mixes cycles; this is what it means to do.)
BranchRow sample_branch(const ConditionedRun& run, bool accelerating,
                        const std::vector<double>& grid) {
  const std::size_t nv = grid.size();
  std::vector<double> sum(nv, 0.0);
  std::vector<int> count(nv, 0);
  const Eigen::Index first = run.span.first, last = run.span.first + run.span.count;
  const auto on_branch = [&](Eigen::Index k) { return (run.a_mm_s2[k] > 0) == accelerating; };
  Eigen::Index vmin_k = -1, vmax_k = -1;
  for (Eigen::Index k = first; k < last; ++k) {
    if (!on_branch(k)) continue;
    if (vmin_k < 0 || run.v_mm_s[k] < run.v_mm_s[vmin_k]) vmin_k = k;
    if (vmax_k < 0 || run.v_mm_s[k] > run.v_mm_s[vmax_k]) vmax_k = k;
    if (k + 1 >= last || !on_branch(k + 1)) continue;
    const double v0 = run.v_mm_s[k], v1 = run.v_mm_s[k + 1];
    if (v0 == v1) continue;
    const auto lo = std::lower_bound(grid.begin(), grid.end(), std::min(v0, v1));
    const auto hi = std::upper_bound(grid.begin(), grid.end(), std::max(v0, v1));
    for (auto it = lo; it != hi; ++it) {
      const double w = (*it - v0) / (v1 - v0);
      const auto j = static_cast<std::size_t>(it - grid.begin());
      sum[j] += (1 - w) * run.force_n[k] + w * run.force_n[k + 1];
      ++count[j];
    }
  }
  if (vmin_k < 0)
    throw Error(run.file + ": no " + std::string(accelerating ? "accelerating" : "decelerating") +
                " samples in the span");
  BranchRow row{std::vector<double>(nv), std::vector<std::uint8_t>(nv, kForwardExact)};
  for (std::size_t j = 0; j < nv; ++j) {
    if (count[j] > 0) {
      row.force[j] = sum[j] / count[j];
    } else {
      // Beyond the measured branch: hold the force at its extreme velocity.
      const Eigen::Index k = grid[j] > run.v_mm_s[vmax_k] ? vmax_k : vmin_k;
      row.force[j] = run.force_n[k];
      row.flags[j] = kBeyondPeakVelocity;
    }
  }
  return row;
}

// Linear interpolation across the runs' currents, held constant beyond them.
void fill_data_forward(const std::vector<ConditionedRun>& runs, const std::vector<double>& rows_I,
                       bool accelerating, const std::vector<double>& grid_v, Grid& force,
                       FlagGrid<std::uint8_t>& flags) {
  std::vector<BranchRow> per_run;
  std::vector<double> run_I;
  for (const auto& r : runs) {
    per_run.push_back(sample_branch(r, accelerating, grid_v));
    run_I.push_back(r.current_a);
  }
  const std::size_t ni = rows_I.size(), nv = grid_v.size();
  force = {ni, nv, std::vector<double>(ni * nv)};
  flags = {ni, nv, std::vector<std::uint8_t>(ni * nv)};
  for (std::size_t i = 0; i < ni; ++i) {
    const double I = std::clamp(rows_I[i], run_I.front(), run_I.back());
    const auto [r, w] = lookup_detail::locate(run_I, I);
    const std::size_t r1 = std::min(r + 1, runs.size() - 1);
    const bool outside = rows_I[i] < run_I.front() - 1e-9 || rows_I[i] > run_I.back() + 1e-9;
    for (std::size_t j = 0; j < nv; ++j) {
      force.values[i * nv + j] = (1 - w) * per_run[r].force[j] + w * per_run[r1].force[j];
      flags.values[i * nv + j] = per_run[r].flags[j] | per_run[r1].flags[j] |
                                 (outside ? kOutsideRunCurrents : 0);
    }
  }
}

std::vector<ConditionedRun> sorted_runs(std::vector<ConditionedRun> runs) {
  if (runs.empty()) throw Error("build_tables_from_data: no runs");
  std::sort(runs.begin(), runs.end(),
            [](const auto& a, const auto& b) { return a.current_a < b.current_a; });
  for (std::size_t k = 1; k < runs.size(); ++k)
    if (runs[k].current_a == runs[k - 1].current_a)
      throw Error(runs[k].file + " and " + runs[k - 1].file + " have the same current " +
                  std::to_string(runs[k].current_a) + " A; the data tables need one run per current");
  return runs;
}

std::string range_text(double lo, double hi) {
  std::ostringstream s;
  s << lo << " to " << hi << " A";
  return s.str();
}

// A table's warning: in the set (tables.json) and on stderr.
void warn(TableSet& t, const std::string& w) {
  t.warnings.push_back(w);
  std::cerr << "mrid: warning: " << w << "\n";
}

// Warns and flags forward rows when the table's current range extends beyond
// the runs the model was fitted to.
void check_current_range(TableSet& t, const std::vector<double>& run_currents,
                         const std::string& what) {
  if (run_currents.empty()) return;
  const auto [lo, hi] = std::minmax_element(run_currents.begin(), run_currents.end());
  const double tol = 1e-9;
  if (t.current_a.front() >= *lo - tol && t.current_a.back() <= *hi + tol) return;
  const std::string w = "table current range " +
                        range_text(t.current_a.front(), t.current_a.back()) +
                        " extends beyond the " + what + " (" + range_text(*lo, *hi) +
                        "); rows outside are extrapolated and flagged";
  warn(t, w);
  for (auto* flags : {&t.force_accel_flags, &t.force_decel_flags})
    for (std::size_t i = 0; i < flags->rows; ++i)
      if (t.current_a[i] < *lo - tol || t.current_a[i] > *hi + tol)
        for (std::size_t j = 0; j < flags->cols; ++j)
          flags->values[i * flags->cols + j] |= kOutsideRunCurrents;
}

}  // namespace

// Inverse cells from a forward grid: F(I) is piecewise linear between the
// current nodes, so each piece is monotone and the nodes are the breakpoints.
void fill_inverse_from_forward(const TableSet& t, const Grid& force, Grid& current,
                               FlagGrid<std::uint8_t>& saturation) {
  const std::size_t ni = t.current_a.size(), nv = t.velocity_mm_s.size(), nf = t.force_n.size();
  current = {nv, nf, std::vector<double>(nv * nf)};
  saturation = {nv, nf, std::vector<std::uint8_t>(nv * nf)};
  std::vector<double> column(ni);
  for (std::size_t j = 0; j < nv; ++j) {
    for (std::size_t i = 0; i < ni; ++i) column[i] = force(i, j);
    const int monotone = lookup_detail::strict_monotonicity(column);
    for (std::size_t k = 0; k < nf; ++k) {
      const auto [I, sat] =
          monotone != 0
              ? lookup_detail::invert_strictly_monotone(t.current_a, column, t.force_n[k], monotone > 0)
              : lookup_detail::invert_piecewise_linear(t.current_a, column, t.force_n[k]);
      current.values[j * nf + k] = I;
      saturation.values[j * nf + k] = sat;
    }
  }
}


TableSet build_tables_from_data(const std::vector<ConditionedRun>& unsorted,
                                const TableOptions& options) {
  const std::vector<ConditionedRun> runs = sorted_runs(unsorted);
  TableSet t;
  t.velocity_mm_s = axis_values(options.velocity_mm_s, "velocity");
  t.current_a = axis_values(options.current_a, "current");
  t.force_n = axis_values(options.force_n, "force");
  t.source = "data";
  for (const auto& r : runs)
    for (Eigen::Index k = r.span.first; k < r.span.first + r.span.count; ++k)
      t.peak_velocity_mm_s = std::max(t.peak_velocity_mm_s, std::abs(r.v_mm_s[k]));
  fill_data_forward(runs, t.current_a, true, t.velocity_mm_s, t.force_accel_n,
                    t.force_accel_flags);
  fill_data_forward(runs, t.current_a, false, t.velocity_mm_s, t.force_decel_n,
                    t.force_decel_flags);
  apply_forward_force_axis(t, options);
  fill_inverse_from_forward(t, t.force_accel_n, t.current_accel_a, t.current_accel_saturation);
  fill_inverse_from_forward(t, t.force_decel_n, t.current_decel_a, t.current_decel_saturation);
  std::vector<double> currents;
  for (const auto& r : runs) currents.push_back(r.current_a);
  check_current_range(t, currents, "measured runs' currents");
  return t;
}

namespace {

// The default axes are the thesis bench's (forces −540 … 480 N, velocities
// −96 … 99 mm/s): another damper's tables can outgrow them. Say so (in the
// set and on stderr), with the flags that widen them, rather than leave a
// user to find most inverse cells saturated or fast motion clamped.
void check_axes_cover(TableSet& t) {
  if (t.velocity_mm_s.empty() || t.force_n.empty()) return;
  const double v_lo = t.velocity_mm_s.front(), v_hi = t.velocity_mm_s.back();
  const double peak = t.peak_velocity_mm_s;
  // 10 % of slack: the thesis bench's own stroke peaks at 100.5 mm/s, just
  // beyond its 99 mm/s axis, by the thesis's choice.
  if (peak > 0 && (peak > 1.1 * v_hi || -peak < 1.1 * v_lo)) {
    warn(t, fmt::format("the stroke's peak velocity {:.4g} mm/s lies beyond the velocity axis ({:.4g} … {:.4g} mm/s): "
                  "faster motion is looked up at the axis's edge; widen it with --v-min/--v-max",
                        peak, v_lo, v_hi));
  }
  double f_lo = INFINITY, f_hi = -INFINITY;
  for (const Grid* g : {&t.force_accel_n, &t.force_decel_n})
    for (double f : g->values)
      if (std::isfinite(f)) f_lo = std::min(f_lo, f), f_hi = std::max(f_hi, f);
  const double a_lo = t.force_n.front(), a_hi = t.force_n.back();
  const double step = t.force_n.size() > 1 ? t.force_n[1] - t.force_n[0] : 0.0;
  if (f_lo < a_lo - step || f_hi > a_hi + step) {
    warn(t, fmt::format("the forward forces reach {:.4g} … {:.4g} N, beyond the inverse grids' force axis "
                  "({:.4g} … {:.4g} N): stronger demands are not in the tables; widen it with --f-min/--f-max",
                        f_lo, f_hi, a_lo, a_hi));
  }
}

// Tables of a stroke faster or larger than any the model was fitted to
// (by MotionRange's margin, as validate) are the model's extrapolation: on
// fixtures/real that is where held-out strokes were predicted worst.
void check_stroke_within_fit(TableSet& t, const FitRecord& record, const Stroke& stroke) {
  const std::optional<MotionRange> fitted = fitted_motion(record);
  if (!fitted) return;
  const bool faster = fitted->faster(stroke.peak_velocity_mm_s());
  const bool larger = fitted->larger(stroke.amplitude_mm);
  if (!faster && !larger) return;
  warn(t, fmt::format("the tables' stroke ({:.4g} Hz, {:.4g} mm: {:.4g} mm/s) is {} than any fitted stroke (at most {:.4g} mm, "
                "{:.4g} mm/s): its loops extrapolate the model",
                stroke.frequency_hz, stroke.amplitude_mm, stroke.peak_velocity_mm_s(),
                faster && larger ? "faster and larger" : (faster ? "faster" : "larger"), fitted->amplitude_mm,
                      fitted->peak_speed_mm_s));
}

// "F,X; F,X" as --stroke takes them.
std::string stroke_list(const std::vector<Stroke>& strokes) {
  std::string list;
  for (const Stroke& s : strokes) {
    list += fmt::format("{}{:.4g},{:.4g}", list.empty() ? "" : "; ", s.frequency_hz, s.amplitude_mm);
  }
  return list;
}

}  // namespace

Stroke table_stroke(const FitRecord& record, const TableOptions& options,
                    const std::string& fit_json) {
  if (options.stroke) return *options.stroke;
  if (record.has_single_stroke()) return record.stroke;
  const std::string list = stroke_list(record.strokes);
  if (record.strokes.empty())
    throw Error(fit_json + ": the campaign's records have no periodic stroke (white-noise tests); "
                "the tables' loops need one: choose it with --stroke F,X (Hz, mm), e.g. --stroke 4,4");
  throw Error(fit_json + ": the campaign holds " + std::to_string(record.strokes.size()) +
              " strokes; choose one with --stroke F,X (Hz, mm), e.g. one of: " + list);
}

TableSet build_tables(const FitRecord& record, const TableOptions& options) {
  const Stroke stroke = table_stroke(record, options, record.campaign_source.string());
  if (options.from_data) {
    // The fit accepted this manifest; reading it back is no place to refuse its notes.
    const Campaign campaign = load_campaign(record.campaign_source, {.lenient = true});
    ConditionOptions cond;
    cond.cutoff_hz = record.cutoff_hz;
    cond.zero_phase = record.zero_phase;
    cond.thesis = record.thesis;
    std::vector<ConditionedRun> runs;
    for (const RunTrace& trace : campaign.runs) {
      ConditionedRun run = condition_run(trace, cond);
      // Measured loops hold one stroke each: tables come from the chosen one.
      if (same_stroke({run.stroke_frequency_hz, run.stroke_amplitude_mm}, stroke))
        runs.push_back(std::move(run));
    }
    if (runs.empty())
      throw Error(record.campaign_source.string() + ": no run has the stroke " +
                  std::to_string(stroke.frequency_hz) + " Hz, " + std::to_string(stroke.amplitude_mm) +
                  " mm asked for the tables (--from-data needs a measured stroke" +
                  (record.strokes.empty() ? std::string(")") : "; the campaign's: " + stroke_list(record.strokes) + ")"));
    TableSet t = build_tables_from_data(runs, options);
    check_axes_cover(t);
    return t;
  }
  TableSet t = record.family ? build_tables(record.family->joint.model, stroke, options)
                             : build_tables(record.summary.joint.model, stroke, options);
  std::vector<double> currents;
  if (record.family)
    for (const auto& r : record.family->runs) currents.push_back(r.current_a);
  else
    for (const auto& r : record.summary.runs) currents.push_back(r.current_a);
  check_current_range(t, currents, "fitted runs' currents");
  check_stroke_within_fit(t, record, stroke);
  check_axes_cover(t);
  return t;
}

}  // namespace mrid
