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

// An axis as asked for (flags, a batch's [tables]): what is unset follows
// the fit, or the seed's grid (see resolve_table_axes).
struct AxisRequest {
  std::optional<double> min, max, step;
};

struct TableAxesRequest {
  AxisRequest velocity_mm_s, current_a, force_n;
  // Unset members from the seed's appendix grids (kThesis*Axis) instead of
  // the fit: the tables the thesis's controllers were written for.
  bool thesis_grid = false;
};

inline constexpr AxisRange kThesisVelocityAxis{-96.0, 99.0, 1.0};
inline constexpr AxisRange kThesisCurrentAxis{0.0, 1.1, 0.01};
inline constexpr AxisRange kThesisForceAxis{-540.0, 480.0, 10.0};

struct TableOptions {
  AxisRange velocity_mm_s = kThesisVelocityAxis;
  AxisRange current_a = kThesisCurrentAxis;
  AxisRange force_n = kThesisForceAxis;
  // Set: force_n is replaced by the axis covering the forward grids' forces
  // (forward_force_axis), built before the inverse grids that use it.
  std::optional<AxisRequest> force_from_forward;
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

// The axis over [lo, hi]: the request's members where set; else a round
// step (1, 2 or 5 × 10^k, the finest with at most `max_intervals` steps
// across [lo, hi]) and the ends rounded outward to whole steps.
AxisRange round_axis(double lo, double hi, const AxisRequest& request, int max_intervals);

// Steps at most across a fitted axis: the seed's own grids (195, 110 and
// 102 steps) come out at its steps for its ranges.
inline constexpr int kMaxVelocitySteps = 256, kMaxCurrentSteps = 128, kMaxForceSteps = 200;

// The axes `mrid tables` and `mrid batch` build by default, into `options`:
// velocity over ±`stroke`'s peak velocity, current over the fitted runs'
// currents, force over the forward grids' forces at those (force_from_forward,
// resolved by the builder); with request.thesis_grid the seed's grids. Set
// members of the request are kept as they are.
void resolve_table_axes(const FitRecord& record, const Stroke& stroke, const TableAxesRequest& request,
                        TableOptions& options);

// The force axis covering every forward cell of `t` (both branches).
AxisRange forward_force_axis(const TableSet& t, const AxisRequest& request);

// The builders' step between the forward and the inverse grids: where
// options.force_from_forward is set, t.force_n becomes forward_force_axis's.
void apply_forward_force_axis(TableSet& t, const TableOptions& options);

// Saturated inverse cells (code ≠ 0) over all cells, of one branch or both.
double saturated_fraction(const FlagGrid<std::uint8_t>& saturation);
double saturated_fraction(const TableSet& t);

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
  TableOptions options;  // force_n: the axis built (forward_force_axis when it was fitted)
  Stroke stroke;
  // How the axes were chosen: "fit" or "thesis grid" for what the flags left
  // unset, "options" for axes given in code.
  std::string axes_from = "options";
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
// force_decel.csv, current_accel.csv, current_decel.csv, mrid_tables.h and
// the controller lookups mrid_lookup.h (C99) and mrid_lookup.m (MATLAB) into
// `dir` (created if missing). Every file is first written completely into a
// staging folder inside `dir` and only then renamed into place, so an error
// leaves the previous outputs untouched.
void write_tables(const std::filesystem::path& dir, const TableSet& tables,
                  const TableProvenance& provenance);

}  // namespace mrid
