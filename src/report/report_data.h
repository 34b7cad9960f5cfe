// Internal to the report stage: the measured and fitted curves of each run,
// rebuilt from the campaign exactly as the fitter saw them.
#pragma once
#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "fit/fit_json.h"
#include "fit/pipeline.h"

namespace mrid::report_internal {

struct RunCurves {
  std::string file;          // as fit.json records it (the campaign's, when fit.json has none)
  double current_a = 0.0;
  // Over the fitted span:
  Eigen::VectorXd t_s;       // time from the record's start [s]
  Eigen::VectorXd x_mm, v_mm_s;
  Eigen::VectorXd force_filtered_n;  // the conditioned force (what the loops show as measured)
  Eigen::VectorXd force_target_n;    // the force the fit's residuals are against (raw, or
                                     // filtered in thesis mode)
  Eigen::VectorXd force_model_n;     // fitted parameters along the same path
  // The whole record (for the window plot): time, centred displacement, and
  // the fitted window [t0, t1) in seconds.
  Eigen::VectorXd record_t_s, record_x_mm;
  double window_t0_s = 0.0, window_t1_s = 0.0;
  Eigen::VectorXd residual_n() const { return force_model_n - force_target_n; }
  double rmse_n() const;
};

struct RebuiltCampaign {
  std::vector<RunCurves> runs;        // in the order of record.summary.runs (or of the family's
                                      // runs, then its varying-current runs)
  std::vector<std::string> warnings;  // e.g. reconstructed residuals differ from the fit's
  std::size_t campaign_runs = 0;      // all the campaign's runs: a fit of some (--runs) has fewer
};

// Loads the campaign (`campaign_override`, else record.campaign_source),
// conditions it as the fit did (`settings` if given — the command-line
// settings of the fit — else the manifest's with the recorded filter) and
// simulates each run's fitted parameters along the fitter's own path
// (fit_internal::make_fit_data: prelude cycles, then the span), so
// residual_n() is the fit's residual vector. Throws mrid::Error naming
// `fit_json` when the campaign or one of its runs cannot be found.
// `loaded`: the campaign as its fit read it, used instead of reading it again.
RebuiltCampaign rebuild_campaign(const FitRecord& record, const std::filesystem::path& fit_json,
                                 const std::optional<std::filesystem::path>& campaign_override,
                                 const std::optional<CampaignSettings>& settings,
                                 const Campaign* loaded = nullptr);

// Indices 0, s, 2s, … with s = ceil(n / max_points): at most max_points of n.
std::vector<Eigen::Index> thinned_indices(Eigen::Index n, int max_points);

// For noise-like traces (residuals) a stride would hide the peaks: per bucket
// of consecutive samples keeps the smallest and the largest one, in time
// order, so the envelope survives. At most max_points of n indices.
std::vector<Eigen::Index> envelope_indices(const Eigen::VectorXd& y, int max_points);

// A curve y(x) (a hysteresis loop: many cycles over the same path) reduced to
// what a width × height pixel figure shows: a sample is kept when the step to
// it passes through a pixel the kept curve has not been drawn through yet;
// the smallest and largest x and y are always kept.
// Returns runs of consecutive sample indices (polylines to draw with breaks
// between them, so no chord is drawn where samples were left out). Steady
// cycles retrace one another, so n samples of many cycles shrink to about
// one cycle's pixel length. Pixels are taken over the data's own range (the
// plot's is at least as wide), so they are never coarser than the figure's.
std::vector<std::vector<Eigen::Index>> visible_polylines(const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                                                         int width_px, int height_px);

// Writes y(x) as visible_polylines gives it (blank lines between the
// polylines: gnuplot breaks the line there), at most max_points samples
// per curve before the reduction.
void write_visible_curve(const std::filesystem::path& file, const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                         int width_px, int height_px);

}  // namespace mrid::report_internal
