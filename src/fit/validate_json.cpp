#include "fit/validate_json.h"

#include <cmath>
#include <iomanip>

#include "core/atomic_file.h"

namespace mrid {

using nlohmann::json;

namespace {

// JSON has no NaN or infinity: undefined scores are written as null.
json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// The scoring window, in samples and in seconds from the record's first sample
// (t1_s is the end of the last sample's interval, as fit.json's span).
json span_json(const Span& span, double sample_rate_hz) {
  json j = {{"first_sample", span.first}, {"count", span.count}};
  if (sample_rate_hz > 0) {
    j["t0_s"] = static_cast<double>(span.first) / sample_rate_hz;
    j["t1_s"] = static_cast<double>(span.first + span.count) / sample_rate_hz;
  }
  return j;
}

json window_json(const RunValidation& r) {
  json j = span_json(r.window, r.sample_rate_hz);
  j["source"] = to_string(r.window_source);
  return j;
}

json level_json(const LevelFit& f) {
  return {{"gain", number(f.gain)},
          {"gain_se", number(f.gain_se)},
          {"offset_n", number(f.offset_n)},
          {"offset_se_n", number(f.offset_se_n)},
          {"nrmse_shape", number(f.nrmse_shape)},
          {"samples", f.samples},
          {"drifted", level_drifted(f)}};
}

json calibration_json(const RunValidation& r) {
  const LevelCalibration& c = *r.calibration;
  json j = level_json(c.fit);
  j["seconds"] = c.seconds;
  j["window"] = span_json(c.window, r.sample_rate_hz);
  j["uncalibrated"] = {{"rmse_n", number(c.uncalibrated.rmse_n)},
                       {"nrmse", number(c.uncalibrated.nrmse)},
                       {"nrmse_offset_free", number(c.uncalibrated.nrmse_offset_free)},
                       {"r2", number(c.uncalibrated.r2)}};
  return j;
}

json run_json(const RunValidation& r) {
  json j = {{"file", r.file},
            {"current_a", r.current_a},
            {"rmse_n", number(r.scores.rmse_n)},
            {"nrmse", number(r.scores.nrmse)},
            {"nrmse_offset_free", number(r.scores.nrmse_offset_free)},
            {"r2", number(r.scores.r2)},
            {"nrmse_sd", number(r.scores.nrmse_sd)},
            {"samples", r.scores.samples},
            {"window", window_json(r)},
            {"sample_rate_hz", r.sample_rate_hz},
            {"x_offset_mm", r.x_offset_mm},
            {"reach_mm", r.reach_mm},
            {"peak_speed_mm_s", r.peak_speed_mm_s},
            {"stroke", r.has_stroke ? json{{"frequency_hz", r.stroke.frequency_hz},
                                           {"amplitude_mm", r.stroke.amplitude_mm}}
                                    : json(nullptr)},
            {"substeps", r.substeps},
            {"level", level_json(r.level)},
            {"calibration", r.calibration ? calibration_json(r) : json(nullptr)}};
  if (r.segment) j["segment"] = *r.segment;
  return j;
}

}  // namespace

json to_json(const ValidationSummary& s) {
  json runs = json::array();
  for (const RunValidation& r : s.runs) runs.push_back(run_json(r));
  return {{"tool", {{"name", "mrid"}, {"version", s.tool_version}}},
          {"fit_json", s.fit_json.string()},
          {"campaign", {{"name", s.campaign_name}, {"source", s.campaign_source.string()}}},
          {"prediction", "joint current-dependent model from each record's first sample "
                         "(the model's rest state: z = 0), along the conditioned displacement; no refit"},
          {"scored_against", s.calibrate_level_s
                                 ? "calibrated, unfiltered force over each run's window after its level "
                                   "calibration (the prediction with the calibration's gain and offset)"
                                 : "calibrated, unfiltered force over each run's window"},
          {"model", s.family_joint ? to_json(*s.family_joint) : to_json(s.joint)},
          {"model_family", s.family_joint ? s.family_joint->model.family->name() : "boucwen"},
          {"level", "least squares measured ≈ gain·predicted + offset_n over the scoring window; "
                    "Newey–West standard errors (bandwidth at least one stroke cycle); nrmse_shape = "
                    "RMS(measured − gain·predicted − offset_n) / peak |measured − offset_n|; drifted: "
                    "|gain − 1| > 0.05 + 2·gain_se"},
          {"calibrate_level_s", s.calibrate_level_s ? json(*s.calibrate_level_s) : json(nullptr)},
          {"runs", runs},
          {"worst_nrmse", number(s.worst_nrmse())},
          {"worst_nrmse_offset_free", number(s.worst_nrmse_offset_free())},
          {"worst_nrmse_shape", number(s.worst_nrmse_shape())},
          {"warnings", s.warnings},
          {"seconds", s.seconds}};
}

void write_validation_json(const std::filesystem::path& file, const ValidationSummary& summary) {
  const json j = to_json(summary);
  write_text_atomically(file, [&](std::ostream& out) { out << std::setw(2) << j << "\n"; });
}

}  // namespace mrid
