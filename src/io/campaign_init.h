// `mrid init`: a campaign.toml written from the recordings themselves. Each
// export's header gives its channels, its stated sample rate and (split at
// its DAQ events) its acquisitions; the user gives what no file states: the
// currents, which channel is which, and the calibration.
#pragma once
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace mrid {

struct InitOptions {
  std::vector<std::filesystem::path> inputs;  // files, or folders of .csv/.txt/.mat files
  std::filesystem::path manifest;             // where it goes: run files are written relative to it
  std::optional<std::string> name;            // default: the folder of the first input
  // One per acquisition of every multi-acquisition export, in order; or one
  // per file when every file holds one acquisition. Empty: from the file
  // names (bench <I>A<f>Hz.mat, or a current such as 500mA / 0.5A in the name).
  std::vector<double> currents;
  std::optional<std::string> displacement;  // channel names (CSV header or .mat variable)
  std::optional<std::string> force;
  std::optional<std::string> time;     // default: a header column named time / t / time_s
  std::optional<std::string> current;  // a current channel (then no currents are needed)
  std::optional<double> displacement_mm_per_volt;
  std::optional<double> force_n_per_volt;
  std::optional<double> current_a_per_volt;
  std::optional<double> sample_rate_hz;  // for files that state none and have no time column
  // File name → {displacement, force}: exports whose channels are wired otherwise.
  std::map<std::string, std::pair<std::string, std::string>> file_columns;
};

// What was read of one input file (for the manifest's comments and the summary).
struct InitFile {
  std::filesystem::path path;
  std::size_t acquisitions = 1;
  std::vector<double> currents;          // one per acquisition (empty with a current channel)
  std::string currents_from;             // "--currents", "the file name"
  std::optional<double> stated_rate_hz;  // the rate its header states
  long stated_rate_line = 0;
  std::string displacement, force;       // the channel names used for it
  std::vector<std::string> header;       // its header's column names (CSV)
  long header_line = 0;
};

struct InitResult {
  std::vector<InitFile> files;
  std::string manifest_text;
  std::vector<std::string> warnings;  // settings left at defaults that are likely wrong
};

// Reads the inputs and composes the manifest. Throws mrid::Error naming the
// file (and line) for anything that would not fit: channels not in a header,
// a count of currents that does not match a file's acquisitions (both
// counts), a file without a sample rate.
InitResult compose_campaign(const InitOptions& options);

// compose_campaign, then writes the manifest atomically after loading it as
// `mrid fit` will (every run read): a manifest that would not load is never
// left behind. Refuses to replace an existing file unless `overwrite`.
InitResult init_campaign(const InitOptions& options, bool overwrite);

}  // namespace mrid
