// The validation page: DIR/validation.html, one self-contained page (inline
// CSS and gnuplot SVG, as report.html) showing how well a fit's joint model
// predicts a campaign (fit/validate.h).
//
// Contents: a header (fit record, campaign, the model), the per-run scores
// (RMSE %.3f N, NRMSE and offset-free NRMSE %.3f %, R² %.5f), and per run the
// measured (unfiltered) and predicted force over the whole record with the
// scoring window shaded, and the force–displacement and force–velocity loops
// over the window (the unfiltered measured force, as scored, and the prediction).
#pragma once
#include <filesystem>
#include <string>

#include "fit/validate.h"

namespace mrid {

struct ValidationPageOptions {
  std::string gnuplot = "gnuplot";  // a name looked up on PATH, or a path
  double gnuplot_timeout_s = 120.0; // gnuplot is stopped and an mrid::Error thrown after this
  int max_points_per_plot = 2000;   // longer curves are thinned (time traces keep each
                                    // bucket's min and max, loops a stride)
};

// The page's HTML. gnuplot runs once, in a scratch folder under
// std::filesystem::temp_directory_path() that is removed whatever happens.
// Throws mrid::Error when gnuplot is missing or fails.
std::string render_validation_page(const ValidationSummary& summary,
                                   const ValidationPageOptions& options = {});

// render_validation_page, written atomically to `file`.
void write_validation_page(const std::filesystem::path& file, const ValidationSummary& summary,
                           const ValidationPageOptions& options = {});

}  // namespace mrid
