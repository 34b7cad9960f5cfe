// mrid batch ROOT -o OUTROOT: fits, tables and reports every campaign under
// ROOT into the same relative path under OUTROOT, in parallel, skipping
// campaigns that are up to date. Exit 0, 6 when a campaign failed, 130 when
// interrupted (SIGINT/SIGTERM).
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "cli/commands.h"
#include "cli/output_folder.h"
#include "cli/stroke_flag.h"
#include "cli/table_flags.h"
#include "cli/settings_flags.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "batch/batch.h"

namespace mrid::cli {

namespace {

constexpr int kExitCampaignFailed = 6;
constexpr int kExitInterrupted = 130;

struct BatchArgs {
  std::string root, out, config;
  CampaignSettings settings;  // from flags; over the config file
  BatchOptions options;
  bool causal = false;
  bool no_report = false;
  std::string report = "changed";
  TableFlags tables;  // over the config's [tables]
  bool list = false;
  std::vector<std::string> only;
  std::optional<std::size_t> index;
};

// The handler only sets a flag (all it may safely do); workers look at it
// between campaign steps. It also restores the default action, so a second
// Ctrl-C stops mrid at once for a user who does not want to wait.
std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int sig) {
  g_stop.store(true);
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  sigaction(sig, &dfl, nullptr);
}

class StopSignals {
 public:
  StopSignals() {
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
  }
  ~StopSignals() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }

 private:
  struct sigaction old_int_ {}, old_term_ {};
};

void print_progress(const BatchProgress& p, bool terminal) {
  const CampaignOutcome& c = *p.finished;
  std::string what = to_string(c.status);
  if (c.status == BatchStatus::skipped) what += " (" + c.reason + ")";
  if (terminal) {
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(kWidth * p.done / std::max<std::size_t>(1, p.total));
    std::fprintf(stderr, "\r\033[K[%s%s] %zu/%zu  %s: %s", std::string(filled, '#').c_str(),
                 std::string(kWidth - filled, '.').c_str(), p.done, p.total, c.rel.c_str(), what.c_str());
    if (p.done == p.total) std::fputc('\n', stderr);
  } else {
    std::fprintf(stderr, "mrid batch: [%zu/%zu] %s: %s (%.2f s)\n", p.done, p.total, c.rel.c_str(),
                 what.c_str(), c.seconds);
  }
  std::fflush(stderr);
}

void run_list(const BatchArgs& a) {
  for (const BatchCampaign& c : discover_campaigns(a.root, a.out)) std::cout << c.rel << "\n";
}

BatchOptions options_from(BatchArgs& a) {
  BatchOptions o = a.options;
  o.root = a.root;
  o.out_root = a.out;
  if (a.causal) a.settings.filter.zero_phase = false;
  const CampaignSettings from_file = a.config.empty() ? CampaignSettings{} : parse_batch_config(a.config);
  o.settings = overlay_settings(from_file, a.settings);
  o.report = a.no_report ? ReportPolicy::none : parse_report_policy(a.report);
  o.tool_version = MRID_VERSION;
  const BatchTables from_config = a.config.empty() ? BatchTables{} : parse_batch_tables(a.config);
  o.tables.stroke = from_config.stroke;
  if (!a.tables.stroke.empty()) o.tables.stroke = parse_stroke(a.tables.stroke);
  o.tables.from_data = from_config.from_data || a.tables.from_data;
  o.table_axes = from_config.axes;
  o.table_axes.thesis_grid = from_config.axes.thesis_grid || a.tables.axes.thesis_grid;
  const auto overlay = [](AxisRequest& to, const AxisRequest& flags) {
    if (flags.min) to.min = flags.min;
    if (flags.max) to.max = flags.max;
    if (flags.step) to.step = flags.step;
  };
  overlay(o.table_axes.velocity_mm_s, a.tables.axes.velocity_mm_s);
  overlay(o.table_axes.current_a, a.tables.axes.current_a);
  overlay(o.table_axes.force_n, a.tables.axes.force_n);
  // What is wrong whatever the fit: refused before any campaign starts.
  for (const auto& [flag, axis] : {std::pair{"v", &o.table_axes.velocity_mm_s}, std::pair{"i", &o.table_axes.current_a},
                                   std::pair{"f", &o.table_axes.force_n}}) {
    const std::string f = flag;
    if (axis->step && !(*axis->step > 0 && std::isfinite(*axis->step)))
      throw Error("--" + f + "-step (or [tables] " + f + "_step): must be a positive number");
    if (axis->min && axis->max && !(*axis->max > *axis->min))
      throw Error("--" + f + "-max (or [tables] " + f + "_max): must exceed --" + f + "-min");
  }
  o.only = a.only;
  if (a.index) {
    const auto all = discover_campaigns(a.root, a.out);
    if (*a.index >= all.size())
      throw Error(a.root + ": --index " + std::to_string(*a.index) + " is out of range (" +
                  std::to_string(all.size()) + " campaigns, indices 0.." +
                  std::to_string(all.size() ? all.size() - 1 : 0) + "; see --list)");
    o.only.push_back(all[*a.index].rel);
  }
  return o;
}

