#include "io/campaign.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <map>
#include <regex>
#include <string_view>

#include "core/error.h"
#include "core/format.h"
#include "core/number_text.h"
#include "core/statistics.h"
#include "io/csv.h"
#include "io/mat.h"

namespace mrid {
namespace {

namespace fs = std::filesystem;

// Values in this file's messages carry 10 significant digits.
std::string number_text(double value) { return general_text(value, 10); }

// MATLAB's num2str for the bench's values: at most 4 decimals, no trailing
// zeros, so 0.30000000000000004 → "0.3" and 1.0 → "1".
std::string num2str(double value) {
  std::string text = fmt::format("{:.4f}", value);
  text.erase(text.find_last_not_of('0') + 1);
  if (text.back() == '.') text.pop_back();
  if (text == "-0") text = "0";
  return text;
}

bool has_extension(const fs::path& file, const std::string& wanted) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == wanted;
}

// The first bad sample is named so the user can find it in MATLAB (index + 1)
// or in the CSV (its line).
void check_finite(const Eigen::VectorXd& values, const fs::path& file, const std::string& label) {
  for (Eigen::Index i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i]))
      throw Error(file.string() + ": " + label + ": sample " + std::to_string(i) +
                  " (0-based) is " + number_text(values[i]) + "; traces must be finite");
}

// "file" or "file (segment k)": the acquisition an error is about.
std::string run_label(const fs::path& file, std::optional<int> segment) {
  return file.string() + (segment ? " (segment " + std::to_string(*segment) + ")" : "");
}

void check_channels(const RunTrace& run, const std::string& displacement_label,
                    const std::string& force_label) {
  const auto n_d = run.displacement_mm.size();
  const auto n_f = run.force_n.size();
  const std::string where = run_label(run.file, run.segment);
  if (n_d != n_f)
    throw Error(where + ": " + displacement_label + " has " + std::to_string(n_d) +
                " samples but " + force_label + " has " + std::to_string(n_f));
  if (n_d < 2)
    throw Error(where + ": " + displacement_label + " has " + std::to_string(n_d) +
                " samples; at least 2 are needed");
}

// The resolution the time column was printed at: the largest 10^-d (d ≤ 15)
// that every value (of the first 4096) is a multiple of. An export that
// prints a 3 kHz record's time to 0.1 ms steps by 0.3 or 0.4 ms.
double printed_resolution(const Eigen::VectorXd& t) {
  const Eigen::Index n = std::min<Eigen::Index>(t.size(), 4096);
  for (int d = 0; d <= 15; ++d) {
    const double scale = std::pow(10.0, d);
    bool multiple = true;
    for (Eigen::Index k = 0; k < n && multiple; ++k) {
      const double units = t[k] * scale;
      multiple = std::abs(units - std::round(units)) <= 1e-6;  // parsing's rounding, far below a unit
    }
    if (multiple) return 1.0 / scale;
  }
  return 0.0;
}

// Sample rate from a time channel [s]. Every step must be within 1 % of the
// median step, give or take one unit of the column's printed resolution: the
// model integrates on a uniform grid, and a rig that drops or duplicates
// samples would silently distort the fit. The median (not the mean) is the
// reference so that the one odd step is the one reported. `where(i)` names
// sample i.
template <typename Where>
double sample_rate_from_time(const Eigen::VectorXd& t, const std::string& file, Where where) {
  if (t.size() < 2)
    throw Error(file + ": time channel has " + std::to_string(t.size()) +
                " samples; at least 2 are needed");
  std::vector<double> steps(static_cast<size_t>(t.size() - 1));
  for (size_t i = 0; i < steps.size(); ++i) steps[i] = t[i + 1] - t[i];
  std::vector<double> sorted = steps;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median_step = sorted[sorted.size() / 2];
  if (!(median_step > 0))
    throw Error(file + ": time channel does not increase (first " + number_text(t[0]) +
                " s, last " + number_text(t[t.size() - 1]) + " s)");
  const double resolution = printed_resolution(t);
  // A resolution as coarse as the step cannot tell a dropped sample from rounding.
  const double rounding = resolution < 0.5 * median_step ? resolution : 0.0;
  for (size_t i = 0; i < steps.size(); ++i) {
    if (std::abs(steps[i] - median_step) > 0.01 * median_step + 1.001 * rounding)
      throw Error(where(static_cast<Eigen::Index>(i + 1)) + ": time step " + number_text(steps[i]) +
                  " s (from the previous sample) differs from the typical step " +
                  number_text(median_step) + " s by more than 1 %" +
                  (rounding > 0 ? " and the time column's printed resolution " + number_text(rounding) + " s"
                                : std::string()) +
                  "; traces must be uniformly sampled (a time column with jitter from a uniformly "
                  "sampling DAQ: leave it out of [columns] and set sample_rate_hz)");
  }
  // All steps agree to 1 %, so the mean step is the best estimate of the period.
  const double mean_step = (t[t.size() - 1] - t[0]) / static_cast<double>(t.size() - 1);
  return 1.0 / mean_step;
}

