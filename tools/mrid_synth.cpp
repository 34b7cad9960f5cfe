// mrid_synth: writes the synthetic bench and CSV campaigns (with truth.json)
// that fixtures/ holds. `mrid_synth --out fixtures` regenerates them; it is
// the same generator as `mrid synth`.
#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>

#include "cli/synth_flags.h"
#include "synthetic/synth_writer.h"

int main(int argc, char** argv) {
  mrid::SynthOptions options;
  std::string out_dir = "fixtures";
  CLI::App app{"Generate synthetic MR-damper campaigns with a known Bouc-Wen truth"};
  mrid::cli::add_synth_flags(app, options, out_dir);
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
