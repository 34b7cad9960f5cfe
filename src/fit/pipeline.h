// From a loaded campaign to a fit record: settings from the manifest, with
// command-line values taking precedence, then conditioning and all fit steps.
// Shared by `mrid fit` and `mrid batch`.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "fit/fit_json.h"
#include "io/campaign.h"

namespace mrid {

// Everything a user can set for a campaign fit; unset optionals fall back to
// the manifest, then to the stage defaults.
struct CampaignSettings {
  FilterSettings filter;
  SpanSettings span;
  FitSettings fit;
  bool thesis = false;
  int threads = 0;  // 0 = all cores
  ManifestOptions manifest;  // how campaign.toml is read (--lenient)
};

// `top` over `base`: set optionals and start/bound entries of `top` win;
// thesis is on if either asks for it.
CampaignSettings overlay_settings(const CampaignSettings& base, const CampaignSettings& top);

// CLI settings over manifest settings.
CampaignSettings merge_settings(const CampaignSettings& cli, const Campaign& campaign);
ConditionOptions condition_options(const CampaignSettings& s);
FitOptions fit_options(const CampaignSettings& s);

// The family the settings choose: nullptr for the thesis model (boucwen, the
// default, with its own fitter). Throws mrid::Error naming `where` for an
// unknown family or thesis-model options given to another one.
const Family* settings_family(const CampaignSettings& s, const std::string& where);
// Options of a family fit; parameter names are checked against the family.
FamilyFitOptions family_fit_options(const CampaignSettings& s, const Family& family,
                                    const std::string& where);

// Runs whose stroke frequency and amplitude agree to 5 % share a stroke:
// amplitudes vary by a few tenths of a percent with current (rig compliance),
// nominal strokes of a test programme by far more.
inline constexpr double kSameStrokeTolerance = 0.05;
bool same_stroke(const Stroke& a, const Stroke& b);

// The distinct strokes of the runs (median of each group), in order of first appearance.
std::vector<Stroke> distinct_strokes(const std::vector<ConditionedRun>& runs);

// "file" or "file (segment k)", for messages.
std::string run_name(const ConditionedRun& run);

// Conditions every run (errors name the run's file).
std::vector<ConditionedRun> condition_campaign(const Campaign& c, const ConditionOptions& o);

// A run's file relative to the campaign's folder (the folder itself, or the
// manifest's), as fit.json records it, so records do not depend on where an
// archive is mounted; unchanged when it lies elsewhere.
std::string campaign_relative_name(const std::string& file,
                                   const std::filesystem::path& campaign_source);

// Conditions and fits; the record is ready for write_fit_json. Takes the
// campaign by value and drops each raw trace once it is conditioned (pass
// std::move(campaign) to keep peak memory at one copy of the data).
FitRecord fit_campaign_record(Campaign campaign, const CampaignSettings& cli,
                              const std::string& tool_version);

}  // namespace mrid