// The run's sample rate as the manifest sets it: its own, else the top-level one.
std::optional<double> manifest_rate(const Manifest& m, const ManifestRun& entry) {
  return entry.sample_rate_hz ? entry.sample_rate_hz : m.sample_rate_hz;
}

// Both a manifest sample rate and a time channel: they must agree (1 %, the
// same tolerance as the uniformity check) or one of them is wrong.
double reconcile_sample_rate(const Manifest& m, const ManifestRun& entry, double from_time,
                             const std::string& run_name) {
  const auto rate = manifest_rate(m, entry);
  if (rate && std::abs(*rate - from_time) > 0.01 * *rate)
    throw Error(run_name + ": time column '" + *entry.columns.time + "' gives " +
                number_text(from_time) + " Hz but " + m.file.string() + " sets sample_rate_hz = " +
                number_text(*rate));
  return from_time;
}

// CSV exports are read once per file and column set, however many of the
// file's acquisitions the manifest lists.
using CsvCache = std::map<std::string, CsvTable>;

CsvReadOptions csv_options(const Manifest& m, const ManifestRun& entry) {
  CsvReadOptions options;
  options.numeric = {entry.columns.displacement, entry.columns.force};
  if (entry.columns.time) options.numeric.push_back(*entry.columns.time);
  if (entry.columns.current) options.numeric.push_back(*entry.columns.current);
  // Events are read only to split a file: a campaign's single-acquisition
  // CSVs need not have the column [columns] events names for its DAQ exports.
  if (entry.segment) options.text.push_back(*entry.columns.events);
  options.header_row = m.csv_header_row;
  return options;
}

const CsvTable& cached_csv(CsvCache& cache, const ManifestRun& entry, const CsvReadOptions& options) {
  std::string key = entry.file.string();
  for (const auto* names : {&options.numeric, &options.text})
    for (const auto& name : *names) key += std::string(1, '\0') + name;
  auto it = cache.find(key);
  if (it == cache.end()) {
    try {
      it = cache.emplace(key, read_csv(entry.file, options)).first;
    } catch (const Error& e) {
      // The file's error names the file and line; the run that read it (and
      // whose columns or [csv] settings may be the wrong ones) is named too.
      throw Error(std::string(e.what()) + "; read for " + entry.where);
    }
  }
  return it->second;
}

// The rows of the run's acquisition: all of them, or segment k.
Acquisition csv_rows(const CsvTable& table, const ManifestRun& entry) {
  const Eigen::Index n = table.columns.empty() ? 0 : table.columns[0].size();
  if (!entry.segment) return {0, static_cast<size_t>(n)};
  const auto& events = table.text_column(*entry.columns.events, entry.file);
  const auto acquisitions = split_acquisitions(events);
  const auto k = static_cast<size_t>(*entry.segment);
  if (entry.file_acquisitions && *entry.file_acquisitions != acquisitions.size())
    throw Error(entry.file.string() + ": holds " + std::to_string(acquisitions.size()) +
                " acquisitions (split at the pause/stop events of column '" + *entry.columns.events +
                "') but " + entry.where + " lists " + std::to_string(*entry.file_acquisitions) +
                " currents; list one current per acquisition");
  if (k >= acquisitions.size())
    throw Error(entry.file.string() + ": segment " + std::to_string(k) + " does not exist: " +
                (acquisitions.empty()
                     ? std::string("the file holds no acquisitions (no data rows)")
                     : "the file holds " + std::to_string(acquisitions.size()) +
                           " acquisitions (segments 0 to " + std::to_string(acquisitions.size() - 1) +
                           "), split at the pause/stop events of column '" +
                           *entry.columns.events + "'"));
  return acquisitions[k];
}

