// A campaign: one damper's runs (a bench folder holds one per coil current, a
// manifest may hold several per current), loaded from either a bench folder of
// `<I>A<f>Hz.mat` files or a campaign.toml manifest.
#pragma once
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <Eigen/Core>
#include <vector>

#include "io/manifest.h"
#include "io/trace.h"

namespace mrid {

struct Campaign {
  std::filesystem::path source;              // the folder or the manifest
  std::string name;
  std::optional<double> stroke_frequency_hz; // from the file names or the manifest
  std::optional<double> stroke_amplitude_mm; // from the manifest
  std::vector<RunTrace> runs;                // ascending current (manifest order within one)
  FilterSettings filter;                     // manifest sections (empty for a bench folder)
  SpanSettings span;
  FitSettings fit;
  std::vector<std::string> warnings;
};

// Bench defaults for a folder of .mat files (thesis chapter 3.1).
inline constexpr double kBenchSampleRateHz = 800.0;
inline constexpr double kBenchMmPerVolt = 1.0;
inline constexpr double kBenchNewtonPerVolt = 1000.0;

struct BenchFileName {
  double current_a;
  double frequency_hz;
};

// Parses "0.1A4Hz.mat" → {0.1, 4}. std::nullopt for names that are not bench files.
std::optional<BenchFileName> parse_bench_file_name(const std::string& filename);

// MATLAB num2str-style name: 0 → "0A4Hz.mat", 0.1 → "0.1A4Hz.mat", 1 → "1A4Hz.mat".
std::string bench_file_name(double current_a, double frequency_hz);

// Rows [begin, end) (0-based data rows) of one acquisition in a file holding
// several one after another.
struct Acquisition {
  std::size_t begin = 0;
  std::size_t end = 0;
};

// Splits a file's rows at its events (one text cell a row, "" for none). An
// event containing "pause" or "stop" (any case) ends an acquisition, that row
// included; the next one starts at the next row carrying "resume" or "start"
// if there is one before the next pause/stop, else at the row after the pause
// (the first one likewise, from row 0). A pause on the last row leaves no
// empty acquisition behind. No events: one acquisition, every row.
std::vector<Acquisition> split_acquisitions(const std::vector<std::string>& events);

// One run handed over in memory (the Python module's fit_arrays), already in
// mm, N and A: what a loader makes of a recorded run.
struct ArrayRun {
  std::string name;                // stands for the run's file in errors and in fit.json
  Eigen::VectorXd time_s;          // sample times, uniform as a time column must be; or empty …
  std::optional<double> sample_rate_hz;  // … and the rate instead
  Eigen::VectorXd displacement_mm;
  Eigen::VectorXd force_n;
  double current_a = 0.0;          // the run's constant coil current
};

// A campaign of array runs, checked as loaded runs are (finite samples, as
// many displacement as force samples and at least 2, a uniform time axis
// within 1 %, a current from 0 to kMaxCoilCurrentA) and ordered as
// load_campaign orders them (ascending current, numbered as given). `name`
// names the campaign and stands for its source in errors. Throws
// mrid::Error naming the run.
Campaign array_campaign(const std::string& name, std::vector<ArrayRun> runs,
                        std::optional<double> stroke_frequency_hz = std::nullopt,
                        std::optional<double> stroke_amplitude_mm = std::nullopt);

// `path` is a folder (containing campaign.toml, or bench .mat files) or a
// manifest file. Throws mrid::Error naming the offending file.
Campaign load_campaign(const std::filesystem::path& path, const ManifestOptions& options = {});

}  // namespace mrid
