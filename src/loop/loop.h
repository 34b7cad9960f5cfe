// `mrid loop`: every controller under every excitation, with the identified
// damper as the plant and the tables in the controllers (Options in,
// Summary out), written as loop.json, one time-series CSV per run, and a
// report page; and the comparison with an earlier loop.json.
#pragma once
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "loop/controllers.h"
#include "loop/excitation.h"
#include "loop/metrics.h"
#include "loop/simulate.h"

namespace mrid {

class Damper;
struct TableSet;

struct ClosedLoopOptions {
  LoopOptions loop;  // seat, controller rate, substeps; current range (unset: the damper's fitted runs')
  bool current_range_given = false;
  // The plant's damper: the identified dynamic model (default), or the
  // forward table (TableDamper, the seed's own plant) for comparison.
  bool table_plant = false;
  std::vector<ControllerSpec> controllers = default_controllers();
  std::vector<ExcitationSpec> excitations = default_excitations();
};

struct TransmissibilityPoint {
  double frequency_hz = 0.0;
  double transmissibility = 0.0;  // first harmonic of ẍ over that of ÿ
  LoopMetrics metrics;
};

struct LoopRun {
  std::string controller, excitation;
  LoopMetrics metrics;                             // a sweep: the metrics at its last frequency
  std::vector<TransmissibilityPoint> sweep;        // a sweep's points
  LoopSeries series;                               // a sweep: its last frequency's
};

struct ClosedLoopSummary {
  std::string family;
  std::string plant;  // "model" or "tables"
  CurrentRange current;
  Seat seat;
  double controller_rate_hz = 0.0, step_s = 0.0;
  std::vector<ExcitationSpec> excitations;  // with their timing resolved
  std::vector<ControllerSpec> controllers;
  Eigen::RowVector2d lqr_gain = Eigen::RowVector2d::Zero();  // of the first clipped-optimal, if any
  std::vector<LoopRun> runs;                                  // controller-major
  const LoopRun* find(const std::string& controller, const std::string& excitation) const;
};

// Each metric of `now` against the same controller, excitation and metric
// in an earlier loop.json: change in % of the old value's magnitude
// (0 when both are 0, infinite when only the old one is).
struct MetricChange {
  std::string controller, excitation, metric;
  double old_value = 0.0, new_value = 0.0, percent = 0.0;
};
std::vector<MetricChange> compare_loop(const nlohmann::json& old_loop, const nlohmann::json& now,
                                       const std::string& old_file);

// Runs everything. The damper is the plant (reset before every run).
ClosedLoopSummary run_closed_loop(Damper& damper, const TableSet& tables, const ClosedLoopOptions& options);

// loop.json, loop_<controller>_<excitation>.csv (t_s, y_mm, x_mm, xd_mm_s, xdd_mm_s2,
// aw_m_s2, demanded_n, delivered_n, current_a) and, for sweeps,
// transmissibility_<controller>_<excitation>.csv; each file atomically.
// `provenance` goes into loop.json as it is (fit and tables used).
// `changes` (from compare_loop, may be empty) go into loop.json's "compare".
void write_loop_outputs(const std::filesystem::path& dir, const ClosedLoopSummary& s,
                        const nlohmann::json& provenance, const std::vector<MetricChange>& changes);
nlohmann::json loop_json(const ClosedLoopSummary& s, const nlohmann::json& provenance,
                         const std::vector<MetricChange>& changes = {});

// A file-name-safe form of a name ("harmonic 4 Hz" → "harmonic_4_Hz").
std::string file_stem(const std::string& name);

}  // namespace mrid
