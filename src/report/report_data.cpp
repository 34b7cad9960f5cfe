#include "report/report_data.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.h"
#include "report/figure_script.h"
#include "fit/residual.h"
#include "io/campaign.h"

namespace mrid::report_internal {

namespace fs = std::filesystem;

double RunCurves::rmse_n() const {
  const Eigen::VectorXd r = residual_n();
  return r.size() ? std::sqrt(r.squaredNorm() / static_cast<double>(r.size())) : 0.0;
}

namespace {

fs::path campaign_path(const FitRecord& record, const fs::path& fit_json,
                       const std::optional<fs::path>& campaign_override) {
  const fs::path source = campaign_override ? *campaign_override : record.campaign_source;
  if (source.empty())
    throw Error(fit_json.string() + ": records no campaign source; pass the campaign with --campaign");
  if (!fs::exists(source)) {
    std::string m = fit_json.string() + ": the campaign '" + source.string() + "' does not exist";
    if (!campaign_override && source.is_relative())
      m += " (the path is relative to the folder `mrid fit` ran in: run `mrid report` there, or "
           "pass the campaign with --campaign)";
    throw Error(m);
  }
  return source;
}

// The run's file as fit.json records it: relative to the campaign's folder.
std::string recorded_name(const RunTrace& run, const Campaign& c) {
  return campaign_relative_name(run.file.string(), c.source);
}

template <class Fit>
bool same_current(const RunTrace& run, const Fit& fit) {
  return std::abs(run.current_a - fit.current_a) < 1e-9;
}

template <class Fit>
const RunTrace& find_run(const Campaign& c, const Fit& fit, const fs::path& fit_json) {
  if (!fit.file.empty()) {
    // The cheap tests first: a recorded name ends in the file's name, and
    // recorded_name resolves paths on the file system.
    const fs::path recorded(fit.file);
    for (const RunTrace& run : c.runs)
      if (run.segment == fit.segment && run.file.filename() == recorded.filename() &&
          (run.file == recorded || recorded_name(run, c) == fit.file))
        return run;
    // Older records hold other path forms; the file name and current still identify the run.
    for (const RunTrace& run : c.runs)
      if (run.file.filename() == fs::path(fit.file).filename() && same_current(run, fit) &&
          run.segment == fit.segment)
        return run;
  }
  // A record without the file name: the current identifies the run if no other shares it.
  const RunTrace* match = nullptr;
  int matches = 0;
  for (const RunTrace& run : c.runs)
    if (same_current(run, fit)) match = &run, ++matches;
  if (fit.file.empty() && matches == 1) return *match;
  throw Error(fit_json.string() + ": run '" + fit.file + "' (" + std::to_string(fit.current_a) +
              " A) is not in the campaign '" + c.source.string() + "'");
}

ConditionOptions conditioning_as_fitted(const FitRecord& record, const Campaign& campaign,
                                        const std::optional<CampaignSettings>& settings) {
  CampaignSettings cli = settings.value_or(CampaignSettings{});
  if (!settings) {
    // Standalone report: fit.json records the filter the fit used, not the
    // command line; the cut-off stays automatic when that reproduces it.
    cli.thesis = record.thesis;
    cli.filter.zero_phase = record.zero_phase;
  }
  return condition_options(merge_settings(cli, campaign));
}

// What every run's curves hold whatever the model: times, the measured
// force over the span and the whole record's displacement with the window.
RunCurves span_curves(const ConditionedRun& run, double current_a, const std::string& file) {
  RunCurves c;
  c.file = file;
  c.current_a = current_a;
  const Eigen::Index first = run.span.first, count = run.span.count;
  c.t_s = Eigen::VectorXd::LinSpaced(count, static_cast<double>(first),
                                     static_cast<double>(first + count - 1)) /
          run.sample_rate_hz;
  c.force_filtered_n = run.force_n.segment(first, count);
  const Eigen::Index n = run.x_mm.size();
  c.record_t_s = Eigen::VectorXd::LinSpaced(n, 0.0, static_cast<double>(n - 1)) / run.sample_rate_hz;
  c.record_x_mm = run.x_mm;
  c.window_t0_s = static_cast<double>(first) / run.sample_rate_hz;
  c.window_t1_s = static_cast<double>(first + count) / run.sample_rate_hz;
  return c;
}

RunCurves curves_of(const ConditionedRun& run, const RunFit& fit, bool thesis,
                    const std::string& file) {
  using fit_internal::make_fit_data;
  const fit_internal::FitData d = make_fit_data(run, thesis, fit.prelude_cycles);
  const BoucWenParams& p = fit.params.value;
  // RK4 substeps only matter for n ≠ 2 (n = 2 is solved exactly); the fitter's
  // own count is not in fit.json, so take the count its accuracy rule asks for.
  const int substeps = std::max({1, fit.substeps, rk4_substeps(shape_of(p), d.dx_max)});
  const Eigen::VectorXd z =
      simulate_z(shape_of(p), d.x_path, 0.0, substeps).segment(d.prelude, d.x().size());
  RunCurves c = span_curves(run, fit.current_a, file);
  c.x_mm = d.x();
  c.v_mm_s = d.v();
  c.force_target_n = d.f();
  c.force_model_n = (p.c0 * d.v() + p.k0 * d.x() + p.alpha * z).array() + p.f0;
  return c;
}

// The same for another family: its per-run parameters along the fitter's own
// path (fit/family_fit.h make_run_path: prelude cycles, then the span).
RunCurves curves_of(const ConditionedRun& run, const FamilyRunFit& fit, const Family& family,
                    const std::string& file) {
  const RunPath path = make_run_path(run, std::max(1, fit.prelude_cycles));
  RunCurves c = span_curves(run, fit.current_a, file);
  const Eigen::Index first = run.span.first, count = run.span.count;
  c.x_mm = run.x_mm.segment(first, count);
  c.v_mm_s = run.v_mm_s.segment(first, count);
  c.force_target_n = path.force_n;
  c.force_model_n = simulate_force(family, fit.value, path.view());
  return c;
}

// A run with a current channel: the joint model along its current, through
// the fitted lag.
RunCurves curves_for(const ConditionedRun& run, const FamilyVaryingRun& fit, const FitRecord& record,
                     const std::string& file) {
  const RunPath path = make_run_path(run, 1);
  RunCurves c = span_curves(run, fit.current_a, file);
  const Eigen::Index first = run.span.first, count = run.span.count;
  c.x_mm = run.x_mm.segment(first, count);
  c.v_mm_s = run.v_mm_s.segment(first, count);
  c.force_target_n = path.force_n;
  const FamilyJointFit& joint = record.family->joint;
  c.force_model_n = simulate_run_model(joint.model, joint.eta_per_s, path, run.current_a);
  return c;
}

RunCurves curves_for(const ConditionedRun& run, const RunFit& fit, const FitRecord& record,
                     const std::string& file) {
  return curves_of(run, fit, record.thesis, file);
}

RunCurves curves_for(const ConditionedRun& run, const FamilyRunFit& fit, const FitRecord& record,
                     const std::string& file) {
  return curves_of(run, fit, *record.family->family, file);
}

template <class Fit>
void rebuild_runs(const FitRecord& record, const std::vector<Fit>& fits, const Campaign& campaign,
                  ConditionOptions options, const fs::path& fit_json, RebuiltCampaign& out) {
  for (const Fit& fit : fits) {
    const RunTrace& trace = find_run(campaign, fit, fit_json);
    if (fit.span_count > 0) {  // the samples the fit used, as recorded in fit.json
      options.span.first_sample = fit.span_first;
      options.span.last_sample = fit.span_first + fit.span_count - 1;
    }
    // Each run's own cut-off as fitted (runs of several strokes have several);
    // records from before per-run cut-offs hold the first run's only.
    ConditionOptions run_options = options;
    if (fit.cutoff_hz > 0) run_options.cutoff_hz = fit.cutoff_hz;
    ConditionedRun run = condition_run(trace, run_options);
    if (fit.cutoff_hz <= 0 && &fit == &fits.front() && record.cutoff_hz > 0 &&
        std::abs(run.cutoff_hz - record.cutoff_hz) > 1e-9 * record.cutoff_hz) {
      options.cutoff_hz = record.cutoff_hz;  // the automatic choice differs: use the recorded one
      run = condition_run(trace, options);
    }
    const std::string file = fit.file.empty() ? recorded_name(trace, campaign) : fit.file;
    out.runs.push_back(curves_for(run, fit, record, file));
    const double rebuilt = out.runs.back().rmse_n();
    // The fit's RMSE comes from Ceres's final cost; the same residual vector
    // rebuilt here agrees to rounding. A larger gap means the data changed
    // since the fit (or fit.json predates recorded spans).
    if (std::abs(rebuilt - fit.rmse_n) > 1e-3 * std::max(fit.rmse_n, 1e-12)) {
      std::ostringstream m;
      m << file << ": the residuals rebuilt from the campaign (RMSE " << rebuilt
        << " N) differ from the fit's (RMSE " << fit.rmse_n
        << " N): the data changed since the fit, so the plots may not "
           "show what was fitted";
      out.warnings.push_back(m.str());
    }
  }
}

}  // namespace

RebuiltCampaign rebuild_campaign(const FitRecord& record, const fs::path& fit_json,
                                 const std::optional<fs::path>& campaign_override,
                                 const std::optional<CampaignSettings>& settings, const Campaign* loaded) {
  std::optional<Campaign> read;
  const Campaign& campaign =
      loaded ? *loaded : read.emplace(load_campaign(campaign_path(record, fit_json, campaign_override),
                                              {.lenient = true}));  // accepted by the fit
  ConditionOptions options = conditioning_as_fitted(record, campaign, settings);
  RebuiltCampaign out;
  out.warnings = campaign.warnings;
  out.campaign_runs = campaign.runs.size();
  if (record.family) {
    rebuild_runs(record, record.family->runs, campaign, options, fit_json, out);
    rebuild_runs(record, record.family->varying, campaign, options, fit_json, out);
  } else
    rebuild_runs(record, record.summary.runs, campaign, options, fit_json, out);
  return out;
}

std::vector<Eigen::Index> thinned_indices(Eigen::Index n, int max_points) {
  const Eigen::Index stride = std::max<Eigen::Index>(1, (n + max_points - 1) / std::max(1, max_points));
  std::vector<Eigen::Index> idx;
  for (Eigen::Index i = 0; i < n; i += stride) idx.push_back(i);
  return idx;
}

std::vector<Eigen::Index> envelope_indices(const Eigen::VectorXd& y, int max_points) {
  const Eigen::Index n = y.size();
  if (n <= max_points) return thinned_indices(n, max_points);
  const Eigen::Index buckets = std::max(1, max_points / 2);
  std::vector<Eigen::Index> idx;
  for (Eigen::Index b = 0; b < buckets; ++b) {
    const Eigen::Index lo = b * n / buckets, hi = (b + 1) * n / buckets;
    if (hi <= lo) continue;
    Eigen::Index imin = 0, imax = 0;
    y.segment(lo, hi - lo).minCoeff(&imin);
    y.segment(lo, hi - lo).maxCoeff(&imax);
    idx.push_back(lo + std::min(imin, imax));
    if (imin != imax) idx.push_back(lo + std::max(imin, imax));
  }
  return idx;
}

std::vector<std::vector<Eigen::Index>> visible_polylines(const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                                                         int width_px, int height_px) {
  const Eigen::Index n = std::min(x.size(), y.size());
  std::vector<std::vector<Eigen::Index>> lines;
  if (n == 0) return lines;
  const int w = std::max(1, width_px), h = std::max(1, height_px);
  const double x0 = x.head(n).minCoeff(), y0 = y.head(n).minCoeff();
  const double sx = w / std::max(x.head(n).maxCoeff() - x0, 1e-300);
  const double sy = h / std::max(y.head(n).maxCoeff() - y0, 1e-300);
  std::vector<bool> forced(static_cast<std::size_t>(n), false);
  Eigen::Index k_ext = 0;
  for (const Eigen::VectorXd* v : {&x, &y}) {
    v->head(n).minCoeff(&k_ext);
    forced[static_cast<std::size_t>(k_ext)] = true;
    v->head(n).maxCoeff(&k_ext);
    forced[static_cast<std::size_t>(k_ext)] = true;
  }
  // Pixels the kept polylines pass through.
  std::vector<bool> drawn(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), false);
  auto pixel = [&](double px, double py) {
    const auto cx = static_cast<std::size_t>(std::clamp(static_cast<long>(px), 0L, static_cast<long>(w - 1)));
    const auto cy = static_cast<std::size_t>(std::clamp(static_cast<long>(py), 0L, static_cast<long>(h - 1)));
    return cy * static_cast<std::size_t>(w) + cx;
  };
  // The pixels of the step from sample k−1 to k (sampled every ½ pixel).
  std::vector<std::size_t> step;
  auto step_pixels = [&](Eigen::Index k) {
    step.clear();
    const double ax = (x[k - 1] - x0) * sx, ay = (y[k - 1] - y0) * sy;
    const double bx = (x[k] - x0) * sx, by = (y[k] - y0) * sy;
    const int parts = 1 + static_cast<int>(2.0 * std::max(std::abs(bx - ax), std::abs(by - ay)));
    for (int j = 0; j <= std::min(parts, 4 * (w + h)); ++j) {
      const double u = static_cast<double>(j) / parts;
      step.push_back(pixel(ax + u * (bx - ax), ay + u * (by - ay)));
    }
  };
  auto chord_fits = [&](Eigen::Index a, Eigen::Index b) {
    const double ax = (x[a] - x0) * sx, ay = (y[a] - y0) * sy;
    const double dx = (x[b] - x0) * sx - ax, dy = (y[b] - y0) * sy - ay;
    const double len2 = dx * dx + dy * dy;
    for (Eigen::Index j = a + 1; j < b; ++j) {
      const double px = (x[j] - x0) * sx - ax, py = (y[j] - y0) * sy - ay;
      const double u = len2 > 0 ? std::clamp((px * dx + py * dy) / len2, 0.0, 1.0) : 0.0;
      if (std::hypot(px - u * dx, py - u * dy) > 1.0) return false;
    }
    return true;
  };
  std::vector<Eigen::Index> line;
  Eigen::Index last_kept = -2;
  for (Eigen::Index k = 0; k < n; ++k) {
    if (k == 0) {
      step.assign(1, pixel((x[0] - x0) * sx, (y[0] - y0) * sy));
    } else {
      step_pixels(k);
    }
    const bool visible = forced[static_cast<std::size_t>(k)] ||
                         std::any_of(step.begin(), step.end(), [&](std::size_t c) { return !drawn[c]; });
    if (!visible) continue;  // the step retraces pixels already drawn
    for (std::size_t c : step) drawn[c] = true;
    // Samples left out since the last kept one: join straight to k when the
    // chord passes within a pixel of them (a dense curve moving on to the
    // next pixel), else break the line (a retraced cycle ends) and draw the
    // step into k whole.
    if (last_kept != k - 1 && !(last_kept >= 0 && chord_fits(last_kept, k))) {
      if (!line.empty()) lines.push_back(std::move(line));
      line.clear();
      if (k > 0) line.push_back(k - 1);
    }
    line.push_back(k);
    last_kept = k;
  }
  if (!line.empty()) lines.push_back(std::move(line));
  return lines;
}

void write_visible_curve(const std::filesystem::path& file, const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                         int width_px, int height_px) {
  DataFile d(file);
  bool first = true;
  for (const auto& line : visible_polylines(x, y, width_px, height_px)) {
    if (!first) d.blank();
    first = false;
    for (Eigen::Index k : line) d.row(x[k], y[k]);
  }
  d.close();
}

}  // namespace mrid::report_internal
