// Flags of the synthetic-campaign generator, shared by `mrid synth` and the
// stand-alone tools/mrid_synth so both regenerate fixtures/ identically.
#pragma once
#include <CLI/CLI.hpp>

#include <string>

#include "model/synth.h"

namespace mrid::cli {

inline void add_synth_flags(CLI::App& app, SynthOptions& options, std::string& out_dir) {
  app.add_option("--out,-o", out_dir, "Output folder (gets bench/ and csv/)")->capture_default_str();
  app.add_option("--seed", options.seed, "Noise seed")->capture_default_str();
  app.add_option("--sample-rate", options.sample_rate_hz,
                 "Bench sample rate [Hz] (the CSV rig uses 1000 Hz)")
      ->capture_default_str();
  app.add_option("--duration", options.duration_s, "Run length [s]")->capture_default_str();
  app.add_option("--frequency", options.stroke.frequency_hz, "Stroke frequency [Hz]")
      ->capture_default_str();
  app.add_option("--amplitude", options.stroke.amplitude_mm, "Stroke amplitude [mm]")
      ->capture_default_str();
  app.add_option("--currents", options.currents_a, "Coil currents [A]")->capture_default_str();
  app.add_option("--loadcell-sigma", options.noise.loadcell_sigma_n, "Load-cell white noise [N]")
      ->capture_default_str();
  app.add_option("--hum-amplitude", options.noise.hum_amplitude_n, "50 Hz hum amplitude [N]")
      ->capture_default_str();
  app.add_option("--lvdt-sigma", options.noise.lvdt_sigma_mm, "LVDT white noise [mm]")
      ->capture_default_str();
}

}  // namespace mrid::cli
