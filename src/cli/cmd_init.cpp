// mrid init FILE|FOLDER… -o campaign.toml: a manifest written from the
// recordings' own headers (rate, channels, acquisitions), with the currents,
// channel roles and calibration from flags; loaded as `mrid fit` will load it
// before it is put in place.
#include <iostream>
#include <memory>
#include <sstream>

#include "cli/commands.h"
#include "core/error.h"
#include "io/campaign_init.h"

namespace mrid::cli {

namespace {

struct InitArgs {
  std::vector<std::string> inputs;
  std::string out;
  std::string currents;
  std::vector<std::string> file_columns;
  bool force = false;
  bool quiet = false;
  bool print = false;
  InitOptions options;
};

std::vector<double> parse_currents(const std::string& text) {
  std::vector<double> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    std::size_t used = 0;
    double value = -1;
    try {
      value = std::stod(item, &used);
    } catch (const std::exception&) {
    }
    if (used == 0 || item.find_first_not_of(" ", used) != std::string::npos || !(value >= 0) || value > 10)
      throw Error("--currents '" + text + "': '" + item + "' is not a coil current (A, 0 to 10)");
    out.push_back(value);
  }
  if (out.empty()) throw Error("--currents: expected I0,I1,… in A");
  return out;
}

// FILE=DISPLACEMENT,FORCE
std::pair<std::string, std::pair<std::string, std::string>> parse_file_columns(const std::string& item) {
  const auto eq = item.find('=');
  const auto comma = item.find(',', eq == std::string::npos ? 0 : eq);
  if (eq == std::string::npos || eq == 0 || comma == std::string::npos || comma == eq + 1 || comma + 1 == item.size())
    throw Error("--file-columns '" + item + "': expected FILE=DISPLACEMENT,FORCE (e.g. run.txt=CHANNEL1,CHANNEL0)");
  return {item.substr(0, eq), {item.substr(eq + 1, comma - eq - 1), item.substr(comma + 1)}};
}

void run_init(InitArgs& a) {
  for (const std::string& input : a.inputs) a.options.inputs.emplace_back(input);
  a.options.manifest = a.out;
  if (!a.currents.empty()) a.options.currents = parse_currents(a.currents);
  for (const std::string& item : a.file_columns) a.options.file_columns.insert(parse_file_columns(item));
  if (a.print) {  // to look before writing: nothing is written or checked
    std::cout << compose_campaign(a.options).manifest_text;
    return;
  }
  const InitResult result = init_campaign(a.options, a.force);
  for (const std::string& w : result.warnings) std::cerr << "mrid: warning: " << w << "\n";
  if (a.quiet) return;
  std::size_t runs = 0;
  for (const InitFile& f : result.files) {
    runs += f.acquisitions;
    std::cout << f.path.filename().string() << ": " << f.acquisitions
              << (f.acquisitions == 1 ? " acquisition" : " acquisitions");
    if (f.stated_rate_hz) std::cout << ", " << *f.stated_rate_hz << " Hz (stated)";
    if (!f.currents.empty()) {
      std::cout << (f.currents.size() == 1 ? ", current" : ", currents");
      for (double i : f.currents) std::cout << " " << i;
      std::cout << " A";
    }
    std::cout << ", displacement " << f.displacement << ", force " << f.force << "\n";
  }
  std::cout << "wrote " << a.out << " (" << runs << " runs); fit it with: mrid fit " << a.out << " -o fit\n";
}

}  // namespace

void add_init_command(CLI::App& app) {
  auto a = std::make_shared<InitArgs>();
  auto* cmd = app.add_subcommand("init", "Write a campaign.toml from recordings (DAQ exports, CSV, .mat) that fits as is");
  cmd->add_option("recordings", a->inputs, "Recording files, or folders of them (.csv, .txt, .mat)")->required();
  cmd->add_option("-o,--out", a->out, "The manifest to write (campaign.toml); run files are written relative to it")
      ->required();
  cmd->add_option("--currents", a->currents,
                  "Coil currents in A, in order: one per acquisition of each multi-acquisition export, "
                  "or one per file (default: from bench <I>A<f>Hz.mat names or a 500mA / 0.5A in the name)");
  cmd->add_option("--displacement", a->options.displacement, "Displacement channel (header name or .mat variable)");
  cmd->add_option("--force", a->options.force, "Force channel");
  cmd->add_option("--time", a->options.time, "Time column in s (default: a column named time, t or time_s)");
  cmd->add_option("--current", a->options.current, "Current channel (per-sample coil current or driver command)");
  cmd->add_option("--file-columns", a->file_columns,
                  "FILE=DISPLACEMENT,FORCE for a file wired otherwise (repeatable)");
  cmd->add_option("--displacement-mm-per-volt", a->options.displacement_mm_per_volt, "LVDT calibration")
      ->check(CLI::Range(-1e9, 1e9));
  cmd->add_option("--force-n-per-volt", a->options.force_n_per_volt, "Load-cell calibration")
      ->check(CLI::Range(-1e12, 1e12));
  cmd->add_option("--current-a-per-volt", a->options.current_a_per_volt, "Current channel's gain")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--sample-rate-hz", a->options.sample_rate_hz, "For files that state no rate and have no time column")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--name", a->options.name, "Campaign name (default: the recordings' folder)");
  cmd->add_flag("--overwrite", a->force, "Replace an existing manifest");
  cmd->add_flag("-q,--quiet", a->quiet, "No summary");
  cmd->add_flag("--print", a->print, "Print the manifest instead of writing it");
  cmd->callback([a] { run_init(*a); });
}

}  // namespace mrid::cli
