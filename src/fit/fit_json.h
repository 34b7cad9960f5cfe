// fit.json: the record `mrid fit` writes and `mrid tables` / `mrid report` read.
// Units mm, mm/s, N, A, s; polynomial coefficients in ascending powers of current.
#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "fit/family_fit.h"
#include "fit/model_choice.h"
#include "fit/fit.h"

namespace mrid {

struct FitRecord {
  std::string tool_version;
  std::string campaign_name;
  std::filesystem::path campaign_source;  // folder or manifest the runs came from
  double cutoff_hz = 0.0;                 // conditioning actually used (first run's)
  bool zero_phase = true;
  bool thesis = false;
  bool robust = false;                    // --robust: Huber pseudo-observations (fit/robust.h)
  Stroke stroke;                          // the campaign's stroke (median over runs); zero
                                          // when the runs hold several (see `strokes`)
  std::vector<Stroke> strokes;            // the distinct strokes of the runs
  FitSummary summary;                     // the thesis model (model_family "boucwen")
  // Any other family (`--model NAME`): its fits instead of `summary`'s.
  std::optional<FamilyFitSummary> family;
  // `--model auto`: every family's fit and cross-validation, and the choice.
  std::optional<ModelSelection> selection;
  std::string model_family() const { return family ? family->family->name() : "boucwen"; }
  bool all_converged() const { return family ? family->all_converged() : summary.all_converged(); }
  bool has_single_stroke() const { return strokes.size() <= 1 && stroke.frequency_hz > 0; }
};

// The motion a fit saw: its largest stroke amplitude and fastest stroke's
// peak speed (2πfX). None when any run had no stroke (white noise, a chirp:
// their range is not recorded) or the record lists none. Predictions and
// tables beyond it extrapolate the model.
struct MotionRange {
  double amplitude_mm = 0.0;
  double peak_speed_mm_s = 0.0;
  // Beyond it by more than the 10 % that filtering and a sine's measured
  // amplitude differ by.
  static constexpr double kMargin = 1.1;
  bool faster(double speed_mm_s) const { return speed_mm_s > kMargin * peak_speed_mm_s; }
  bool larger(double amplitude) const { return amplitude > kMargin * amplitude_mm; }
};
std::optional<MotionRange> fitted_motion(const FitRecord& record);

nlohmann::json to_json(const FitRecord& record);

// fit.json's "model": the joint current-dependent model and how its fit ended
// (also written into validation.json, so both spell the model the same way).
nlohmann::json to_json(const JointFit& joint);

// A family's joint model as fit.json's "model" spells it, and back (throws
// mrid::Error naming `file` for an unknown family or a missing parameter).
nlohmann::json to_json(const FamilyJointFit& joint);
FamilyJointFit family_joint_from_json(const nlohmann::json& model, const std::string& file);

// Throws mrid::Error naming `file` and the missing or mistyped key.
FitRecord fit_record_from_json(const nlohmann::json& j, const std::string& file);

void write_fit_json(const std::filesystem::path& file, const FitRecord& record);
FitRecord read_fit_json(const std::filesystem::path& file);

// A warning naming `file` and both versions when the record's tool.version
// (MAJOR.MINOR.PATCH) is newer than `this_version`: what a newer mrid added
// to fit.json is ignored here, and what it changed may be misread. None for
// the same or an older version, or a version that is not MAJOR.MINOR.PATCH.
std::optional<std::string> newer_writer_warning(const FitRecord& record, const std::string& file,
                                                const std::string& this_version);

}  // namespace mrid
