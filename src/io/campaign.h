// A campaign: one damper's runs (a bench folder holds one per coil current, a
// manifest may hold several per current), loaded from either a bench folder of
// `<I>A<f>Hz.mat` files or a campaign.toml manifest.
#pragma once
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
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

// `path` is a folder (containing campaign.toml, or bench .mat files) or a
// manifest file. Throws mrid::Error naming the offending file.
Campaign load_campaign(const std::filesystem::path& path, const ManifestOptions& options = {});

}  // namespace mrid
