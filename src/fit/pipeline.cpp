#include "fit/pipeline.h"
#include "fit/numeric_util.h"

#include <algorithm>
#include <filesystem>

#include "core/error.h"

namespace mrid {

using fit_internal::median;

namespace {

template <typename T>
std::optional<T> first_set(const std::optional<T>& a, const std::optional<T>& b) {
  return a ? a : b;
}

std::map<std::string, double> overlay(std::map<std::string, double> base,
                                      const std::map<std::string, double>& top) {
  for (const auto& [k, v] : top) base[k] = v;
  return base;
}

}  // namespace

CampaignSettings overlay_settings(const CampaignSettings& base, const CampaignSettings& top) {
  CampaignSettings s = base;
  s.filter.cutoff_hz = first_set(top.filter.cutoff_hz, base.filter.cutoff_hz);
  s.filter.zero_phase = first_set(top.filter.zero_phase, base.filter.zero_phase);
  s.span.first_sample = first_set(top.span.first_sample, base.span.first_sample);
  s.span.last_sample = first_set(top.span.last_sample, base.span.last_sample);
  s.span.cycles = first_set(top.span.cycles, base.span.cycles);
  s.span.skip_cycles = first_set(top.span.skip_cycles, base.span.skip_cycles);
  s.fit.free_n = first_set(top.fit.free_n, base.fit.free_n);
  s.fit.multistart = first_set(top.fit.multistart, base.fit.multistart);
  s.fit.max_iterations = first_set(top.fit.max_iterations, base.fit.max_iterations);
  s.fit.start = overlay(base.fit.start, top.fit.start);
  s.fit.lower = overlay(base.fit.lower, top.fit.lower);
  s.fit.upper = overlay(base.fit.upper, top.fit.upper);
  s.thesis = base.thesis || top.thesis;
  if (top.threads) s.threads = top.threads;
  return s;
}

CampaignSettings merge_settings(const CampaignSettings& cli, const Campaign& c) {
  CampaignSettings from_manifest;
  from_manifest.filter = c.filter;
  from_manifest.span = c.span;
  from_manifest.fit = c.fit;
  return overlay_settings(from_manifest, cli);
}

ConditionOptions condition_options(const CampaignSettings& s) {
  ConditionOptions o;
  o.cutoff_hz = s.filter.cutoff_hz.value_or(0.0);
  o.zero_phase = s.filter.zero_phase.value_or(true);
  o.thesis = s.thesis;
  if (s.span.first_sample) o.span.first_sample = *s.span.first_sample;
  if (s.span.last_sample) o.span.last_sample = *s.span.last_sample;
  o.span.cycles = s.span.cycles.value_or(0);
  o.span.skip_cycles = s.span.skip_cycles.value_or(1.0);
  // Skipping a set number of cycles is the user's explicit choice of span.
  o.steady_window = !s.span.skip_cycles.has_value();
  return o;
}

FitOptions fit_options(const CampaignSettings& s) {
  FitOptions o;
  o.free_n = s.fit.free_n.value_or(false);
  if (s.fit.multistart) o.multistart = *s.fit.multistart;
  if (s.fit.max_iterations) o.max_iterations = *s.fit.max_iterations;
  o.thesis = s.thesis;
  o.threads = s.threads;
  o.start = s.fit.start;
  o.lower = s.fit.lower;
  o.upper = s.fit.upper;
  return o;
}

std::vector<ConditionedRun> condition_campaign(const Campaign& c, const ConditionOptions& o) {
  std::vector<ConditionedRun> runs;
  runs.reserve(c.runs.size());
  for (const RunTrace& r : c.runs) runs.push_back(condition_run(r, o));
  return runs;
}

FitRecord fit_campaign_record(Campaign campaign, const CampaignSettings& cli,
                              const std::string& tool_version) {
  if (campaign.runs.empty()) throw Error(campaign.source.string() + ": the campaign has no runs");
  const CampaignSettings s = merge_settings(cli, campaign);
  std::vector<ConditionedRun> runs;
  for (RunTrace& trace : campaign.runs) {
    runs.push_back(condition_run(trace, condition_options(s)));
    trace.displacement_mm.resize(0);
    trace.force_n.resize(0);
  }
  FitRecord r;
  r.tool_version = tool_version;
  r.campaign_name = campaign.name;
  // Absolute, so `mrid report` and `mrid tables --from-data` work from any folder.
  r.campaign_source = std::filesystem::weakly_canonical(std::filesystem::absolute(campaign.source));
  r.cutoff_hz = runs.front().cutoff_hz;
  r.zero_phase = runs.front().zero_phase;
  r.thesis = s.thesis;
  std::vector<double> f, a;
  for (const ConditionedRun& run : runs) {
    f.push_back(run.stroke_frequency_hz);
    a.push_back(run.stroke_amplitude_mm);
  }
  r.stroke = {campaign.stroke_frequency_hz.value_or(median(f)),
              campaign.stroke_amplitude_mm.value_or(median(a))};
  r.summary = fit_campaign(runs, fit_options(s));
  for (RunFit& f : r.summary.runs) f.file = campaign_relative_name(f.file, campaign.source);
  return r;
}

std::string campaign_relative_name(const std::string& file,
                                   const std::filesystem::path& campaign_source) {
  namespace fs = std::filesystem;
  const fs::path base = fs::weakly_canonical(
      fs::is_directory(campaign_source) ? campaign_source : campaign_source.parent_path());
  const fs::path rel = fs::weakly_canonical(file).lexically_relative(base);
  return rel.empty() ? file : rel.string();
}

}  // namespace mrid
