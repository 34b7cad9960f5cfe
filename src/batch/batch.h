// Batch re-fit of a whole archive (`mrid batch`): every campaign under a root
// folder is fitted, tabled and reported into the same relative path under an
// output root, in parallel, skipping campaigns whose inputs, settings and mrid
// version are unchanged since their last successful fit.
//
// Per campaign output folder OUTROOT/<rel>/: fit.json, the table files,
// report.html (see ReportPolicy) and, written last and only after all of
// those, .mrid-batch.json (the "stamp": what the outputs were made from). A
// campaign without a stamp matching its current inputs is refitted; so an
// interrupted or failed campaign is simply redone next time. Whether it has
// a report is not part of being up to date.
#pragma once
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "fit/pipeline.h"
#include "tables/tables.h"

namespace mrid {

// One campaign found under the root.
struct BatchCampaign {
  std::string rel;                 // folder relative to the root ("." = the root itself)
  std::filesystem::path source;    // the folder, or its campaign.toml
  bool manifest = false;
};

// Every campaign under `root`, sorted by rel: a folder holding campaign.toml
// (one campaign, whatever else it holds), else a folder holding bench
// `<I>A<f>Hz.mat` files. Subfolders of campaigns are searched too; hidden
// folders, symlinked folders and `skip` (the output root, when it lies under
// the root) are not. Throws mrid::Error when `root` is not a folder.
std::vector<BatchCampaign> discover_campaigns(const std::filesystem::path& root,
                                              const std::filesystem::path& skip = {});

// A batch configuration file: `thesis = true|false` and the [filter], [span],
// [fit] (with [fit.start], [fit.lower], [fit.upper]) sections of campaign.toml,
// applied to every campaign (over each manifest's own settings). Unknown keys
// and wrong types throw mrid::Error naming the file and the key.
CampaignSettings parse_batch_config(const std::filesystem::path& file);

// A batch configuration file's [tables] section: the table options of
// `mrid tables` as keys v_min, v_max, v_step, i_min, i_max, i_step, f_min,
// f_max, f_step (numbers), thesis_grid, from_data (booleans) and stroke
// ([FREQUENCY_HZ, AMPLITUDE_MM]). Wrong keys or types throw mrid::Error
// naming the file, line and key.
struct BatchTables {
  TableAxesRequest axes;
  std::optional<Stroke> stroke;
  bool from_data = false;
};
BatchTables parse_batch_tables(const std::filesystem::path& file);

// The settings as JSON (deterministic; part of the up-to-date key). threads
// is left out: it does not change the result.
nlohmann::json settings_json(const CampaignSettings& s);

// FNV-1a 64 of every input file of the campaign (names relative to the
// campaign folder, then bytes), in name order. Throws mrid::Error naming a
// file that cannot be read.
std::uint64_t hash_campaign_inputs(const BatchCampaign& campaign);

// Name of the stamp file in each campaign's output folder.
inline constexpr const char* kBatchStampName = ".mrid-batch.json";

enum class BatchStatus { fitted, skipped, failed, interrupted };
std::string to_string(BatchStatus s);

struct CampaignOutcome {
  std::string rel;
  std::filesystem::path source, output;
  BatchStatus status = BatchStatus::interrupted;
  std::string reason;        // why it failed / was skipped / was interrupted
  int runs = 0;
  double worst_nrmse = 0.0;  // largest per-run NRMSE (fraction of peak force)
  double seconds = 0.0;      // time spent on it in this batch
  double fit_seconds = 0.0;  // fit + tables + report time of the run that made its outputs
  bool converged = false;
  bool report_drawn = false;   // report.html drawn in this batch
  bool has_report = false;     // OUT/<rel>/report.html shows this campaign's current fit
  bool tables = false;         // its tables were made (none for several strokes without --stroke)
};

struct BatchProgress {
  std::size_t done = 0, total = 0;
  const CampaignOutcome* finished = nullptr;  // the campaign just finished
};

// Which campaigns get a (re)drawn report.html. A report is the slow part of
// a campaign (gnuplot), and an archive re-fit mostly wants the fit and tables.
//   changed  every campaign fitted in this run (new, changed or failed
//            inputs); up-to-date campaigns keep the report they have.
//   failed   only campaigns whose fit failed (unconverged), to look at why;
//            fitted ones get none.
//   all      every campaign, up-to-date ones redrawn from their fit.json.
//   none     no reports.
// A refitted campaign that gets no report loses its old one (it would show
// the old fit). `mrid report OUT/<campaign>` draws any report later.
enum class ReportPolicy { changed, failed, all, none };
std::string to_string(ReportPolicy p);
// "changed", "failed", "all" or "none"; throws mrid::Error otherwise.
ReportPolicy parse_report_policy(const std::string& text);

struct BatchOptions {
  std::filesystem::path root, out_root;
  CampaignSettings settings;     // command line over config file; threads per campaign
  TableOptions tables;            // stroke, from_data; the axes come from table_axes
  TableAxesRequest table_axes;    // resolved per campaign from its fit (resolve_table_axes)
  ReportPolicy report = ReportPolicy::changed;
  bool allow_unconverged = false;  // an unconverged fit counts as fitted, not failed
  bool force = false;              // refit even up-to-date campaigns
  int jobs = 0;                    // campaigns at once; 0 = all cores
  std::vector<std::string> only;   // rels to run; empty = all
  std::string tool_version;
  std::string gnuplot = "gnuplot";
  // Set (e.g. by a signal handler) to stop: campaigns not yet started are
  // marked interrupted; a running one is abandoned at its next step.
  const std::atomic<bool>* stop = nullptr;
  // Called (serialised) after each campaign.
  std::function<void(const BatchProgress&)> progress;
};

struct BatchResult {
  std::vector<CampaignOutcome> campaigns;  // in discovery order
  double seconds = 0.0;
  int jobs = 1;
  bool interrupted = false;
  bool any_failed() const;
};

// Runs the batch. Per-campaign failures are recorded, never thrown; throws
// mrid::Error only when the root cannot be searched or an --only rel is not
// a campaign.
BatchResult run_batch(const BatchOptions& options);

// Fits one campaign into `out_dir` (or skips it when up to date).
CampaignOutcome process_campaign(const BatchCampaign& campaign, const BatchOptions& options);

nlohmann::json batch_json(const BatchResult& result, const BatchOptions& options);
// The fixed-width summary printed at the end of a batch.
std::string batch_summary_table(const BatchResult& result);

}  // namespace mrid