Eigen::VectorXd rows_of(const Eigen::VectorXd& column, const Acquisition& rows) {
  return column.segment(static_cast<Eigen::Index>(rows.begin),
                        static_cast<Eigen::Index>(rows.end - rows.begin));
}

// The run's coil current: the manifest's current_a, or its current channel
// (× the driver's gain). A channel that stays within 20 mA or 5 % (between
// its 1st and 99th percentiles: spikes do not count) is one constant current,
// its mean rounded to 1 mA so that runs at one driver setting share a
// current. A channel that varies (a white-noise test switching the current)
// is kept per sample in `series` (the run's current_a is then its mean, for
// labels), and the fit follows it.
double run_current(const Manifest& m, const ManifestRun& entry, const Eigen::VectorXd* volts,
                   const Acquisition& rows, const std::string& kind, const std::string& name,
                   std::vector<std::string>& warnings, Eigen::VectorXd& series) {
  if (!volts) return *entry.current_a;
  const std::string label = kind + *entry.columns.current + "'";
  const Eigen::VectorXd amps = rows_of(*volts, rows) * m.current_a_per_volt;
  if (amps.size() == 0) throw Error(name + ": " + label + " (current) has no samples");
  const auto [low, high] = percentile_range_1_99({amps.begin(), amps.end()});
  // The 1st and 99th percentiles, so that a spike does not count.
  if (const double peak = std::max(std::abs(low), std::abs(high)); peak > kMaxCoilCurrentA)
    throw Error(name + ": " + label + " (current) reads " + number_text(std::abs(low) > std::abs(high) ? low : high) +
                " A with calibration.current_a_per_volt = " + number_text(m.current_a_per_volt) + " (" +
                m.file.string() + "); an MR damper coil takes 0 to 3 A, mrid at most " +
                number_text(kMaxCoilCurrentA) + " A: check calibration.current_a_per_volt (A per volt of the channel)");
  const double mean = amps.mean();
  // A driver's command is clean; a measured coil current carries ~10 mA of
  // noise and ripple: 20 mA or 5 % of the current is "constant".
  const double tolerance = std::max(0.02, 0.05 * std::abs(mean));
  if (mean < -tolerance || low < -std::max(0.02, 0.05 * std::abs(high)))
    throw Error(name + ": " + label + " (current) reads " + number_text(high - low > tolerance ? low : mean) +
                " A; a coil current is >= 0 (check [calibration] current_a_per_volt)");
  if (high - low > tolerance) {
    if (entry.current_a)
      throw Error(name + ": current_a = " + number_text(*entry.current_a) + " A is set but " + label +
                  " (current) varies from " + number_text(low) + " to " + number_text(high) +
                  " A within the record (1st to 99th percentile); remove current_a to fit the "
                  "varying current, or drop the current column to fit one constant current");
    series = amps.cwiseMax(0.0);
    return std::round(series.mean() * 1000.0) / 1000.0;
  }
  const double channel = std::max(0.0, std::round(mean * 1000.0) / 1000.0);
  if (!entry.current_a) return channel;
  if (std::abs(channel - *entry.current_a) > tolerance)
    warnings.push_back(name + ": current_a = " + number_text(*entry.current_a) + " A but " + label +
                       " reads " + number_text(channel) + " A; using current_a");
  return *entry.current_a;
}

