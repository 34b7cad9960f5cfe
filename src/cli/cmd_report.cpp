// mrid report OUT: OUT/report.html from OUT/fit.json (and OUT/tables.json
// when `mrid tables` wrote one), plotted with gnuplot.
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "cli/commands.h"
#include "cli/fit_json_arg.h"
#include "report/report.h"

namespace mrid::cli {

void add_report_command(CLI::App& app) {
  struct Args {
    std::string out;
    std::string fit_json;
    std::string campaign;
    ReportOptions options;
    bool quiet = false;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand(
      "report", "Write OUT/report.html: loops, residuals, parameters, alpha(I)/k0(I), tables");
  cmd->add_option("OUT", a->out, "Output folder of `mrid fit` (holds fit.json)")->required();
  cmd->add_option("--fit-json", a->fit_json, "Fit record to report (default OUT/fit.json)");
  cmd->add_option("--campaign", a->campaign,
                  "Campaign folder or campaign.toml, when it is no longer where fit.json says");
  cmd->add_option("--gnuplot", a->options.gnuplot, "gnuplot executable (name on PATH or path)")
      ->capture_default_str();
  cmd->add_option("--gnuplot-timeout", a->options.gnuplot_timeout_s,
                  "Stop gnuplot after this many seconds")
      ->capture_default_str();
  cmd->add_option("--max-points", a->options.max_points_per_plot,
                  "Most samples drawn per curve and plot")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_flag("-q,--quiet", a->quiet, "Do not print the report's path");
  cmd->callback([a] {
    a->options.tool_version = MRID_VERSION;
    if (!a->fit_json.empty()) a->options.fit_json = a->fit_json;
    if (!a->campaign.empty()) a->options.campaign = a->campaign;
    // Read here for the version warning; a missing one is write_report's to name.
    const std::filesystem::path fit_json =
        a->options.fit_json.empty() ? std::filesystem::path(a->out) / "fit.json" : a->options.fit_json;
    std::optional<FitRecord> record;
    if (std::filesystem::exists(fit_json)) a->options.record = &record.emplace(read_fit_record(fit_json.string()));
    write_report(a->out, a->options);
    if (!a->quiet) {
      const std::filesystem::path page = std::filesystem::path(a->out) / "report.html";
      std::cout << "wrote " << page.string() << " (" << std::filesystem::file_size(page) / 1024
                << " KiB)\n";
    }
  });
}

}  // namespace mrid::cli
