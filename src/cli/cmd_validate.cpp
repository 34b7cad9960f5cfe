// mrid validate FIT.json CAMPAIGN -o DIR: predicts every run of CAMPAIGN with
// the joint current-dependent model of FIT.json (no refit), scores the
// predictions over each run's window and writes DIR/validation.json and
// DIR/validation.html (and, with --traces, each run's prediction as a CSV in
// DIR/traces/).
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "cli/commands.h"
#include "cli/fit_json_arg.h"
#include "cli/output_folder.h"
#include "cli/validate_flags.h"
#include "core/atomic_file.h"
#include "fit/validate_json.h"
#include "report/validation_page.h"
#include "report/validation_traces.h"

namespace mrid::cli {

namespace {

struct ValidateArgs {
  std::string fit_json;
  std::string campaign;
  std::string out;
  ValidateFlags flags;
  ValidationPageOptions page;
  bool quiet = false;
  bool traces = false;
};

void run_validate(ValidateArgs& a) {
  check_output_folder(a.out);
  if (a.traces) check_traces_folder(std::filesystem::path(a.out) / "traces");
  ValidateOptions vo;
  vo.fit_json = a.fit_json;
  vo.campaign = a.campaign;
  vo.settings = validate_settings(a.flags);
  vo.selection = a.flags.selection;
  vo.calibrate_level_s = a.flags.calibrate_level_s;
  vo.tool_version = MRID_VERSION;
  const ValidationSummary summary = validate(vo);
  for (const std::string& w : summary.warnings) std::cerr << "mrid: warning: " << w << "\n";
  // The page (gnuplot) is drawn before anything is written: a failure leaves
  // DIR as it was.
  const std::string html = render_validation_page(summary, a.page);
  const std::filesystem::path out(a.out);
  create_output_folder(out);
  write_validation_json(out / "validation.json", summary);
  write_text_atomically(out / "validation.html", [&html](std::ostream& o) { o << html; });
  const std::size_t traces = a.traces ? write_validation_traces(summary, out / "traces").size() : 0;
  if (!a.traces) remove_traces(out / "traces");
  if (!a.quiet) {
    std::cout << "campaign " << summary.campaign_name << " predicted by the joint model of "
              << a.fit_json << "\n"
              << summary.BriefReport() << "wrote " << (out / "validation.json").string()
              << " and validation.html";
    if (a.traces) std::cout << ", and " << traces << " traces in " << (out / "traces").string();
    std::cout << "\n";
  }
}

}  // namespace

void add_validate_command(CLI::App& app) {
  auto a = std::make_shared<ValidateArgs>();
  auto* cmd = app.add_subcommand(
      "validate", "Predict a campaign with a fit's joint model (no refit) and score it");
  cmd->add_option("fit_json", a->fit_json, "fit.json written by `mrid fit`, or its output folder")
      ->required()
      ->transform(fit_json_path());
  cmd->add_option("campaign", a->campaign,
                  "Campaign to predict: folder of bench .mat files, folder with campaign.toml, "
                  "or a campaign.toml")
      ->required();
  cmd->add_option("-o,--out", a->out, "Output folder (validation.json, validation.html)")
      ->required();
  add_validate_flags(*cmd, a->flags);
  cmd->add_option("--gnuplot", a->page.gnuplot, "gnuplot executable (name on PATH or path)")
      ->capture_default_str();
  cmd->add_option("--gnuplot-timeout", a->page.gnuplot_timeout_s,
                  "Stop gnuplot after this many seconds")
      ->capture_default_str();
  cmd->add_option("--max-points", a->page.max_points_per_plot,
                  "Most samples drawn per curve and plot")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--traces", a->traces,
                "Also write each run's measured and predicted force as a CSV (DIR/traces/NN_<file>.csv)");
  cmd->add_flag("-q,--quiet", a->quiet, "No score table");
  cmd->callback([a] { run_validate(*a); });
}

}  // namespace mrid::cli
