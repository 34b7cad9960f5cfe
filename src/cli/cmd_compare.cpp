// mrid compare fit.json truth.json: how close a fit is to a known truth.
#include <cmath>
#include <iostream>
#include <optional>
#include <string>

#include "cli/commands.h"
#include "cli/fit_json_arg.h"
#include "cli/stroke_flag.h"
#include "report/truth_compare.h"

namespace mrid::cli {

namespace {

struct CompareArgs {
  std::string fit, truth, stroke;
  double max_loop_error_percent = 0.0;
};

void fail_over(double worst_percent, double limit_percent) {
  const bool undefined = std::isnan(worst_percent);
  std::cerr << "mrid: loop error " << (undefined ? std::string("undefined (NaN)") : std::to_string(worst_percent) + " %")
            << " exceeds " << limit_percent << " %\n";
  throw ExitCode{5};
}

// A white-noise truth: parameters and η at the truth's levels, loops at --stroke.
void compare_white_noise(const CompareArgs& a, const WhiteNoiseTruth& truth) {
  const FitRecord fit = read_fit_record(a.fit);
  std::optional<Stroke> stroke;
  if (!a.stroke.empty()) stroke = parse_stroke(a.stroke);
  else if (fit.stroke.frequency_hz > 0) stroke = fit.stroke;  // a campaign with sine runs too
  if (a.max_loop_error_percent > 0 && !stroke)
    throw Error(a.truth + ": --max-loop-error on a white-noise truth needs --stroke F,X (the record has no stroke)");
  const WhiteNoiseFidelity f = [&] {
    try {
      return compare_with_white_noise_truth(fit, truth, stroke);
    } catch (const Error& e) {
      throw Error(a.fit + " against " + a.truth + ": " + e.what());
    }
  }();
  std::cout << f.Report();
  const double worst = 100 * f.worst_loop_error;
  if (a.max_loop_error_percent > 0 && !(worst <= a.max_loop_error_percent)) fail_over(worst, a.max_loop_error_percent);
}

void compare(const CompareArgs& a) {
  if (const auto white_noise = read_white_noise_truth(a.truth)) return compare_white_noise(a, *white_noise);
  if (!a.stroke.empty())
    throw Error("--stroke is for white-noise truths; the loops of " + a.truth + " are at each run's stroke");
  const Fidelity f = compare_with_truth(read_fit_record(a.fit), read_truth_json(a.truth));
  std::cout << f.Report();
  const double worst = 100 * std::max(f.worst_run_loop_error, f.worst_joint_loop_error);
  if (a.max_loop_error_percent > 0 && f.runs.empty()) {
    std::cerr << "mrid: " << a.fit << " has no runs to compare with the truth\n";
    throw ExitCode{5};
  }
  const bool undefined = std::isnan(f.worst_run_loop_error) || std::isnan(f.worst_joint_loop_error);
  if (a.max_loop_error_percent > 0 && (undefined || worst > a.max_loop_error_percent))
    fail_over(undefined ? NAN : worst, a.max_loop_error_percent);
}

}  // namespace

void add_compare_command(CLI::App& app) {
  auto a = std::make_shared<CompareArgs>();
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
  cmd->add_option("--stroke", a->stroke,
                  "White-noise truths: FREQUENCY_HZ,AMPLITUDE_MM of the steady loops compared (white noise has no stroke)");
  cmd->callback([a] { compare(*a); });
}

}  // namespace mrid::cli