void report_failures(const BatchResult& r) {
  for (const CampaignOutcome& c : r.campaigns)
    if (c.status == BatchStatus::failed)
      std::cerr << "mrid: batch: campaign " << c.rel << " (" << c.source.string() << ") failed: " << c.reason
                << "\n";
}

void run_batch_command(BatchArgs& a) {
  if (a.list) return run_list(a);
  if (a.out.empty()) throw Error("batch: -o/--out OUTROOT is required (only --list works without it)");
  check_output_folder(a.out);
  BatchOptions o = options_from(a);
  const bool terminal = ::isatty(STDERR_FILENO);
  o.progress = [terminal](const BatchProgress& p) { print_progress(p, terminal); };
  g_stop.store(false);
  o.stop = &g_stop;
  BatchResult result;
  {
    const StopSignals signals;
    result = run_batch(o);
  }
  if (result.campaigns.empty())
    std::cerr << "mrid: batch: warning: no campaigns (folders of <I>A<f>Hz.mat files or with a "
                 "campaign.toml) below " << a.root << "\n";
  std::cout << batch_summary_table(result);
  // A partial run (--only/--index, e.g. one Slurm array task) must not
  // replace the archive-wide batch.json; the plain merge run writes it.
  const bool whole_archive = o.only.empty();
  if (whole_archive) {
    create_output_folder(o.out_root);
    const auto file = o.out_root / "batch.json";
    const nlohmann::json j = batch_json(result, o);
    write_text_atomically(file, [&](std::ostream& out) { out << j.dump(2) << "\n"; });
    std::cout << "wrote " << file.string() << "\n";
  }
  report_failures(result);
  if (result.interrupted) {
    std::cerr << "mrid: batch interrupted; finished campaigns are intact, rerun to do the rest\n";
    throw ExitCode{kExitInterrupted};
  }
  if (result.any_failed()) throw ExitCode{kExitCampaignFailed};
}

}  // namespace

void add_batch_command(CLI::App& app) {
  auto a = std::make_shared<BatchArgs>();
  auto* cmd = app.add_subcommand(
      "batch", "Fit, table and report every campaign under ROOT into OUTROOT (skips up-to-date ones)");
  cmd->add_option("ROOT", a->root, "Archive folder searched recursively for campaigns")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("-o,--out", a->out, "Output root (mirrors ROOT's folders; not needed with --list)");
  cmd->add_option("-j,--jobs", a->options.jobs, "Campaigns fitted at once (default: all cores)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--force", a->options.force, "Refit up-to-date campaigns too");
  add_table_flags(cmd, a->tables);
  cmd->add_option("--stroke", a->tables.stroke,
                  "Tables of every campaign at this stroke FREQUENCY_HZ,AMPLITUDE_MM (default: each "
                  "campaign's own; a campaign of several strokes gets no tables without it)");
  cmd->add_option("--config", a->config,
                  "TOML file with thesis, [model], [filter], [span], [fit] and [tables] settings for every campaign "
                  "(flags win over it)")
      ->check(CLI::ExistingFile);
  add_settings_flags(*cmd, a->settings, a->causal);
  cmd->add_option("--threads", a->settings.threads,
                  "Threads per campaign fit (default: all cores with --jobs 1, else 1)");
  cmd->add_flag("--allow-unconverged", a->options.allow_unconverged,
                "Count an unconverged fit as fitted instead of failed");
  auto* report = cmd->add_option("--report", a->report,
                                 "Which campaigns get report.html: changed (fitted in this run), failed "
                                 "(only failed fits), all (up-to-date ones redrawn too), none")
                     ->check(CLI::IsMember({"changed", "failed", "all", "none"}))
                     ->capture_default_str();
  cmd->add_flag("--no-report", a->no_report, "Same as --report none")->excludes(report);
  cmd->add_option("--gnuplot", a->options.gnuplot, "gnuplot executable for the reports")
      ->capture_default_str();
  auto* only = cmd->add_option("--only", a->only,
                               "Run only this campaign (path relative to ROOT as --list prints; repeatable)");
  auto* index = cmd->add_option("--index", a->index, "Run only campaign number I of --list (0-based)");
  only->excludes(index);
  cmd->add_flag("--list", a->list, "Print the campaigns found (sorted; --index numbers them from 0)");
  cmd->callback([a] { run_batch_command(*a); });
}

}  // namespace mrid::cli