RunTrace load_csv_run(const Manifest& m, const ManifestRun& entry, CsvCache& cache,
                      std::vector<std::string>& warnings) {
  const CsvReadOptions options = csv_options(m, entry);
  const CsvTable& table = cached_csv(cache, entry, options);
  const Acquisition rows = csv_rows(table, entry);
  RunTrace run;
  run.file = entry.file;
  run.segment = entry.segment;
  run.window_s = entry.window_s;
  run.displacement_mm = rows_of(table.columns[0], rows) * m.displacement_mm_per_volt;
  run.force_n = rows_of(table.columns[1], rows) * m.force_n_per_volt;
  const std::string name = run_label(entry.file, entry.segment);
  const std::size_t current_column = entry.columns.time ? 3 : 2;
  run.current_a = run_current(m, entry, entry.columns.current ? &table.columns[current_column] : nullptr,
                              rows, "column '", name, warnings, run.current_series_a);
  if (entry.columns.time) {
    const auto where = [&](Eigen::Index row) {
      return entry.file.string() + ":" +
             std::to_string(table.row_lines[rows.begin + static_cast<size_t>(row)]);
    };
    run.sample_rate_hz = reconcile_sample_rate(
        m, entry, sample_rate_from_time(rows_of(table.columns[2], rows), name, where), name);
  } else if (const auto rate = manifest_rate(m, entry)) {
    run.sample_rate_hz = *rate;
  } else if (table.stated_sample_rate_hz) {
    run.sample_rate_hz = *table.stated_sample_rate_hz;  // nothing to check it against
  } else {
    throw Error(entry.file.string() + ": no sample rate: the file's header states none ('Sampling Rate: …') and " +
                m.file.string() + " sets neither sample_rate_hz nor [columns] time for " + entry.where);
  }
  // A rate the file's own preamble states and the run's disagree: every
  // frequency, velocity and stroke would be off by their ratio.
  if (table.stated_sample_rate_hz &&
      std::abs(*table.stated_sample_rate_hz - run.sample_rate_hz) > 0.01 * *table.stated_sample_rate_hz)
    throw Error(entry.file.string() + ":" + std::to_string(table.stated_sample_rate_line) + ": the file states " +
                number_text(*table.stated_sample_rate_hz) + " Hz ('" + table.stated_sample_rate_text + "') but " +
                (entry.columns.time ? "its time column gives " + number_text(run.sample_rate_hz) + " Hz"
                                    : m.file.string() + " sets sample_rate_hz = " + number_text(run.sample_rate_hz) +
                                          (entry.sample_rate_hz ? " for this run" : "")) +
                ": one of them is wrong");
  // read_csv has already rejected non-finite cells, naming their line.
  check_channels(run, "column '" + entry.columns.displacement + "'",
                 "column '" + entry.columns.force + "'");
  return run;
}

// `volts` holds the file's displacement and force channels, as read.
RunTrace mat_run(const fs::path& file, double current_a, const std::vector<Eigen::VectorXd>& volts,
                 const std::string& displacement_var, const std::string& force_var,
                 double mm_per_volt, double n_per_volt) {
  RunTrace run;
  run.file = file;
  run.current_a = current_a;
  check_finite(volts[0], file, "variable '" + displacement_var + "'");
  check_finite(volts[1], file, "variable '" + force_var + "'");
  run.displacement_mm = volts[0] * mm_per_volt;
  run.force_n = volts[1] * n_per_volt;
  check_channels(run, "variable '" + displacement_var + "'", "variable '" + force_var + "'");
  return run;
}

MatVectorRequest manifest_mat_request(const ManifestRun& entry) {
  MatVectorRequest request{entry.file, {entry.columns.displacement, entry.columns.force}};
  if (entry.columns.time) request.names.push_back(*entry.columns.time);
  if (entry.columns.current) request.names.push_back(*entry.columns.current);
  return request;
}

// `volts` as asked for by manifest_mat_request.
RunTrace manifest_mat_run(const Manifest& m, const ManifestRun& entry,
                          const std::vector<Eigen::VectorXd>& volts, std::vector<std::string>& warnings) {
  const RunColumns& c = entry.columns;
  RunTrace run = mat_run(entry.file, 0.0, volts, c.displacement, c.force,
                         m.displacement_mm_per_volt, m.force_n_per_volt);
  run.window_s = entry.window_s;
  const Eigen::VectorXd* current = c.current ? &volts[c.time ? 3 : 2] : nullptr;
  if (current) check_finite(*current, entry.file, "variable '" + *c.current + "'");
  if (current && current->size() != run.displacement_mm.size())
    throw Error(entry.file.string() + ": variable '" + *c.current + "' has " +
                std::to_string(current->size()) + " samples but '" + c.displacement + "' has " +
                std::to_string(run.displacement_mm.size()));
  run.current_a = run_current(m, entry, current, {0, static_cast<size_t>(run.displacement_mm.size())},
                              "variable '", entry.file.string(), warnings, run.current_series_a);
  if (c.time) {
    const Eigen::VectorXd& time = volts[2];
    check_finite(time, entry.file, "variable '" + *c.time + "'");
    const auto where = [&](Eigen::Index i) {
      return entry.file.string() + ": variable '" + *c.time + "' sample " + std::to_string(i) +
             " (0-based)";
    };
    run.sample_rate_hz = reconcile_sample_rate(
        m, entry, sample_rate_from_time(time, entry.file.string(), where), entry.file.string());
    if (time.size() != run.displacement_mm.size())
      throw Error(entry.file.string() + ": variable '" + *c.time + "' has " +
                  std::to_string(time.size()) + " samples but '" + c.displacement + "' has " +
                  std::to_string(run.displacement_mm.size()));
  } else {
    run.sample_rate_hz = *manifest_rate(m, entry);
  }
  return run;
}

