#include "synthetic/synth_writer.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <nlohmann/json.hpp>
#include <ostream>
#include <system_error>

#include "core/atomic_file.h"
#include "core/error.h"
#include "io/campaign.h"
#include "io/csv.h"
#include "io/mat.h"

namespace mrid {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;  // keeps the documented key order in the file

// Shortest round-trip decimal, always with a '.' or exponent so TOML reads a float.
std::string toml_float(double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  std::string text(buffer, result.ptr);
  if (text.find_first_of(".eEn") == std::string::npos) text += ".0";
  return text;
}

void make_folder(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error(dir.string() + ": cannot create folder: " + ec.message());
}

Json options_json(const SynthOptions& o) {
  const Eigen::Index samples = o.currents_a.empty() ? 0 : std::llround(o.duration_s * o.sample_rate_hz);
  return Json{
      {"seed", o.seed},
      {"sample_rate_hz", o.sample_rate_hz},
      {"duration_s", o.duration_s},
      {"samples_per_run", samples},
      {"currents_a", o.currents_a},
      {"calibration", {{"displacement_mm_per_volt", o.mm_per_volt},
                       {"force_n_per_volt", o.newton_per_volt}}},
      {"stroke", {{"frequency_hz", o.stroke.frequency_hz},
                  {"amplitude_mm", o.stroke.amplitude_mm},
                  {"peak_velocity_mm_s", o.stroke.peak_velocity_mm_s()},
                  {"form", "x(t) = amplitude*sin(2*pi*frequency*t), z(0) = 0 at t = 0"}}},
  };
}

Json noise_json(const SynthOptions& o) {
  const SynthNoise& n = o.noise;
  return Json{
      {"loadcell_sigma_n", n.loadcell_sigma_n},
      {"hum_frequency_hz", n.hum_frequency_hz},
      {"hum_amplitude_n", n.hum_amplitude_n},
      {"lvdt_sigma_mm", n.lvdt_sigma_mm},
      {"adc_bits", n.adc_bits},
      {"adc_range_v", n.adc_range_v},
      {"adc_step_v", n.adc_step_v()},
      {"force_noise_sigma_n", n.force_noise_sigma_n(o.newton_per_volt)},
      {"displacement_noise_sigma_mm", n.displacement_noise_sigma_mm(o.mm_per_volt)},
  };
}

Json truth_model_json(const SynthTruth& t) {
  return Json{
      {"model", "F = c0*v + k0*x + alpha*z + f0; dz/dt = -gamma*|v|*z*|z|^(n-1) - beta*v*|z|^n + A*v"},
      {"units", "mm, mm/s, N, A, s"},
      {"gamma", t.gamma}, {"beta", t.beta}, {"A", t.A}, {"c0", t.c0}, {"f0", t.f0}, {"n", t.n},
      {"alpha_poly_ascending", t.alpha_poly},
      {"k0_poly_ascending", t.k0_poly},
      {"z_saturation", z_saturation(t.shape())},
  };
}

Json run_json(const SynthRun& r, const std::string& file, double samples_per_cycle) {
  const BoucWenParams& p = r.truth;
  // The last whole stroke cycle is past the start-up transient (z(0) = 0).
  const auto cycle = std::min<Eigen::Index>(r.force_n.size(), std::llround(samples_per_cycle));
  const auto last_cycle = r.force_n.tail(cycle);
  return Json{
      {"file", file},
      {"current_a", r.current_a},
      {"gamma", p.gamma}, {"beta", p.beta}, {"A", p.A}, {"c0", p.c0},
      {"k0", p.k0}, {"alpha", p.alpha}, {"f0", p.f0}, {"n", p.n},
      {"hysteretic_force_amplitude_n", hysteretic_force_amplitude(p)},
      {"hum_phase_rad", r.hum_phase_rad},
      {"force_min_n", r.force_n.minCoeff()},
      {"force_max_n", r.force_n.maxCoeff()},
      {"last_cycle_force_min_n", last_cycle.minCoeff()},
      {"last_cycle_force_max_n", last_cycle.maxCoeff()},
  };
}

void write_truth(const fs::path& file, const SynthOptions& o, const std::vector<SynthRun>& runs,
                 const std::vector<std::string>& names) {
  const std::string text = synth_truth_json(o, runs, names);
  write_text_atomically(file, [&](std::ostream& out) { out << text; });
}

void write_bench_campaign(const SynthOptions& o, const fs::path& dir) {
  make_folder(dir);
  const auto runs = generate_synthetic_campaign(o);
  std::vector<std::string> names;
  for (const auto& run : runs) {
    names.push_back(bench_file_name(run.current_a, o.stroke.frequency_hz));
    // Column vectors, like the bench's recordings.
    write_mat(dir / names.back(), {{"C1V", run.C1V}, {"C2V", run.C2V}}, MatVersion::v5);
  }
  write_truth(dir / "truth.json", o, runs, names);
}

std::string manifest_text(const SynthOptions& o, const std::vector<std::string>& names) {
  std::string t;
  t += "# Synthetic CSV rig written by mrid_synth; truth.json holds the parameters.\n";
  t += "name = \"synthetic-csv\"\n";
  t += "sample_rate_hz = " + toml_float(o.sample_rate_hz) + "\n\n";
  t += "[calibration]\n";
  t += "displacement_mm_per_volt = " + toml_float(o.mm_per_volt) + "\n";
  t += "force_n_per_volt = " + toml_float(o.newton_per_volt) + "\n\n";
  t += "[columns]\ntime = \"time_s\"\ndisplacement = \"lvdt_V\"\nforce = \"loadcell_V\"\n\n";
  t += "[stroke]\n";
  t += "frequency_hz = " + toml_float(o.stroke.frequency_hz) + "\n";
  t += "amplitude_mm = " + toml_float(o.stroke.amplitude_mm) + "\n";
  for (std::size_t i = 0; i < names.size(); ++i) {
    t += "\n[[run]]\nfile = \"" + names[i] + "\"\n";
    t += "current_a = " + toml_float(o.currents_a[i]) + "\n";
  }
  return t;
}

void write_csv_campaign(const SynthOptions& o, const fs::path& dir) {
  make_folder(dir);
  const auto runs = generate_synthetic_campaign(o);
  std::vector<std::string> names;
  for (const auto& run : runs) {
    names.push_back(csv_run_file_name(run.current_a));
    // 10 significant digits resolve the 0.3 mV ADC step of volts below 10 V
    // to 1e-9 V, so the recorded codes survive the text round trip.
    write_csv(dir / names.back(), {"time_s", "lvdt_V", "loadcell_V"}, {run.t_s, run.C1V, run.C2V},
              10);
  }
  const std::string manifest = manifest_text(o, names);
  write_text_atomically(dir / "campaign.toml", [&](std::ostream& out) { out << manifest; });
  write_truth(dir / "truth.json", o, runs, names);
}

}  // namespace

