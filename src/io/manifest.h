// campaign.toml: how a rig other than the reference bench describes its runs.
// Every key is documented in README.md ("campaign.toml reference").
#pragma once
#include <array>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace mrid {

// The columns (or .mat variables) one run is read from: [columns] with the
// run's own `columns = { … }` applied on top.
struct RunColumns {
  std::string displacement = "C1V";
  std::string force = "C2V";
  std::optional<std::string> time;    // seconds
  std::optional<std::string> events;  // text: DAQ Pause / DAQ Resume … (CSV only)
  std::optional<std::string> current; // coil current (or the driver's command), per sample
};

struct ManifestRun {
  std::filesystem::path file;  // absolute (resolved against the manifest's folder)
  std::optional<double> current_a;  // required unless the run has a current channel
  std::optional<int> segment;                     // k-th acquisition of the file (0-based)
  std::optional<double> sample_rate_hz;           // the run's own; overrides the top-level one
                                                  // (neither: a CSV export's stated rate)
  std::optional<std::array<double, 2>> window_s;  // [t0, t1] s from the run's first sample
  RunColumns columns;                             // resolved: never empty
  // A [[file]] block's run: the number of currents it lists, which must be
  // the file's number of acquisitions.
  std::optional<std::size_t> file_acquisitions;
  std::string where;  // "campaign.toml:36 (run[6])": for errors found in the run's file
};

struct FilterSettings {
  std::optional<double> cutoff_hz;   // [filter] cutoff_hz
  std::optional<bool> zero_phase;    // [filter] zero_phase (false = the seed's causal filter)
};

struct SpanSettings {
  std::optional<long> first_sample;  // [span] first_sample (0-based, inclusive)
  std::optional<long> last_sample;   // [span] last_sample (0-based, inclusive)
  std::optional<int> cycles;         // [span] cycles: whole stroke cycles to keep
  std::optional<double> skip_cycles; // [span] skip_cycles: start-up transient to drop
};

struct FitSettings {
  std::map<std::string, double> start;  // [fit.start]  gamma = …, c0 = … (per-run start values)
  std::map<std::string, double> lower;  // [fit.lower]  bounds
  std::map<std::string, double> upper;  // [fit.upper]
  std::optional<bool> free_n;           // [fit] free_n
  std::optional<bool> robust;           // [fit] robust: Huber loss (fit/robust.h)
  std::optional<int> multistart;        // [fit] multistart: number of start points
  std::optional<int> max_iterations;    // [fit] max_iterations
  std::optional<std::string> model;     // [model] family: "boucwen" (default), another family, "auto"
  std::map<std::string, int> degrees;   // [model.degrees] alpha = 3, …: polynomial degree in I
  std::optional<double> current_lag_hz; // [model] current_lag_hz: the coil's lag η/2π, fixed
};

// The largest coil current mrid takes [A]. MR damper coils run at 0–3 A
// (their drivers at most ~5 A); a current beyond 10 A is a wrong unit (mA
// typed as A) or a wrong current calibration, not a damper test.
constexpr double kMaxCoilCurrentA = 10.0;

struct Manifest {
  std::filesystem::path file;                // the manifest itself
  std::optional<double> sample_rate_hz;      // or a time column
  double displacement_mm_per_volt = 1.0;     // [calibration]
  double force_n_per_volt = 1000.0;          // [calibration]
  double current_a_per_volt = 1.0;           // [calibration] the current driver's gain
  std::string displacement_column = "C1V";   // [columns] (CSV header or .mat variable)
  std::string force_column = "C2V";
  std::optional<std::string> time_column;    // [columns] time (seconds)
  std::optional<std::string> events_column;  // [columns] events (text column of DAQ events)
  std::optional<std::string> current_column; // [columns] current (per-sample coil current)
  std::optional<long> csv_header_row;        // [csv] header_row (1-based file line)
  std::optional<double> stroke_frequency_hz; // [stroke] frequency_hz (detected when absent)
  std::optional<double> stroke_amplitude_mm; // [stroke] amplitude_mm (detected when absent)
  std::optional<std::string> name;           // campaign name (default: folder name)
  std::vector<ManifestRun> runs;             // [[run]]
  FilterSettings filter;
  SpanSettings span;
  FitSettings fit;
  std::vector<std::string> warnings;         // unknown keys etc., "file: key: why"
};

struct ManifestOptions {
  // Unknown keys and sections are warnings (in Manifest::warnings) instead of
  // errors. Off by default: a misspelt key silently keeps a default.
  bool lenient = false;
};

// Parses and validates a manifest. Throws mrid::Error naming the file and the
// key (or the line for TOML syntax errors): missing run files, the same file
// (and segment) listed twice, non-positive sample rate, wrong types, unknown
// keys (with the known key it most likely misspells). Several runs may share
// a current (different strokes).
Manifest parse_manifest(const std::filesystem::path& file, const ManifestOptions& options = {});

}  // namespace mrid
