// mrid_synth: writes the synthetic bench and CSV campaigns (with truth.json)
// that fixtures/ holds. `mrid_synth --out fixtures` regenerates them bit for bit.
#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>

#include "core/error.h"
#include "report/synth_writer.h"

int main(int argc, char** argv) {
  mrid::SynthOptions options;
  std::string out_dir = "fixtures";

  CLI::App app{"Generate synthetic MR-damper campaigns with a known Bouc-Wen truth"};
  app.add_option("--out", out_dir, "Output folder (gets bench/ and csv/)")->capture_default_str();
  app.add_option("--seed", options.seed, "Noise seed")->capture_default_str();
  app.add_option("--sample-rate", options.sample_rate_hz, "Bench sample rate [Hz] (the CSV rig uses 1000 Hz)")
      ->capture_default_str();
  app.add_option("--duration", options.duration_s, "Run length [s]")->capture_default_str();
  app.add_option("--frequency", options.stroke.frequency_hz, "Stroke frequency [Hz]")->capture_default_str();
  app.add_option("--amplitude", options.stroke.amplitude_mm, "Stroke amplitude [mm]")->capture_default_str();
  app.add_option("--currents", options.currents_a, "Coil currents [A]")->capture_default_str();
  app.add_option("--loadcell-sigma", options.noise.loadcell_sigma_n, "Load-cell white noise [N]")
      ->capture_default_str();
  app.add_option("--hum-amplitude", options.noise.hum_amplitude_n, "50 Hz hum amplitude [N]")
      ->capture_default_str();
  app.add_option("--lvdt-sigma", options.noise.lvdt_sigma_mm, "LVDT white noise [mm]")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  try {
    mrid::write_synthetic_campaigns(options, out_dir);
    std::cout << "wrote " << out_dir << "/bench and " << out_dir << "/csv\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "mrid_synth: " << e.what() << "\n";
    return 1;
  }
}
