// mrid compare fit.json truth.json: how close a fit is to a known truth.
#include <cmath>
#include <iostream>
#include <string>

#include "cli/commands.h"
#include "cli/fit_json_arg.h"
#include "report/truth_compare.h"

namespace mrid::cli {

void add_compare_command(CLI::App& app) {
  struct Args {
    std::string fit, truth;
    double max_loop_error_percent = 0.0;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand(
      "compare", "Compare a fit.json with a truth.json (steady-state loop error per current)");
  cmd->add_option("fit", a->fit, "fit.json, or the output folder of `mrid fit`")
      ->required()
      ->transform(fit_json_path());
  cmd->add_option("truth", a->truth, "truth.json (as written by mrid synth)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--max-loop-error", a->max_loop_error_percent,
                  "Exit 5 if any loop error exceeds this many % of peak force");
  cmd->callback([a] {
    const Fidelity f = compare_with_truth(read_fit_json(a->fit), read_truth_json(a->truth));
    std::cout << f.Report();
    const double worst = 100 * std::max(f.worst_run_loop_error, f.worst_joint_loop_error);
    if (a->max_loop_error_percent > 0 && f.runs.empty()) {
      std::cerr << "mrid: " << a->fit << " has no runs to compare with the truth\n";
      throw ExitCode{5};
    }
    const bool undefined = std::isnan(f.worst_run_loop_error) || std::isnan(f.worst_joint_loop_error);
    if (a->max_loop_error_percent > 0 && (undefined || worst > a->max_loop_error_percent)) {
      std::cerr << "mrid: loop error " << (undefined ? std::string("undefined (NaN)") : std::to_string(worst) + " %")
                << " exceeds " << a->max_loop_error_percent << " %\n";
      throw ExitCode{5};
    }
  });
}

}  // namespace mrid::cli