std::string folder_name(const fs::path& folder) {
  return fs::weakly_canonical(fs::absolute(folder)).filename().string();
}

Campaign load_manifest_campaign(const fs::path& manifest_file, const ManifestOptions& options) {
  const Manifest m = parse_manifest(manifest_file, options);
  Campaign campaign;
  campaign.source = manifest_file;
  campaign.name = m.name ? *m.name : folder_name(fs::absolute(manifest_file).parent_path());
  campaign.stroke_frequency_hz = m.stroke_frequency_hz;
  campaign.stroke_amplitude_mm = m.stroke_amplitude_mm;
  campaign.filter = m.filter;
  campaign.span = m.span;
  campaign.fit = m.fit;
  campaign.warnings = m.warnings;
  for (const auto& entry : m.runs) {
    if (!has_extension(entry.file, ".mat") && !has_extension(entry.file, ".csv") &&
        !has_extension(entry.file, ".txt"))
      throw Error(entry.file.string() + ": unsupported run file type '" +
                  entry.file.extension().string() + "' (expected .csv or .mat), listed in " +
                  manifest_file.string());
    // .mat files hold one acquisition per variable; there is no events column to split.
    if (entry.segment && has_extension(entry.file, ".mat"))
      throw Error(entry.file.string() + ": segment " + std::to_string(*entry.segment) +
                  " asked for in " + manifest_file.string() +
                  ", but only CSV/text exports can be split into acquisitions");
  }
  std::vector<MatVectorRequest> mat_requests;
  for (const auto& entry : m.runs)
    if (has_extension(entry.file, ".mat")) mat_requests.push_back(manifest_mat_request(entry));
  const auto mat_volts = read_mat_vectors(mat_requests);
  size_t next_mat = 0;
  CsvCache csv_tables;
  for (const auto& entry : m.runs) {
    if (has_extension(entry.file, ".mat"))
      campaign.runs.push_back(manifest_mat_run(m, entry, mat_volts[next_mat++], campaign.warnings));
    else
      campaign.runs.push_back(load_csv_run(m, entry, csv_tables, campaign.warnings));
  }
  return campaign;
}

struct BenchFile {
  fs::path path;
  BenchFileName name;
};

std::vector<BenchFile> find_bench_files(const fs::path& folder, std::vector<std::string>& warnings) {
  std::vector<BenchFile> files;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (!entry.is_regular_file() || !has_extension(entry.path(), ".mat")) continue;
    if (auto parsed = parse_bench_file_name(entry.path().filename().string()))
      files.push_back({entry.path(), *parsed});
    else
      warnings.push_back(entry.path().string() +
                         ": ignored (not a bench file name like 0.1A4Hz.mat)");
  }
  std::sort(files.begin(), files.end(), [](const BenchFile& a, const BenchFile& b) {
    return a.name.current_a < b.name.current_a;
  });
  return files;
}