SynthOptions csv_campaign_options(const SynthOptions& bench) {
  SynthOptions csv = bench;
  csv.sample_rate_hz = 1000.0;
  csv.mm_per_volt = 2.0;
  csv.newton_per_volt = 500.0;
  csv.seed = bench.seed + 1;
  return csv;
}

std::string csv_run_file_name(double current_a) {
  return "run_" + std::to_string(std::llround(current_a * 1000.0)) + "mA.csv";
}

std::string synth_truth_json(const SynthOptions& options, const std::vector<SynthRun>& runs,
                             const std::vector<std::string>& run_files) {
  if (run_files.size() != runs.size())
    throw Error("synth_truth_json: " + std::to_string(runs.size()) + " runs but " +
                std::to_string(run_files.size()) + " file names");
  Json runs_json = Json::array();
  const double samples_per_cycle = options.sample_rate_hz / options.stroke.frequency_hz;
  for (std::size_t i = 0; i < runs.size(); ++i)
    runs_json.push_back(run_json(runs[i], run_files[i], samples_per_cycle));
  const Json doc{
      {"generator", "mrid synthetic campaign (model/synth.h); truth force from CVODE"},
      {"options", options_json(options)},
      {"noise", noise_json(options)},
      {"truth", truth_model_json(options.truth)},
      {"runs", runs_json},
  };
  return doc.dump(2) + "\n";
}

void write_synthetic_campaigns(const SynthOptions& bench, const fs::path& out_dir) {
  write_bench_campaign(bench, out_dir / "bench");
  write_csv_campaign(csv_campaign_options(bench), out_dir / "csv");
}

}  // namespace mrid
