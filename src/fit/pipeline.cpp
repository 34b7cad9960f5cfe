#include "fit/pipeline.h"

#include "fit/robust.h"
#include "fit/numeric_util.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/error.h"
#include "core/number_text.h"
#include "model/boucwen/family.h"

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

Stroke stroke_of(const ConditionedRun& run) {
  return {run.stroke_frequency_hz, run.stroke_amplitude_mm};
}

std::string stroke_text(const Stroke& s) {
  char text[64];
  std::snprintf(text, sizeof text, "%.4g Hz, %.4g mm", s.frequency_hz, s.amplitude_mm);
  return text;
}

// The same current twice at one stroke is a copy-paste slip in the manifest
// (or a rerun): which one to fit is the user's call.
void check_repeated_currents(const std::vector<ConditionedRun>& runs) {
  const auto constant_stroke = [](const ConditionedRun& r) { return r.has_stroke && r.current_series_a.size() == 0; };
  for (std::size_t i = 0; i < runs.size(); ++i)
    for (std::size_t j = i + 1; j < runs.size(); ++j) {
      if (!constant_stroke(runs[i]) || !constant_stroke(runs[j])) continue;
      if (std::abs(runs[i].current_a - runs[j].current_a) > 1e-9) continue;
      if (!same_stroke(stroke_of(runs[i]), stroke_of(runs[j]))) continue;
      char current[32];
      std::snprintf(current, sizeof current, "%g", runs[i].current_a);
      throw Error(run_name(runs[i]) + " and " + run_name(runs[j]) + " are both " + current +
                  " A at the same stroke (" +
                  stroke_text(stroke_of(runs[i])) +
                  "); a campaign may repeat a current only at different strokes");
    }
}

void relative_names(FamilyFitSummary& s, const std::filesystem::path& source) {
  for (FamilyRunFit& f : s.runs) f.file = campaign_relative_name(f.file, source);
  for (FamilyVaryingRun& f : s.varying) f.file = campaign_relative_name(f.file, source);
}

}  // namespace

bool same_stroke(const Stroke& a, const Stroke& b) {
  const auto close = [](double p, double q) {
    return std::abs(p - q) <= kSameStrokeTolerance * std::max(std::abs(p), std::abs(q));
  };
  return close(a.frequency_hz, b.frequency_hz) && close(a.amplitude_mm, b.amplitude_mm);
}

std::vector<Stroke> distinct_strokes(const std::vector<ConditionedRun>& runs) {
  std::vector<std::vector<Stroke>> groups;
  for (const ConditionedRun& run : runs) {
    if (!run.has_stroke) continue;
    const Stroke s = stroke_of(run);
    auto g = std::find_if(groups.begin(), groups.end(),
                          [&](const std::vector<Stroke>& m) { return same_stroke(m.front(), s); });
    if (g == groups.end())
      groups.push_back({s});
    else
      g->push_back(s);
  }
  std::vector<Stroke> out;
  for (const auto& g : groups) {
    std::vector<double> f, a;
    for (const Stroke& s : g) f.push_back(s.frequency_hz), a.push_back(s.amplitude_mm);
    out.push_back({median(f), median(a)});
  }
  return out;
}