// Names are typed by hand: "0.10A4Hz.mat" and "0.1A4Hz.mat" are the same
// current, and one folder must hold a single stroke frequency.
void check_bench_files_consistent(const fs::path& folder, const std::vector<BenchFile>& files) {
  for (size_t i = 1; i < files.size(); ++i) {
    if (std::abs(files[i].name.current_a - files[i - 1].name.current_a) < 1e-9)
      throw Error(folder.string() + ": " + files[i - 1].path.filename().string() + " and " +
                  files[i].path.filename().string() + " are both " +
                  number_text(files[i].name.current_a) + " A; keep one file per current");
  }
  for (const auto& file : files) {
    if (std::abs(file.name.frequency_hz - files.front().name.frequency_hz) > 1e-9)
      throw Error(folder.string() + ": bench files disagree on the stroke frequency: " +
                  files.front().path.filename().string() + " is " +
                  number_text(files.front().name.frequency_hz) + " Hz, " +
                  file.path.filename().string() + " is " + number_text(file.name.frequency_hz) +
                  " Hz; put each frequency in its own folder");
  }
}

Campaign load_bench_folder(const fs::path& folder) {
  Campaign campaign;
  campaign.source = folder;
  campaign.name = folder_name(folder);
  const auto files = find_bench_files(folder, campaign.warnings);
  if (files.empty())
    throw Error(folder.string() +
                ": no campaign.toml and no bench files named <current>A<frequency>Hz.mat "
                "(like 0.1A4Hz.mat); expected one or the other in this folder");
  check_bench_files_consistent(folder, files);
  campaign.stroke_frequency_hz = files.front().name.frequency_hz;
  std::vector<MatVectorRequest> requests;
  for (const auto& file : files) requests.push_back({file.path, {"C1V", "C2V"}});
  const auto volts = read_mat_vectors(requests);
  for (size_t i = 0; i < files.size(); ++i) {
    RunTrace run = mat_run(files[i].path, files[i].name.current_a, volts[i], "C1V", "C2V",
                           kBenchMmPerVolt, kBenchNewtonPerVolt);
    run.sample_rate_hz = kBenchSampleRateHz;
    campaign.runs.push_back(std::move(run));
  }
  return campaign;
}

bool contains_lowercase(std::string_view text, std::string_view word) {
  const auto it = std::search(text.begin(), text.end(), word.begin(), word.end(), [](char a, char b) {
    return std::tolower(static_cast<unsigned char>(a)) == b;
  });
  return it != text.end();
}

bool ends_acquisition(const std::string& event) {
  return !event.empty() && (contains_lowercase(event, "pause") || contains_lowercase(event, "stop"));
}

bool starts_acquisition(const std::string& event) {
  return !event.empty() && (contains_lowercase(event, "resume") || contains_lowercase(event, "start"));
}

}  // namespace

std::vector<Acquisition> split_acquisitions(const std::vector<std::string>& events) {
  std::vector<Acquisition> acquisitions;
  size_t row = 0;
  while (row < events.size()) {
    // Rows between a pause and the resume were recorded while paused.
    size_t begin = row;
    for (size_t r = row; r < events.size() && !ends_acquisition(events[r]); ++r)
      if (starts_acquisition(events[r])) {
        begin = r;
        break;
      }
    size_t end = begin;
    while (end < events.size() && !ends_acquisition(events[end])) ++end;
    end = std::min(end + 1, events.size());  // the pause row is the acquisition's last
    acquisitions.push_back({begin, end});
    row = end;
  }
  return acquisitions;
}

std::optional<BenchFileName> parse_bench_file_name(const std::string& filename) {
  static const std::regex pattern(R"(^(\d+(\.\d+)?)A(\d+(\.\d+)?)Hz\.mat$)");
  std::smatch match;
  if (!std::regex_match(filename, match, pattern)) return std::nullopt;
  // The pattern admits only plain decimals, which strtod reads exactly as written.
  return BenchFileName{std::strtod(match[1].str().c_str(), nullptr),
                       std::strtod(match[3].str().c_str(), nullptr)};
}

std::string bench_file_name(double current_a, double frequency_hz) {
  if (!std::isfinite(current_a) || current_a < 0)
    throw Error("bench file name: current must be finite and >= 0 A, got " + number_text(current_a));
  if (!std::isfinite(frequency_hz) || frequency_hz <= 0)
    throw Error("bench file name: frequency must be finite and > 0 Hz, got " +
                number_text(frequency_hz));
  return num2str(current_a) + "A" + num2str(frequency_hz) + "Hz.mat";
}

