#include "fit/validate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "core/error.h"
#include "core/number_text.h"
#include "core/statistics.h"
#include "fit/brief_table.h"

namespace mrid {

namespace fs = std::filesystem;

PredictionScores score_prediction(const Eigen::VectorXd& measured_n,
                                  const Eigen::VectorXd& predicted_n) {
  if (measured_n.size() != predicted_n.size() || measured_n.size() == 0)
    throw Error("score_prediction: needs measured and predicted forces of the same, non-zero "
                "length (got " + std::to_string(measured_n.size()) + " and " +
                std::to_string(predicted_n.size()) + ")");
  const auto n = static_cast<double>(measured_n.size());
  const Eigen::ArrayXd e = (predicted_n - measured_n).array();
  const double sse = e.square().sum();
  const double sst = (measured_n.array() - measured_n.mean()).square().sum();
  const double peak = measured_n.cwiseAbs().maxCoeff();
  PredictionScores s;
  s.samples = measured_n.size();
  s.rmse_n = std::sqrt(sse / n);
  // Division by a zero peak or SST gives ±inf (or NaN for 0/0): an honest
  // "not defined" that the JSON writer turns into null.
  s.nrmse = s.rmse_n / peak;
  s.nrmse_offset_free = std::sqrt((e - e.mean()).square().sum() / n) / peak;
  s.r2 = 1.0 - sse / sst;
  s.nrmse_sd = std::sqrt(sse / sst);
  return s;
}

int prediction_substeps(const CurrentModel& model, const ConditionedRun& run) {
  const Eigen::Index n = run.x_mm.size();
  const double dx_max =
      n > 1 ? (run.x_mm.tail(n - 1) - run.x_mm.head(n - 1)).cwiseAbs().maxCoeff() : 0.0;
  return std::max(1, rk4_substeps(model.shape, dx_max));
}

Eigen::VectorXd predict_force(const CurrentModel& model, const ConditionedRun& run) {
  return simulate_force(model.at(run.current_a), run.x_mm, run.v_mm_s, 0.0,
                        prediction_substeps(model, run));
}

Eigen::VectorXd predict_force(const FamilyModel& model, const ConditionedRun& run, double eta_per_s) {
  SamplePath path{run.x_mm.data(), run.v_mm_s.data(), run.x_mm.size(), 0, 1.0 / run.sample_rate_hz};
  if (run.current_series_a.size() == 0) return simulate_force(*model.family, model.at(run.current_a), path);
  path.current_a = run.current_series_a.data();
  Eigen::VectorXd f(path.outputs());
  model.family->simulate_model(model, eta_per_s, path, f.data(), nullptr);
  return f;
}

int cycle_samples(const ConditionedRun& run) {
  if (!run.has_stroke || !(run.stroke_frequency_hz > 0) || !(run.sample_rate_hz > 0)) return 0;
  return static_cast<int>(std::lround(run.sample_rate_hz / run.stroke_frequency_hz));
}

namespace {

void measure_motion(RunValidation& v, const ConditionedRun& run) {
  const Eigen::Index first = v.window.first, count = v.window.count;
  v.reach_mm = run.x_mm.segment(first, count).cwiseAbs().maxCoeff();
  v.peak_speed_mm_s = run.v_mm_s.segment(first, count).cwiseAbs().maxCoeff();
}

RunValidation score_run(const ConditionedRun& run, Eigen::VectorXd predicted, int substeps) {
  RunValidation v;
  v.file = run.file;
  v.segment = run.segment;
  v.current_a = run.current_a;
  v.window = run.span;
  v.window_source = run.span_source;
  v.sample_rate_hz = run.sample_rate_hz;
  v.x_offset_mm = run.x_offset_mm;
  v.stroke = {run.stroke_frequency_hz, run.stroke_amplitude_mm};
  v.has_stroke = run.has_stroke;
  v.substeps = substeps;
  v.predicted_n = std::move(predicted);
  const Eigen::Index first = run.span.first, count = run.span.count;
  v.scores = score_prediction(run.force_raw_n.segment(first, count),
                              v.predicted_n.segment(first, count));
  v.level = fit_level(run.force_raw_n.segment(first, count), v.predicted_n.segment(first, count),
                      cycle_samples(run));
  measure_motion(v, run);
  return v;
}

}  // namespace

std::optional<std::string> calibrate_level(RunValidation& v, const ConditionedRun& run, double seconds,
                                           const std::string& name) {
  if (v.calibration) throw Error(name + ": the level is calibrated already");
  if (!(seconds > 0) || !std::isfinite(seconds))
    throw Error("--calibrate-level " + general_text(seconds, 6) + ": needs a positive, finite number of seconds");
  const double fs = run.sample_rate_hz;
  const Eigen::Index first = v.window.first, count = v.window.count;
  const double wanted = std::round(seconds * fs);
  const Eigen::Index k = wanted < static_cast<double>(count) ? static_cast<Eigen::Index>(wanted) : count;
  const auto window_text = [&] {
    return general_text(static_cast<double>(count) / fs, 4) + " s window (" + std::to_string(count) + " samples at " +
           general_text(fs, 6) + " Hz)";
  };
  if (k < 3)
    throw Error(name + ": --calibrate-level " + general_text(seconds, 6) + " s holds " + std::to_string(k) +
                " samples at " + general_text(fs, 6) + " Hz; a gain and an offset need at least 3");
  const Eigen::Index rest = count - k;
  const int cycle = cycle_samples(run);
  // A score over less than one cycle weighs the loop's parts unequally; a
  // record without a stroke has no cycle, and its score must at least cover
  // as much as the calibration did.
  const Eigen::Index needed = cycle > 0 ? cycle : k;
  if (rest < std::max<Eigen::Index>(needed, 1))
    throw Error(name + ": --calibrate-level " + general_text(seconds, 6) + " s leaves " +
                general_text(static_cast<double>(rest) / fs, 4) + " s of its " + window_text() +
                " to score, less than " +
                (cycle > 0 ? "one stroke cycle (" + general_text(cycle / fs, 4) + " s)"
                           : "the calibration itself (the record has no stroke)"));
  const Eigen::VectorXd& measured = run.force_raw_n;
  LevelCalibration c;
  c.seconds = seconds;
  c.window = {first, k, 0};
  c.fit = fit_level(measured.segment(first, k), v.predicted_n.segment(first, k), cycle);
  if (!c.fit.defined())
    throw Error(name + ": the prediction is constant over the first " + general_text(seconds, 6) +
                " s of the window; --calibrate-level has no gain to fit there");
  const Span scored{first + k, rest, 0};
  c.uncalibrated = score_prediction(measured.segment(scored.first, rest), v.predicted_n.segment(scored.first, rest));
  v.predicted_n = (c.fit.gain * v.predicted_n.array() + c.fit.offset_n).matrix();
  v.window = scored;
  v.scores = score_prediction(measured.segment(scored.first, rest), v.predicted_n.segment(scored.first, rest));
  v.level = fit_level(measured.segment(scored.first, rest), v.predicted_n.segment(scored.first, rest), cycle);
  measure_motion(v, run);
  v.calibration = c;
  if (cycle > 0 && k < cycle)
    return name + ": --calibrate-level " + general_text(seconds, 6) + " s is less than one stroke cycle (" +
           general_text(cycle / fs, 4) + " s): the gain and offset weigh the loop's parts unequally";
  return std::nullopt;
}

RunValidation validate_run(const CurrentModel& model, const ConditionedRun& run) {
  return score_run(run, predict_force(model, run), prediction_substeps(model, run));
}

RunValidation validate_run(const FamilyModel& model, const ConditionedRun& run, double eta_per_s) {
  return score_run(run, predict_force(model, run, eta_per_s), 1);
}

namespace {

double worst(const std::vector<RunValidation>& runs, double PredictionScores::*score) {
  double w = 0.0;
  for (const RunValidation& r : runs) {
    const double s = r.scores.*score;
    if (std::isnan(s)) return s;  // an undefined score is worse than any number
    w = std::max(w, s);
  }
  return w;
}

}  // namespace

double ValidationSummary::worst_nrmse() const { return worst(runs, &PredictionScores::nrmse); }

double ValidationSummary::worst_nrmse_offset_free() const {
  return worst(runs, &PredictionScores::nrmse_offset_free);
}

double ValidationSummary::worst_nrmse_shape() const {
  double w = 0.0;
  for (const RunValidation& r : runs) {
    if (std::isnan(r.level.nrmse_shape)) return r.level.nrmse_shape;
    w = std::max(w, r.level.nrmse_shape);
  }
  return w;
}

std::string ValidationSummary::BriefReport() const {
  std::ostringstream o;
  char line[512];
  const int width = brief_name_width(runs, 20);
  // Calibrated, the level columns are the calibration's (the session's
  // level) and "uncal%" is the prediction without it over the same samples.
  const bool calibrated = calibrate_level_s.has_value();
  std::snprintf(line, sizeof line, "%-*s %7s %9s %8s %8s %8s%s %8s %7s %9s %7s %9s %8s\n", width, "file", "I [A]",
                "rmse N", "nrmse%", "offfree%", "shape%", calibrated ? "  uncal%" : "", "gain", "se", "offset N",
                "se N", "R2", "rms/sd%");
  o << line;
  for (const RunValidation& r : runs) {
    const std::string name = brief_run_name(r.file, r.segment);
    const LevelFit& f = r.calibration ? r.calibration->fit : r.level;
    char uncal[16] = "";
    if (calibrated) std::snprintf(uncal, sizeof uncal, " %7.3f", r.calibration ? 100 * r.calibration->uncalibrated.nrmse : NAN);
    std::snprintf(line, sizeof line, "%-*s %7.3f %9.3f %8.3f %8.3f %8.3f%s %8.4f %7.4f %9.2f %7.2f %9.5f %8.3f\n", width,
                  name.c_str(), r.current_a, r.scores.rmse_n, 100 * r.scores.nrmse, 100 * r.scores.nrmse_offset_free,
                  100 * r.level.nrmse_shape, uncal, f.gain, f.gain_se, f.offset_n, f.offset_se_n, r.scores.r2,
                  100 * r.scores.nrmse_sd);
    o << line;
  }
  std::snprintf(line, sizeof line, "worst nrmse %.3f %%, offset-free %.3f %%, shape %.3f %% (%zu runs, %.1f ms)\n",
                100 * worst_nrmse(), 100 * worst_nrmse_offset_free(), 100 * worst_nrmse_shape(), runs.size(),
                1e3 * seconds);
  o << line;
  if (calibrated) {
    std::snprintf(line, sizeof line,
                  "level calibrated: gain and offset fitted on the first %s s of each window, scores on the rest\n",
                  general_text(*calibrate_level_s, 6).c_str());
    o << line;
  }
  return o.str();
}

namespace {

std::string run_label(const RunValidation& v) {
  return v.file + (v.segment ? " (segment " + std::to_string(*v.segment) + ")" : "");
}

// A record stronger or weaker than the fitted damper as a whole: with a
// calibration, as its first seconds say; otherwise over the scoring window.
std::optional<std::string> level_warning(const RunValidation& v) {
  const LevelFit& f = v.calibration ? v.calibration->fit : v.level;
  if (!level_drifted(f)) return std::nullopt;
  char text[400];
  const double plain = v.calibration ? v.calibration->uncalibrated.nrmse : v.scores.nrmse;
  const double shape = v.calibration ? v.scores.nrmse : f.nrmse_shape;
  std::snprintf(text, sizeof text,
                "the record is %.1f %% %s than the fitted damper (gain %.4f ± %.4f, offset %+.1f ± %.1f N%s; "
                "nrmse %.2f %% %s, %.2f %% plain)",
                100 * std::abs(f.gain - 1), f.gain > 1 ? "stronger" : "weaker", f.gain, f.gain_se, f.offset_n,
                f.offset_se_n, v.calibration ? ", calibrated on the window's first seconds" : "",
                100 * shape, v.calibration ? "calibrated" : "after them (shape)", 100 * plain);
  return run_label(v) + " (" + general_text(v.current_a, 4) + " A): " + text +
         ": a difference in level, apart from the model's error in shape; between sessions the likely causes are "
         "the fluid's temperature, particles settled in the fluid, the current driver's calibration (the coil "
         "current is not the stated one) and the load cell's gain (its zero moves the offset); a prediction "
         "beyond the fitted motion or currents can miss the level too";
}

template <class Predict>
ValidationSummary validate_with(const Predict& predict, const Campaign& campaign,
                                const CampaignSettings& cli, std::optional<double> calibrate_level_s,
                                ValidationSummary s) {
  if (campaign.runs.empty()) throw Error(campaign.source.string() + ": the campaign has no runs");
  const auto start = std::chrono::steady_clock::now();
  s.campaign_name = campaign.name;
  s.campaign_source = fs::weakly_canonical(fs::absolute(campaign.source));
  s.warnings = campaign.warnings;
  // Exactly `mrid fit`'s conditioning, so the windows are the fit's spans.
  s.conditioned = condition_campaign(campaign, condition_options(merge_settings(cli, campaign)));
  for (const ConditionedRun& run : s.conditioned) {
    s.warnings.insert(s.warnings.end(), run.warnings.begin(), run.warnings.end());
    s.runs.push_back(predict(run));
    RunValidation& v = s.runs.back();
    v.file = campaign_relative_name(run.file, campaign.source);
    if (calibrate_level_s)
      if (auto w = calibrate_level(v, run, *calibrate_level_s, run_label(v))) s.warnings.push_back(std::move(*w));
    if (auto w = level_warning(v)) s.warnings.push_back(std::move(*w));
  }
  s.calibrate_level_s = calibrate_level_s;
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return s;
}

}  // namespace

ValidationSummary validate_campaign(const JointFit& joint, const Campaign& campaign,
                                    const CampaignSettings& cli, std::optional<double> calibrate_level_s) {
  ValidationSummary s;
  s.joint = joint;
  return validate_with([&](const ConditionedRun& run) { return validate_run(joint.model, run); }, campaign,
                       cli, calibrate_level_s, std::move(s));
}

ValidationSummary validate_campaign(const FamilyJointFit& joint, const Campaign& campaign,
                                    const CampaignSettings& cli, std::optional<double> calibrate_level_s) {
  ValidationSummary s;
  s.family_joint = joint;
  std::optional<std::string> no_lag;
  ValidationSummary out = validate_with(
      [&](const ConditionedRun& run) {
        if (run.current_series_a.size() && !std::isfinite(joint.eta_per_s) && !no_lag)
          no_lag = run.file + ": the model was fitted to constant currents and has no current lag; "
                   "the current channel is applied without one";
        return validate_run(joint.model, run, joint.eta_per_s);
      },
      campaign, cli, calibrate_level_s, std::move(s));
  if (no_lag) out.warnings.push_back(*no_lag);
  return out;
}

namespace {

// A run outside the currents the model was fitted to is predicted by
// extrapolating its current polynomials: say so, as `mrid tables` does. The
// fitted range: the constant runs' currents and the varying runs' (as fitted);
// a validated channel by its 1st and 99th percentiles (spikes do not count),
// with the tolerance that makes a channel one constant current (20 mA or 5 %).
struct CurrentRange {
  double lo = INFINITY, hi = -INFINITY;
  void add(double a, double b) { lo = std::min(lo, a), hi = std::max(hi, b); }
};

CurrentRange fitted_currents(const FitRecord& record) {
  CurrentRange r;
  if (!record.family) {
    for (const auto& run : record.summary.runs) r.add(run.current_a, run.current_a);
    return r;
  }
  for (const auto& run : record.family->runs) r.add(run.current_a, run.current_a);
  for (const auto& run : record.family->varying) r.add(run.current_min_a, run.current_max_a);
  return r;
}

CurrentRange validated_currents(const ConditionedRun& run) {
  CurrentRange r;
  if (!run.current_series_a.size()) {
    r.add(run.current_a, run.current_a);
    return r;
  }
  const auto [low, high] = percentile_range_1_99({run.current_series_a.begin(), run.current_series_a.end()});
  r.add(low, high);
  return r;
}

void warn_beyond_fitted_currents(const FitRecord& record, ValidationSummary& s) {
  const CurrentRange fitted = fitted_currents(record);
  if (!(fitted.lo <= fitted.hi)) return;
  const double tol = std::max(0.02, 0.05 * fitted.hi);
  for (const ConditionedRun& run : s.conditioned) {
    const CurrentRange v = validated_currents(run);
    if (v.lo >= fitted.lo - tol && v.hi <= fitted.hi + tol) continue;
    char text[160];
    std::snprintf(text, sizeof text, "current %.4g … %.4g A lies beyond the fitted runs' currents (%.4g … %.4g A)",
                  v.lo, v.hi, fitted.lo, fitted.hi);
    s.warnings.push_back(campaign_relative_name(run.file, s.campaign_source) + ": " + text +
                         ": the prediction extrapolates the model's current dependence");
  }
}

// A prediction beyond the fitted motion extrapolates the model in velocity
// (fixtures/real: boucwen-tanh fitted to strokes of up to 53 mm/s, as
// measured, predicted the 123 mm/s stroke 21 % off) or in displacement
// (fitted on the 1.6 mm stroke, it predicted the 25 mm one up to 166 % off).
// The fitted motion: fitted_motion (fit.json's strokes; a fit with any run
// without a stroke is not checked). A validated run: its largest |x| and |ẋ| over the
// scoring window, beyond the fitted ones by more than MotionRange's margin.
void warn_beyond_fitted_motion(const FitRecord& record, ValidationSummary& s) {
  const std::optional<MotionRange> fitted = fitted_motion(record);
  if (!fitted) return;
  const double reach = fitted->amplitude_mm, speed = fitted->peak_speed_mm_s;
  for (std::size_t i = 0; i < s.runs.size(); ++i) {
    const RunValidation& v = s.runs[i];
    std::string beyond;
    char text[200];
    if (fitted->faster(v.peak_speed_mm_s)) {
      std::snprintf(text, sizeof text, "speed %.4g mm/s, %.2g× the fastest fitted stroke's %.4g mm/s", v.peak_speed_mm_s,
                    v.peak_speed_mm_s / speed, speed);
      beyond = text;
    }
    if (fitted->larger(v.reach_mm)) {
      std::snprintf(text, sizeof text, "displacement ±%.4g mm, %.2g× the largest fitted stroke's %.4g mm", v.reach_mm,
                    v.reach_mm / reach, reach);
      beyond += (beyond.empty() ? "" : "; ") + std::string(text);
    }
    if (beyond.empty()) continue;
    s.warnings.push_back(campaign_relative_name(s.conditioned[i].file, s.campaign_source) + " (" +
                         general_text(v.current_a, 4) + " A): " + beyond +
                         ": the prediction extrapolates the model beyond the motion it was fitted to");
  }
}

}  // namespace

ValidationSummary validate(const ValidateOptions& options) {
  if (!fs::exists(options.fit_json))
    throw Error(options.fit_json.string() + ": no fit record here (run `mrid fit` first)");
  return validate(read_fit_json(options.fit_json), options);
}

ValidationSummary validate(const FitRecord& record, const ValidateOptions& options) {
  if (!fs::exists(options.campaign))
    throw Error(options.campaign.string() + ": the campaign to validate on does not exist");
  Campaign campaign = load_campaign(options.campaign, options.settings.manifest);
  select_runs(campaign, options.selection);
  ValidationSummary s =
      record.family ? validate_campaign(record.family->joint, campaign, options.settings, options.calibrate_level_s)
                    : validate_campaign(record.summary.joint, campaign, options.settings, options.calibrate_level_s);
  warn_beyond_fitted_currents(record, s);
  warn_beyond_fitted_motion(record, s);
  if (auto w = newer_writer_warning(record, options.fit_json.string(), options.tool_version))
    s.warnings.insert(s.warnings.begin(), std::move(*w));
  s.tool_version = options.tool_version;
  s.fit_json = options.fit_json;
  return s;
}

}  // namespace mrid
