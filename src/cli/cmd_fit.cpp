// mrid fit <campaign folder | campaign.toml> -o OUT: conditions every run,
// fits the Bouc-Wen model per run, the α(I)/k0(I) polynomials and the joint
// current-dependent model, and writes OUT/fit.json (then the report).
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include "cli/commands.h"
#include "cli/fit_flags.h"
#include "cli/fit_messages.h"
#include "cli/output_folder.h"
#include "core/error.h"
#include "fit/pipeline.h"
#include "model/family/family.h"
#include "report/report.h"

namespace mrid::cli {

namespace {

struct FitArgs {
  std::string campaign;
  std::string out;
  FitFlags flags;
  CampaignSettings settings;  // flags' settings, resolved by run_fit
  bool allow_unconverged = false;
  bool no_report = false;
  bool quiet = false;
};

// Everything is computed before anything is written: a failed fit leaves
// OUT as it was.
void finish_fit(const FitArgs& a, const FitRecord& record, const Campaign* traces, const std::string& header,
                const std::string& brief) {
  for (const std::string& w : fit_warnings(record)) std::cerr << "mrid: warning: " << w << "\n";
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
  const std::vector<std::string> unconverged = unconverged_fits(record);
  if (unconverged.empty()) return;
  for (const std::string& m : unconverged) std::cerr << "mrid: " << m << "\n";
  if (!a.allow_unconverged) {
    std::cerr << "mrid: fit.json records the unconverged fit; pass --allow-unconverged to accept it\n";
    throw ExitCode{4};
  }
}

void run_fit(FitArgs& a) {
  check_output_folder(a.out);
  a.settings = fit_settings(a.flags);
  Campaign campaign = load_campaign(a.campaign, a.settings.manifest);
  // The fit consumes its traces; the report draws them, and counts the
  // campaign's runs as `mrid report` does, from the whole campaign.
  std::optional<Campaign> for_report;
  if (!a.no_report) for_report = campaign;
  const std::size_t campaign_runs = campaign.runs.size();
  select_runs(campaign, a.flags.selection);
  for (const std::string& w : campaign.warnings) std::cerr << "mrid: warning: " << w << "\n";
  const std::string name = campaign.name;
  const std::size_t run_count = campaign.runs.size();
  const FitRecord record = fit_campaign_record(std::move(campaign), a.settings, MRID_VERSION);
  const Campaign* traces = for_report ? &*for_report : nullptr;
  if (record.selection && !a.quiet) std::cout << record.selection->BriefReport();
  const std::string of = run_count < campaign_runs ? " of " + std::to_string(campaign_runs) : "";
  const std::string header = "campaign " + name + " (" + std::to_string(run_count) + of + " runs" +
                             (record.family ? "" : record.thesis ? ", thesis mode" : ", mrid method") + ")\n";
  finish_fit(a, record, traces, header, record.family ? record.family->BriefReport() : record.summary.BriefReport());
}

}  // namespace

void add_fit_command(CLI::App& app) {
  auto args = std::make_shared<FitArgs>();
  auto* cmd = app.add_subcommand("fit", "Fit a damper model (the thesis Bouc-Wen by default) to a campaign and write fit.json");
  cmd->add_option("campaign", args->campaign,
                  "Folder of bench .mat files, a folder with campaign.toml, or a campaign.toml")
      ->required();
  cmd->add_option("-o,--out", args->out, "Output folder")->required();
  add_fit_flags(*cmd, args->flags);
  cmd->add_flag("--allow-unconverged", args->allow_unconverged,
                "Exit 0 even if a fit did not converge");
  cmd->add_flag("--no-report", args->no_report, "Do not write report.html");
  cmd->add_flag("-q,--quiet", args->quiet, "No summary table");
  cmd->callback([args] { run_fit(*args); });
}

}  // namespace mrid::cli
