// The table options `mrid tables` and `mrid batch` share: the axes
// (--v-min … --f-step; unset ones follow the fit), --thesis-grid, --stroke and
// --from-data.
#pragma once
#include <CLI/CLI.hpp>
#include <string>

#include "tables/tables.h"

namespace mrid::cli {

struct TableFlags {
  TableAxesRequest axes;
  std::string stroke;  // "F,X"
  bool from_data = false;
};

inline void add_axis_flags(CLI::App* cmd, const std::string& flag, const std::string& quantity,
                           const std::string& unit, const std::string& thesis, AxisRequest& axis) {
  const std::string u = " [" + unit + "] (default: from the fit; --thesis-grid: " + thesis + ")";
  cmd->add_option("--" + flag + "-min", axis.min, "lowest " + quantity + " of the grid" + u);
  cmd->add_option("--" + flag + "-max", axis.max, "highest " + quantity + " of the grid" + u);
  cmd->add_option("--" + flag + "-step", axis.step, quantity + " step of the grid" + u);
}

inline void add_table_flags(CLI::App* cmd, TableFlags& f) {
  add_axis_flags(cmd, "v", "velocity", "mm/s", "-96, 99, 1", f.axes.velocity_mm_s);
  add_axis_flags(cmd, "i", "current", "A", "0, 1.1, 0.01", f.axes.current_a);
  add_axis_flags(cmd, "f", "force demand", "N", "-540, 480, 10", f.axes.force_n);
  cmd->add_flag("--thesis-grid", f.axes.thesis_grid,
                "axes the flags leave unset from the seed's grids (-96…99 mm/s by 1, 0…1.1 A by 0.01, "
                "-540…480 N by 10) instead of the fit's stroke, currents and forces");
  cmd->add_flag("--from-data", f.from_data,
                "forward grids from the measured, conditioned runs instead of the model");
}

}  // namespace mrid::cli