namespace {

// Manifest order as each run's number, then ascending current (stable).
void order_runs(Campaign& campaign) {
  for (std::size_t i = 0; i < campaign.runs.size(); ++i) campaign.runs[i].number = static_cast<int>(i + 1);
  std::stable_sort(campaign.runs.begin(), campaign.runs.end(),
                   [](const RunTrace& a, const RunTrace& b) { return a.current_a < b.current_a; });
}

RunTrace array_run(ArrayRun&& a, const std::string& campaign_name, std::size_t index) {
  const std::string where = campaign_name + ": run " + std::to_string(index + 1) + " ('" + a.name + "')";
  if (a.name.empty()) throw Error(campaign_name + ": run " + std::to_string(index + 1) + " has no name");
  if (!std::isfinite(a.current_a) || a.current_a < 0 || a.current_a > kMaxCoilCurrentA)
    throw Error(where + ": current " + number_text(a.current_a) + " A; a coil current is finite, >= 0 and at most " +
                number_text(kMaxCoilCurrentA) + " A");
  RunTrace run;
  run.file = a.name;
  run.current_a = a.current_a;
  check_finite(a.displacement_mm, a.name, "x (displacement)");
  check_finite(a.force_n, a.name, "F (force)");
  run.displacement_mm = std::move(a.displacement_mm);
  run.force_n = std::move(a.force_n);
  check_channels(run, "x (displacement)", "F (force)");
  if (a.time_s.size() > 0 && a.sample_rate_hz)
    throw Error(where + ": give the sample times or the sample rate, not both");
  if (a.time_s.size() > 0) {
    check_finite(a.time_s, a.name, "t (time)");
    if (a.time_s.size() != run.displacement_mm.size())
      throw Error(where + ": t (time) has " + std::to_string(a.time_s.size()) + " samples but x (displacement) has " +
                  std::to_string(run.displacement_mm.size()));
    const auto sample = [&](Eigen::Index i) { return a.name + ": t (time) sample " + std::to_string(i) + " (0-based)"; };
    run.sample_rate_hz = sample_rate_from_time(a.time_s, a.name, sample);
  } else if (a.sample_rate_hz && std::isfinite(*a.sample_rate_hz) && *a.sample_rate_hz > 0) {
    run.sample_rate_hz = *a.sample_rate_hz;
  } else {
    throw Error(where + (a.sample_rate_hz ? ": sample rate " + number_text(*a.sample_rate_hz) + " Hz; expected above 0"
                                          : ": no sample times and no sample rate"));
  }
  return run;
}

}  // namespace

Campaign array_campaign(const std::string& name, std::vector<ArrayRun> runs,
                        std::optional<double> stroke_frequency_hz, std::optional<double> stroke_amplitude_mm) {
  Campaign campaign;
  campaign.source = name;
  campaign.name = name;
  const auto positive = [&](std::optional<double> v, const char* what) {
    if (v && !(std::isfinite(*v) && *v > 0))
      throw Error(name + ": stroke " + what + " " + number_text(*v) + "; expected above 0");
  };
  positive(stroke_frequency_hz, "frequency");
  positive(stroke_amplitude_mm, "amplitude");
  campaign.stroke_frequency_hz = stroke_frequency_hz;
  campaign.stroke_amplitude_mm = stroke_amplitude_mm;
  if (runs.empty()) throw Error(name + ": the campaign has no runs");
  for (std::size_t i = 0; i < runs.size(); ++i) campaign.runs.push_back(array_run(std::move(runs[i]), name, i));
  order_runs(campaign);
  return campaign;
}

Campaign load_campaign(const std::filesystem::path& path, const ManifestOptions& options) {
  std::error_code ec;
  const auto status = fs::status(path, ec);
  if (!fs::exists(status)) throw Error(path.string() + ": no such file or folder");
  Campaign campaign;
  if (fs::is_directory(status)) {
    const fs::path manifest = path / "campaign.toml";
    campaign = fs::is_regular_file(manifest, ec) ? load_manifest_campaign(manifest, options)
                                                 : load_bench_folder(path);
  } else if (has_extension(path, ".toml")) {
    campaign = load_manifest_campaign(path, options);
  } else {
    throw Error(path.string() +
                ": expected a folder (of bench .mat files, or with a campaign.toml) or a .toml "
                "manifest");
  }
  order_runs(campaign);
  return campaign;
}

}  // namespace mrid
