// The table options `mrid tables` and `mrid batch` share: the axes
// (--v-min … --f-step; unset ones follow the fit), --thesis-grid, --stroke and
// --from-data.
#pragma once
#include <CLI/CLI.hpp>
#include <sstream>
#include <string>

#include "cli/stroke_flag.h"
#include "fit/fit_json.h"
#include "tables/tables.h"

namespace mrid::cli {

struct TableFlags {
  TableAxesRequest axes;
  std::string stroke;  // "F,X"
  bool from_data = false;
};

inline void add_axis_flags(CLI::App* cmd, const std::string& flag, const std::string& quantity,
                           const std::string& unit, const AxisRange& thesis, AxisRequest& axis) {
  const auto help = [&](const std::string& what, double seed) {
    std::ostringstream s;
    s << what << " [" << unit << "] (default: from the fit; --thesis-grid: " << seed << ")";
    return s.str();
  };
  cmd->add_option("--" + flag + "-min", axis.min, help("lowest " + quantity + " of the grid", thesis.min));
  cmd->add_option("--" + flag + "-max", axis.max, help("highest " + quantity + " of the grid", thesis.max));
  cmd->add_option("--" + flag + "-step", axis.step, help(quantity + " step of the grid", thesis.step));
}

inline void add_table_flags(CLI::App* cmd, TableFlags& f) {
  add_axis_flags(cmd, "v", "velocity", "mm/s", kThesisVelocityAxis, f.axes.velocity_mm_s);
  add_axis_flags(cmd, "i", "current", "A", kThesisCurrentAxis, f.axes.current_a);
  add_axis_flags(cmd, "f", "force demand", "N", kThesisForceAxis, f.axes.force_n);
  cmd->add_flag("--thesis-grid", f.axes.thesis_grid,
                "axes the flags leave unset from the seed's grids (-96…99 mm/s by 1, 0…1.1 A by 0.01, "
                "-540…480 N by 10) instead of the fit's stroke, currents and forces");
  cmd->add_flag("--from-data", f.from_data,
                "forward grids from the measured, conditioned runs instead of the model");
}

// The options `mrid tables` builds a record's tables with: the flags' stroke
// (else the record's single stroke) and axes (unset ones from the fit).
// `fit_json` names the record in errors.
inline TableOptions table_options(const FitRecord& record, const TableFlags& f, const std::string& fit_json) {
  TableOptions options;
  options.from_data = f.from_data;
  if (!f.stroke.empty()) options.stroke = parse_stroke(f.stroke);
  options.stroke = table_stroke(record, options, fit_json);
  resolve_table_axes(record, *options.stroke, f.axes, options);
  return options;
}

}  // namespace mrid::cli