CampaignSettings overlay_settings(const CampaignSettings& base, const CampaignSettings& top) {
  CampaignSettings s = base;
  s.filter.cutoff_hz = first_set(top.filter.cutoff_hz, base.filter.cutoff_hz);
  s.filter.zero_phase = first_set(top.filter.zero_phase, base.filter.zero_phase);
  s.span.first_sample = first_set(top.span.first_sample, base.span.first_sample);
  s.span.last_sample = first_set(top.span.last_sample, base.span.last_sample);
  s.span.cycles = first_set(top.span.cycles, base.span.cycles);
  s.span.skip_cycles = first_set(top.span.skip_cycles, base.span.skip_cycles);
  s.fit.free_n = first_set(top.fit.free_n, base.fit.free_n);
  s.fit.robust = first_set(top.fit.robust, base.fit.robust);
  s.fit.multistart = first_set(top.fit.multistart, base.fit.multistart);
  s.fit.max_iterations = first_set(top.fit.max_iterations, base.fit.max_iterations);
  s.fit.model = first_set(top.fit.model, base.fit.model);
  s.fit.current_lag_hz = first_set(top.fit.current_lag_hz, base.fit.current_lag_hz);
  for (const auto& [k, v] : top.fit.degrees) s.fit.degrees[k] = v;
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

namespace {

// Options only the thesis model's own fitter (fit.h) takes.
bool thesis_only_options(const CampaignSettings& s) { return s.fit.free_n.value_or(false) || s.fit.multistart; }

std::string parameter_list(const Family& f) {
  std::string out;
  for (const ParameterSpec& p : f.parameters()) out += (out.empty() ? "" : ", ") + p.name;
  return out;
}

void check_names(const Family& f, const std::vector<std::string>& names, const std::string& what,
                 const std::string& where) {
  for (const std::string& n : names)
    if (f.index_of(n) < 0)
      throw Error(where + ": " + what + " '" + n + "' is not a parameter of the " + f.name() +
                  " model (" + parameter_list(f) + ")");
}

template <class Map>
std::vector<std::string> keys(const Map& m) {
  std::vector<std::string> k;
  for (const auto& [name, v] : m) k.push_back(name);
  return k;
}

}  // namespace

const Family* settings_family(const CampaignSettings& s, const std::string& where) {
  const std::string name = s.fit.model.value_or("boucwen");
  if (name == "boucwen") return nullptr;
  if (name == "auto") {
    if (s.thesis) throw Error(where + ": the thesis mode fits the thesis model only (model boucwen), not auto");
    return &boucwen_family();  // every family is fitted; the thesis model's names are checked
  }
  const Family* f = find_family(name);
  if (!f)
    throw Error(where + ": model '" + name + "' (--model, or [model] family) is not a model family (" +
                family_names() + ", or auto)");
  if (s.thesis) throw Error(where + ": the thesis mode fits the thesis model only (model boucwen), not " + name);
  if (s.fit.free_n.value_or(false)) throw Error(where + ": a free exponent n is a boucwen option, not one of " + name);
  return f;
}

FamilyFitOptions family_fit_options(const CampaignSettings& s, const Family& f, const std::string& where) {
  check_names(f, keys(s.fit.start), "start value", where);
  check_names(f, keys(s.fit.lower), "lower bound", where);
  check_names(f, keys(s.fit.upper), "upper bound", where);
  check_names(f, keys(s.fit.degrees), "polynomial degree", where);
  FamilyFitOptions o;
  if (s.fit.max_iterations) o.max_iterations = *s.fit.max_iterations;
  o.threads = s.threads;
  o.degrees = s.fit.degrees;
  o.start = s.fit.start;
  o.lower = s.fit.lower;
  o.upper = s.fit.upper;
  o.current_lag_hz = s.fit.current_lag_hz;
  return o;
}

std::vector<ConditionedRun> condition_campaign(const Campaign& c, const ConditionOptions& o) {
  std::vector<ConditionedRun> runs;
  runs.reserve(c.runs.size());
  for (const RunTrace& r : c.runs) runs.push_back(condition_run(r, o));
  return runs;
}

namespace {

// The manifest checks its own bounds as it reads them; the command line's
// (--lower, --upper, --start, which a batch configuration's [fit] tables
// arrive with) and their mix with the manifest's are checked here, before any
// fit: Ceres would refuse them run by run.
void check_merged_bounds(const FitSettings& cli, const FitSettings& s, const std::string& where) {
  const auto value = [&](const std::map<std::string, double>& flags, const char* flag, const char* key,
                         const std::string& name, double v) {
    return general_text(v) + ", from " +
           (flags.count(name) ? std::string(flag) + " or a batch configuration"
                              : "the manifest's fit." + std::string(key) + "." + name);
  };
  for (const auto& [name, lo] : s.lower)
    if (const auto up = s.upper.find(name); up != s.upper.end() && !(lo < up->second))
      throw Error(where + ": the lower bound of " + name + " (" + value(cli.lower, "--lower", "lower", name, lo) +
                  ") must be below its upper bound (" + value(cli.upper, "--upper", "upper", name, up->second) +
                  ")");
  for (const auto& [name, start] : s.start) {
    const auto lo = s.lower.find(name);
    const auto up = s.upper.find(name);
    if ((lo != s.lower.end() && start < lo->second) || (up != s.upper.end() && start > up->second))
      throw Error(where + ": the start value of " + name + " (" + value(cli.start, "--start", "start", name, start) +
                  ") lies outside its bounds");
  }
}

}  // namespace

// Each constant-current run's fitted force becomes its Huber
// pseudo-observations (fit/robust.h), judged by the chosen family's per-run
// fit, or the thesis model's (the default, and --model auto's reference).
// Runs with a varying current have no per-run fit and keep their samples.
void make_runs_robust(std::vector<ConditionedRun>& runs, const Family* family, const FamilyFitOptions& fo,
                      const FitOptions& o) {
  for (ConditionedRun& run : runs) {
    if (has_varying_current(run)) continue;
    const RunResidual residual = [&](const ConditionedRun& r) {
      return family ? fit_family_run(*family, r, fo).residual_n : fit_run(r, o).residual_n;
    };
    // The spikes are told of as a least-squares fit would have met them.
    if (const auto w = outlier_warning(run_name(run), make_robust(run, false, residual).outliers))
      run.warnings.push_back(*w + "; --robust fitted them with a Huber loss");
  }
}

FitRecord fit_campaign_record(Campaign campaign, const CampaignSettings& cli,
                              const std::string& tool_version) {
  if (campaign.runs.empty()) throw Error(campaign.source.string() + ": the campaign has no runs");
  const CampaignSettings s = merge_settings(cli, campaign);
  check_merged_bounds(cli.fit, s.fit, campaign.source.string());
  const Family* family = settings_family(s, campaign.source.string());
  if (!family && !s.fit.degrees.empty())
    throw Error(campaign.source.string() + ": polynomial degrees (--degree, or [model.degrees]) are set "
                "per parameter for the other model families; the boucwen model's are cubic");
  const bool automatic = s.fit.model.value_or("") == "auto";
  if (automatic && !(s.fit.start.empty() && s.fit.lower.empty() && s.fit.upper.empty()))
    throw Error(campaign.source.string() + ": --model auto takes no start values or bounds: "
                "parameters differ between families (fit one family with --model NAME to set them)");
  FamilyFitOptions family_options;
  if (automatic) {
    family_options = family_fit_options(CampaignSettings{s.filter, s.span, {}, false, s.threads, s.manifest}, *family, "");
    family_options.degrees = s.fit.degrees;  // each family takes the names it has
    if (s.fit.max_iterations) family_options.max_iterations = *s.fit.max_iterations;
  } else if (family) {
    family_options = family_fit_options(s, *family, campaign.source.string());
  }
  std::vector<ConditionedRun> runs;
  for (RunTrace& trace : campaign.runs) {
    runs.push_back(condition_run(trace, condition_options(s)));
    trace.displacement_mm.resize(0);
    trace.force_n.resize(0);
  }
  // Runs with a current channel or without a stroke are fitted through the
  // family interface (the thesis model's own fitter needs constant-current
  // strokes): the boucwen family is the same model in mrid's gauge.
  const bool beyond_strokes = std::any_of(runs.begin(), runs.end(), [](const ConditionedRun& run) {
    return has_varying_current(run) || !run.has_stroke;
  });
  if (beyond_strokes && s.thesis)
    throw Error(campaign.source.string() + ": the thesis mode fits constant-current sinusoidal strokes "
                "only; this campaign has runs with a varying current or without a stroke");
  if (beyond_strokes && !family) {
    if (!s.fit.degrees.empty() || thesis_only_options(s))
      throw Error(campaign.source.string() + ": runs with a varying current or without a stroke are "
                  "fitted as the boucwen family (parameters A, r, c0, k0, alpha, f0); thesis-model "
                  "options (free n, multistart) do not apply");
    family = &boucwen_family();
    family_options = family_fit_options(s, *family, campaign.source.string());
  }
  if (s.fit.robust.value_or(false)) {
    if (s.thesis)
      throw Error(campaign.source.string() + ": --robust is not part of the thesis procedure (--thesis fits least squares)");
    make_runs_robust(runs, family && !automatic ? family : nullptr, family_options, fit_options(s));
  }
  FitRecord r;
  r.tool_version = tool_version;
  r.robust = s.fit.robust.value_or(false);
  r.campaign_name = campaign.name;
  // Absolute, so `mrid report` and `mrid tables --from-data` work from any folder.
  r.campaign_source = std::filesystem::weakly_canonical(std::filesystem::absolute(campaign.source));
  r.cutoff_hz = runs.front().cutoff_hz;
  r.zero_phase = runs.front().zero_phase;
  r.thesis = s.thesis;
  std::vector<double> f, a;
  for (const ConditionedRun& run : runs) {
    if (!run.has_stroke) continue;
    f.push_back(run.stroke_frequency_hz);
    a.push_back(run.stroke_amplitude_mm);
  }
  r.strokes = distinct_strokes(runs);
  check_repeated_currents(runs);
  if (r.strokes.size() == 1) {
    r.stroke = {campaign.stroke_frequency_hz.value_or(median(f)),
                campaign.stroke_amplitude_mm.value_or(median(a))};
    r.strokes = {r.stroke};
  } else {
    r.stroke = {0.0, 0.0};  // tables need --stroke
  }
  if (automatic) {
    std::vector<FamilyFitSummary> fits;
    r.selection = choose_model(runs, family_options, fits);
    const auto& families = model_families();
    for (std::size_t k = 0; k < families.size(); ++k) {
      // The thesis model's own fitter has its fixed degrees: with others
      // chosen, the boucwen family's fit is kept — unless thesis-model
      // options (free n, multistart) ask for that fitter.
      if (families[k]->name() != r.selection->chosen) continue;
      DegreeSearch& d = *r.selection->degrees;
      if (families[k] == &boucwen_family() && d.changed() && thesis_only_options(s))
        d.revert("free n and multistart are options of the thesis model's fitter, whose degrees are its own");
      // Runs beyond strokes are the family fitter's alone.
      if (families[k] != &boucwen_family() || d.changed() || beyond_strokes) r.family = fits[k];
    }
    if (r.family) {
      relative_names(*r.family, campaign.source);
      return r;
    }
    family = nullptr;  // the thesis model is chosen: refitted below with its own fitter
  }
  if (family) {
    r.family = fit_family_campaign(*family, runs, family_options);
    relative_names(*r.family, campaign.source);
    return r;
  }
  r.summary = fit_campaign(runs, fit_options(s));
  for (RunFit& f : r.summary.runs) f.file = campaign_relative_name(f.file, campaign.source);
  return r;
}

std::string campaign_relative_name(const std::string& file,
                                   const std::filesystem::path& campaign_source) {
  namespace fs = std::filesystem;
  // Absolute first: the parent of a bare "campaign.toml" is "", not the current folder.
  // A path the file system cannot resolve keeps its name as given (error_code: no throw).
  std::error_code ec;
  const fs::path source = fs::absolute(campaign_source, ec);
  if (ec) return file;
  const fs::path base = fs::weakly_canonical(fs::is_directory(source, ec) ? source : source.parent_path(), ec);
  if (ec) return file;
  const fs::path canonical = fs::weakly_canonical(file, ec);
  if (ec) return file;
  const fs::path rel = canonical.lexically_relative(base);
  return rel.empty() ? file : rel.string();
}

}  // namespace mrid
