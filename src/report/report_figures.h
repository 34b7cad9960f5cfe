// Internal to the report stage: every figure of the page, drawn by one
// gnuplot run over data files in a scratch folder.
#pragma once
#include <map>
#include <optional>
#include <string>

#include "report/gnuplot.h"
#include "report/report_data.h"
#include "tables/lookup.h"

namespace mrid::report_internal {

// Figure names (keys of the map draw_figures returns).
std::string run_figure(std::size_t run_index, const char* kind);  // kind: "fx", "fv", "res", "window"
inline constexpr const char* kAlphaFigure = "alpha";
inline constexpr const char* kK0Figure = "k0";
inline constexpr const char* kTableFigures[] = {"fwd_accel", "fwd_decel", "inv_accel",
                                                "inv_decel"};

class Script;

// A run's force–displacement and force–velocity loops (figures run<i>_fx and
// run<i>_fv): the measured force and a model's, over the same samples, each
// drawn at the figure's resolution (write_visible_curve).
struct LoopCurves {
  const Eigen::VectorXd& x_mm;
  const Eigen::VectorXd& v_mm_s;
  const Eigen::VectorXd& measured_n;
  const Eigen::VectorXd& model_n;
  std::string measured_title, model_title, model_name;  // model_name: data file suffix
};
void loop_figures(Script& sc, std::size_t run_index, const LoopCurves& c, int width_px, int height_px);

struct FigureOptions {
  GnuplotOptions gnuplot;
  int max_points_per_plot = 2000;
};

// Writes the data files and the script into `scratch`, runs gnuplot and
// returns each figure's inline-ready SVG by name.
std::map<std::string, std::string> draw_figures(const FitRecord& record,
                                                const RebuiltCampaign& campaign,
                                                const std::optional<TableSet>& tables,
                                                const std::filesystem::path& scratch,
                                                const FigureOptions& options);

}  // namespace mrid::report_internal
