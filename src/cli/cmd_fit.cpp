// mrid fit <campaign folder | campaign.toml> -o OUT: conditions every run,
// fits the Bouc-Wen model per run, the α(I)/k0(I) polynomials and the joint
// current-dependent model, and writes OUT/fit.json (then the report).
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <set>

#include "cli/commands.h"
#include "cli/output_folder.h"
#include "cli/selection_flags.h"
#include "cli/settings_flags.h"
#include "core/error.h"
#include "fit/pipeline.h"
#include "model/family/family.h"
#include "report/report.h"

namespace mrid::cli {

namespace {

struct FitArgs {
  std::string campaign;
  std::string out;
  CampaignSettings settings;
  RunSelection selection;
  bool causal = false;
  bool allow_unconverged = false;
  bool no_report = false;
  bool quiet = false;
  std::vector<std::string> start, lower, upper;  // name=value
  std::vector<std::string> degrees;              // name=degree
};

std::map<std::string, double> parse_assignments(const std::vector<std::string>& items,
                                                const char* flag) {
  // The thesis model's names and every family's (the chosen family checks its own).
  std::set<std::string> known = {"gamma", "beta", "A", "c0", "k0", "alpha", "f0", "n"};
  for (const Family* f : model_families())
    for (const ParameterSpec& p : f->parameters()) known.insert(p.name);
  std::map<std::string, double> out;
  for (const std::string& item : items) {
    const auto eq = item.find('=');
    const std::string key = item.substr(0, eq);
    if (eq == std::string::npos || !known.count(key))
      throw Error(std::string(flag) + " '" + item +
                  "': expected NAME=VALUE with NAME a model parameter (gamma, beta, A, c0, k0, "
                  "alpha, f0, n of the thesis model, or another family's)");
    try {
      out[key] = std::stod(item.substr(eq + 1));
    } catch (const std::exception&) {
      throw Error(std::string(flag) + " '" + item + "': value is not a number");
    }
  }
  return out;
}

template <class Runs>
void warn_runs(const Runs& runs) {
  for (const auto& r : runs) {
    const std::string where = r.file + (r.segment ? " (segment " + std::to_string(*r.segment) + ")" : "");
    for (const std::string& w : r.warnings) std::cerr << "mrid: warning: " << w << "\n";
    for (const std::string& why : r.identifiability.problems)
      std::cerr << "mrid: warning: " << where << ": poorly identified: " << why << "\n";
  }
}

// The joint model of runs with a current channel has standard errors of its own.
void warn_joint(const FamilyJointFit& joint) {
  for (const std::string& why : joint.identifiability.problems)
    std::cerr << "mrid: warning: joint model: poorly identified: " << why << "\n";
}
void warn_joint(const JointFit&) {}

// Everything is computed before anything is written: a failed fit leaves
// OUT as it was.
template <class Runs, class Joint>
void finish_fit(const FitArgs& a, const FitRecord& record, const Campaign* traces, const Runs& runs,
                const Joint& joint, const std::string& header, const std::string& brief) {
  warn_runs(runs);
  if (record.family)  // runs with a current channel: conditioning warnings (no per-run fit)
    for (const FamilyVaryingRun& v : record.family->varying)
      for (const std::string& w : v.warnings) std::cerr << "mrid: warning: " << w << "\n";
  warn_joint(joint);
  const std::filesystem::path out(a.out);
  create_output_folder(out);
  write_fit_json(out / "fit.json", record);
  if (!a.no_report) {
    ReportOptions ro;
    ro.settings = a.settings;
    ro.tool_version = MRID_VERSION;
    ro.record = &record;
    ro.campaign_data = traces;
    write_report(out, ro);
  }
  if (!a.quiet)
    std::cout << header << brief << "wrote " << (out / "fit.json").string()
              << (a.no_report ? "" : " and report.html") << "\n";
  if (record.all_converged()) return;
  for (const auto& r : runs)
    if (!r.converged)
      std::cerr << "mrid: fit did not converge for " << r.file
                << (r.segment ? " (segment " + std::to_string(*r.segment) + ")" : "") << " ("
                << r.termination << ")\n";
  if (!joint.converged) std::cerr << "mrid: joint model did not converge (" << joint.termination << ")\n";
  if (!a.allow_unconverged) {
    std::cerr << "mrid: fit.json records the unconverged fit; pass --allow-unconverged to accept it\n";
    throw ExitCode{4};
  }
}

void run_fit(FitArgs& a) {
  check_output_folder(a.out);
  if (a.causal) a.settings.filter.zero_phase = false;
  a.settings.fit.start = parse_assignments(a.start, "--start");
  a.settings.fit.lower = parse_assignments(a.lower, "--lower");
  a.settings.fit.upper = parse_assignments(a.upper, "--upper");
  a.settings.fit.degrees = parse_degrees(a.degrees);
  Campaign campaign = load_campaign(a.campaign, a.settings.manifest);
  // The fit consumes its traces; the report draws them, and counts the
  // campaign's runs as `mrid report` does, from the whole campaign.
  std::optional<Campaign> for_report;
  if (!a.no_report) for_report = campaign;
  const std::size_t campaign_runs = campaign.runs.size();
  select_runs(campaign, a.selection);
  for (const std::string& w : campaign.warnings) std::cerr << "mrid: warning: " << w << "\n";
  const std::string name = campaign.name;
  const std::size_t run_count = campaign.runs.size();
  const FitRecord record = fit_campaign_record(std::move(campaign), a.settings, MRID_VERSION);
  const Campaign* traces = for_report ? &*for_report : nullptr;
  if (record.selection && !a.quiet) std::cout << record.selection->BriefReport();
  const std::string of = run_count < campaign_runs ? " of " + std::to_string(campaign_runs) : "";
  const std::string header = "campaign " + name + " (" + std::to_string(run_count) + of + " runs" +
                             (record.family ? "" : record.thesis ? ", thesis mode" : ", mrid method") + ")\n";
  if (record.family)
    finish_fit(a, record, traces, record.family->runs, record.family->joint, header,
               record.family->BriefReport());
  else
    finish_fit(a, record, traces, record.summary.runs, record.summary.joint, header,
               record.summary.BriefReport());
}

}  // namespace

void add_fit_command(CLI::App& app) {
  auto args = std::make_shared<FitArgs>();
  auto* cmd = app.add_subcommand("fit", "Fit a damper model (the thesis Bouc-Wen by default) to a campaign and write fit.json");
  cmd->add_option("campaign", args->campaign,
                  "Folder of bench .mat files, a folder with campaign.toml, or a campaign.toml")
      ->required();
  cmd->add_option("-o,--out", args->out, "Output folder")->required();
  add_settings_flags(*cmd, args->settings, args->causal);
  add_selection_flags(*cmd, args->selection);
  cmd->add_option("--first-sample", args->settings.span.first_sample, "First sample of the span (0-based)");
  cmd->add_option("--last-sample", args->settings.span.last_sample, "Last sample of the span (inclusive)");
  cmd->add_option("--start", args->start, "Start value NAME=VALUE (repeatable)");
  cmd->add_option("--lower", args->lower, "Lower bound NAME=VALUE (repeatable)");
  cmd->add_option("--upper", args->upper, "Upper bound NAME=VALUE (repeatable)");
  cmd->add_option("--degree", args->degrees,
                  "Polynomial degree in the current of a family parameter NAME=D (repeatable)");
  cmd->add_option("--threads", args->settings.threads, "Threads (default: all cores)");
  cmd->add_flag("--allow-unconverged", args->allow_unconverged,
                "Exit 0 even if a fit did not converge");
  cmd->add_flag("--no-report", args->no_report, "Do not write report.html");
  cmd->add_flag("-q,--quiet", args->quiet, "No summary table");
  cmd->callback([args] { run_fit(*args); });
}

}  // namespace mrid::cli
