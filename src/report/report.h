// The fit report: OUT/report.html, one self-contained page (inline CSS, inline
// SVG drawn by gnuplot, no external references) that a test engineer reads
// after each fit.
//
// Contents: a header (campaign name and source, mrid versions, conditioning,
// gauge, stroke, fit time), a warning banner when any fit did not converge
// (or the plotted data no longer match the fit); the per-run parameter table
// with standard errors, RMSE, NRMSE, R², iterations and convergence; the
// joint current-dependent model; α(I) and k0(I) per-run values with ±1 std.
// error bars, their cubic fits and the joint model's polynomials; per run the
// force–displacement and force–velocity loops (conditioned measured force and
// the fitted model along the measured path) and the fit's residuals over
// time; heat maps of the forward F(I, v) and inverse I(v, F) tables when OUT
// holds a tables.json written by `mrid tables`.
//
// Number formats in the page: parameter values %.5g, standard errors %.2g,
// RMSE %.3f N, NRMSE %.3f %, R² %.5f.
#pragma once
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "fit/pipeline.h"
#include "tables/tables.h"

namespace mrid {

struct ReportOptions {
  // The fit record; empty = OUT/fit.json.
  std::filesystem::path fit_json;
  // The campaign to draw the measured loops from; unset = the source fit.json
  // records (relative sources are relative to the folder `mrid fit` ran in).
  std::optional<std::filesystem::path> campaign;
  // The settings the fit was run with (CLI over manifest, as passed to
  // fit_campaign_record), so the report conditions the runs and picks the
  // spans exactly as the fit did. Unset = the manifest's settings with the
  // filter fit.json records; a span chosen on the command line is not in
  // fit.json, and the page then warns that the residuals do not match.
  std::optional<CampaignSettings> settings;
  // Version of the mrid that writes the report (the fitting version comes
  // from fit.json); empty = not shown.
  std::string tool_version;
  // gnuplot executable: a name looked up on PATH, or a path.
  std::string gnuplot = "gnuplot";
  // gnuplot is stopped and an mrid::Error thrown after this long [s].
  double gnuplot_timeout_s = 120.0;
  // Samples drawn per time trace at most (each pixel column's smallest and
  // largest); loops are reduced to the pixels they pass through.
  int max_points_per_plot = 2000;
  // Already in memory (mrid fit and mrid batch have just made or read them):
  // used instead of reading fit_json, OUT/tables.json and the campaign's
  // traces again. Not owned.
  const FitRecord* record = nullptr;
  const TableSet* tables = nullptr;
  const Campaign* campaign_data = nullptr;  // when set, `campaign` is not read
};

// Writes out_dir/report.html atomically. gnuplot runs on data files and a
// script in a scratch folder under std::filesystem::temp_directory_path(),
// which is removed whatever happens. Throws mrid::Error when fit.json is
// missing or invalid (naming it), the campaign cannot be found, gnuplot is
// not installed ("gnuplot not found: …") or fails; report.html is then not
// written (a previous one stays as it was).
void write_report(const std::filesystem::path& out_dir, const ReportOptions& options = {});

// gnuplot processes kept, while this object lives, for the reports that this
// process and the children it forks draw with the same gnuplot executable
// (mrid batch: one per job), so that a report does not start its own: ~40
// of a bench campaign's ~150 ms of report CPU. See GnuplotPool in
// report/gnuplot.h. When gnuplot cannot be started none are kept, and each
// report starts its own (and fails with its usual message). One at a time.
class ReportGnuplots {
 public:
  ReportGnuplots(int servers, const std::string& gnuplot);
  ~ReportGnuplots();
  ReportGnuplots(const ReportGnuplots&) = delete;
  ReportGnuplots& operator=(const ReportGnuplots&) = delete;
  bool active() const { return impl_ != nullptr; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mrid
