// Validation: how well a fitted joint current-dependent model predicts a
// campaign's runs without refitting (ValidateOptions in, ValidationSummary out).
//
// Each run is conditioned exactly as `mrid fit` would condition it; the model
// at the run's current is simulated from the record's first sample (z = 0
// there, no periodic-steady-state prelude: the prediction must not borrow
// anything from the measurement but the displacement path) along the whole
// filtered, centred displacement, and scored over the run's span (the steady
// cycles, or an explicit span) against the calibrated, unfiltered force.
// Each run's level (fit/level.h) is diagnosed over the same window; with a
// level calibration the gain and offset are fitted on the window's first
// seconds instead and applied to the prediction, which is scored on the rest.
#pragma once
#include <Eigen/Core>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "fit/fit_json.h"
#include "fit/level.h"
#include "fit/pipeline.h"
#include "io/run_selection.h"

namespace mrid {

// A prediction's error against a measurement, over the scoring window.
struct PredictionScores {
  double rmse_n = 0.0;             // RMS of (predicted − measured)
  double nrmse = 0.0;              // rmse / peak |measured|
  double nrmse_offset_free = 0.0;  // RMS of (error − mean error) / peak |measured|: a load
                                   // cell's zero moves between sessions
  double r2 = 0.0;                 // 1 − SSE/SST (SST about the measured mean)
  double nrmse_sd = 0.0;           // rmse / standard deviation of measured: the score of
                                   // white-noise tests (Spencer et al. 1997), whose peak is
                                   // one rare excursion; √(1 − r2)
  Eigen::Index samples = 0;
};

// Scores `predicted_n` against `measured_n` (same length, ≥ 1 sample). A
// measurement that is all zero has nrmse = +inf; a constant one r2 = −inf
// (or NaN when the prediction is exact).
PredictionScores score_prediction(const Eigen::VectorXd& measured_n,
                                  const Eigen::VectorXd& predicted_n);

// RK4 substeps for predicting `run` with `model` (exact n = 2 ignores them).
int prediction_substeps(const CurrentModel& model, const ConditionedRun& run);

// The model at run.current_a along the whole conditioned record, z = 0 at sample 0.
Eigen::VectorXd predict_force(const CurrentModel& model, const ConditionedRun& run);

// A run's level calibrated on the first seconds of its window (--calibrate-level).
struct LevelCalibration {
  double seconds = 0.0;           // as asked
  Span window;                    // where gain and offset were fitted
  LevelFit fit;                   // there, of the uncalibrated prediction
  PredictionScores uncalibrated;  // the prediction without them, over the scored rest
};

struct RunValidation {
  std::string file;            // as the run's ConditionedRun names it (see validate_campaign)
  std::optional<int> segment;  // acquisition within the file, when it holds several
  double current_a = 0.0;
  PredictionScores scores;     // over `window`, against the unfiltered force
  LevelFit level;              // measured ≈ gain·predicted + offset over `window`
  Span window;                 // the scoring window: the conditioned run's span
                               // (calibrated: the part after the calibration)
  SpanSource window_source = SpanSource::kSteady;
  double sample_rate_hz = 0.0;
  double x_offset_mm = 0.0;    // removed from the displacement before predicting
  Stroke stroke;               // as measured over the window (none: a record without a stroke)
  bool has_stroke = true;
  // The largest |x| (centred) and |ẋ| over the window (filtered): the motion
  // the prediction covers, against the fitted strokes' (`mrid validate` warns
  // beyond them).
  double reach_mm = 0.0, peak_speed_mm_s = 0.0;
  int substeps = 1;
  Eigen::VectorXd predicted_n; // whole record (calibrated: with the calibration's gain and offset)
  std::optional<LevelCalibration> calibration;
};

// One conditioned run predicted by the model and scored over its span.
RunValidation validate_run(const CurrentModel& model, const ConditionedRun& run);

// Samples over which a prediction's error repeats: one stroke cycle (0 without a stroke).
int cycle_samples(const ConditionedRun& run);

// Fits gain and offset of v's prediction on [window start, start + seconds)
// and scores the prediction with them applied on the rest of the window (which
// becomes v.window). `name` names the run in errors: a calibration that leaves
// less than one stroke cycle to score (without a stroke: less than the
// calibration's own length), that holds fewer than 3 samples, or over which
// the prediction is constant. Returns a warning when the calibration spans
// less than one stroke cycle.
std::optional<std::string> calibrate_level(RunValidation& v, const ConditionedRun& run, double seconds,
                                           const std::string& name);

// The same for any other model family (the model from the family's rest state
// at the record's first sample). A run with a current channel follows it
// through the coil's lag η (model/family/varying.h; ∞: no lag).
Eigen::VectorXd predict_force(const FamilyModel& model, const ConditionedRun& run,
                              double eta_per_s = std::numeric_limits<double>::infinity());
RunValidation validate_run(const FamilyModel& model, const ConditionedRun& run,
                           double eta_per_s = std::numeric_limits<double>::infinity());

struct ValidationSummary {
  std::string tool_version;
  std::filesystem::path fit_json;          // the record the model came from
  std::string campaign_name;
  std::filesystem::path campaign_source;   // absolute
  JointFit joint;                          // the model (and how its fit ended) …
  std::optional<FamilyJointFit> family_joint;  // … or, for another family, this one
  std::vector<ConditionedRun> conditioned; // what was predicted, in run order (for figures)
  std::vector<RunValidation> runs;         // files relative to the campaign
  std::vector<std::string> warnings;       // campaign and conditioning warnings
  std::optional<double> calibrate_level_s; // the level calibration asked for
  double seconds = 0.0;

  double worst_nrmse() const;
  double worst_nrmse_offset_free() const;
  double worst_nrmse_shape() const;
  std::string BriefReport() const;  // the table printed by `mrid validate`
};

struct ValidateOptions {
  std::filesystem::path fit_json;   // a fit.json written by `mrid fit`
  std::filesystem::path campaign;   // folder or campaign.toml to predict
  CampaignSettings settings;        // conditioning from the command line (over the manifest)
  RunSelection selection;           // --runs / --exclude: the runs to predict (empty: all)
  std::optional<double> calibrate_level_s;  // --calibrate-level [s]
  std::string tool_version;
};

// Predicts every run of an already loaded campaign with `joint.model`
// (and calibrates each run's level on its first `calibrate_level_s` seconds,
// see calibrate_level). Errors name the run's file.
ValidationSummary validate_campaign(const JointFit& joint, const Campaign& campaign,
                                    const CampaignSettings& cli,
                                    std::optional<double> calibrate_level_s = std::nullopt);
ValidationSummary validate_campaign(const FamilyJointFit& joint, const Campaign& campaign,
                                    const CampaignSettings& cli,
                                    std::optional<double> calibrate_level_s = std::nullopt);

// Reads options.fit_json, loads options.campaign, selects its runs and validates. Throws
// mrid::Error naming the fit record or the campaign when either is missing
// or invalid.
ValidationSummary validate(const ValidateOptions& options);
// The same with the record already in memory (options.fit_json only names it).
ValidationSummary validate(const FitRecord& record, const ValidateOptions& options);

}  // namespace mrid
