// The table builder: forward force grids F(I, v) and inverse current grids
// I(v, F) for the accelerating and decelerating branches, from the
// current-dependent Bouc-Wen model (default) or from the measured,
// conditioned runs (the seed's appendix method, for comparison), and the
// writer of every output format (Options in, TableSet out).
#pragma once
#include <filesystem>
#include <functional>
#include <optional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fit/fit.h"
#include "fit/fit_json.h"
#include "model/boucwen/boucwen.h"
#include "signal/condition.h"
#include "tables/lookup.h"

namespace mrid {

// An evenly spaced axis min, min + step, …, max. (max − min) must be a whole
// number of steps (to 1e-6 of a step).
struct AxisRange {
  double min = 0.0, max = 0.0, step = 1.0;
};

struct TableOptions {
  AxisRange velocity_mm_s{-96.0, 99.0, 1.0};  // the seed's appendix grid
  AxisRange current_a{0.0, 1.1, 0.01};
  AxisRange force_n{-540.0, 480.0, 10.0};
  // Forward grids from the measured, conditioned runs (per run: samples split
  // by sign of acceleration, force interpolated at the grid velocities and
  // averaged over cycles; then linear across the runs' currents) instead of the
  // model. The inverse grids then come from those forward grids (exact search
  // on the piecewise-linear F(I) per velocity).
  bool from_data = false;
  // Phase steps per stroke cycle for the steady-state branch states (the
  // grid's own phases are visited exactly in addition to these).
  int steps_per_cycle = 8192;
  // The stroke whose steady loop the forward grids come from (--stroke F,X);
  // unset = the campaign's, when its runs share one.
  std::optional<Stroke> stroke;
};

// options.stroke, else the record's single stroke; throws mrid::Error naming
// `fit_json` and listing the strokes when the campaign holds several.
Stroke table_stroke(const FitRecord& record, const TableOptions& options,
                    const std::string& fit_json);

// Values of an axis; throws mrid::Error naming `name` when the range is invalid.
std::vector<double> axis_values(const AxisRange& range, const std::string& name);

// A model table set with its axes and nothing else: what every model's
// builder starts from (throws mrid::Error for invalid axes or steps_per_cycle).
TableSet model_table_axes(const Stroke& stroke, const TableOptions& options);

// From the model: forward cells are F = c0·v + f0 + k0(I)·x + α(I)·z with the
// steady-loop state (x, z) at each grid velocity; inverse cells the smallest
// current in the current range that gives F*, else the one closest to it.
TableSet build_tables(const CurrentModel& model, const Stroke& stroke,
                      const TableOptions& options);

// From any other model family's current-dependent model: forward cells on the
// steady loop of the model at each grid current, simulated at the grid's own
// phases; inverse cells invert F(I) linear between the grid currents (what a
// controller interpolates), with the same saturation rules.
TableSet build_tables(const FamilyModel& model, const Stroke& stroke, const TableOptions& options);

// The steady loop of a family's model under `stroke` at phases 2πk/samples
// (k = 0 … samples − 1, the phases of steady_state_loop), as the tables
// take it: cycles from rest until two successive ones agree to 1e-9 of the
// force (`settled` says whether they did).
Eigen::VectorXd family_steady_loop(const Family& family, const std::vector<double>& theta, const Stroke& stroke,
                                   int samples_per_cycle, bool* settled = nullptr);

// From conditioned runs (options.from_data is implied).
TableSet build_tables_from_data(const std::vector<ConditionedRun>& runs,
                                const TableOptions& options);

// From a fit.json record: the model (or, with options.from_data, the campaign
// reloaded from record.campaign_source and conditioned as recorded). Adds a
// warning to the set when the current range extends beyond the fitted runs'.
TableSet build_tables(const FitRecord& record, const TableOptions& options);

// Inverse search used for every inverse cell: F(I) continuous on [lo, hi] and
// monotone between consecutive `breakpoints` (ascending, first = lo, last = hi).
struct InverseResult {
  double current_a = 0.0;
  InverseSaturation saturation = kAchieved;
};
InverseResult solve_current(const std::function<double(double)>& force_of_current,
                            const std::vector<double>& breakpoints, double force_n);

// Inverse cells from a forward grid whose F(I) is linear between the grid's
// currents (the interpolation a controller applies): exact, no search.
void fill_inverse_from_forward(const TableSet& t, const Grid& force, Grid& current,
                               FlagGrid<std::uint8_t>& saturation);

// What tables.json records about where the tables came from.
struct TableProvenance {
  std::filesystem::path fit_json;  // may be empty for tables built in code
  nlohmann::json model;            // the model's JSON (fit.json's "joint" model)
  TableOptions options;
  Stroke stroke;
};

// The model as tables.json records it (same keys as fit.json's "model").
nlohmann::json table_model_json(const CurrentModel& model);
nlohmann::json table_model_json(const FitRecord& record);

// Names of the files write_tables produces.
std::vector<std::string> table_file_names();

// write_tables writes the new files under this prefix, in the output folder,
// until all are complete (a killed run can leave them: batch removes them).
inline constexpr const char* kStagedTablePrefix = ".mrid-staged-";

// Writes DataLookup.mat, CurrentLookup.mat, tables.json, force_accel.csv,
// force_decel.csv, current_accel.csv, current_decel.csv and mrid_tables.h into
// `dir` (created if missing). Every file is first written completely into a
// staging folder inside `dir` and only then renamed into place, so an error
// leaves the previous outputs untouched.
void write_tables(const std::filesystem::path& dir, const TableSet& tables,
                  const TableProvenance& provenance);

}  // namespace mrid
