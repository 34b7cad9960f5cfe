// mrid synth: the synthetic campaigns of fixtures/ (known truth, bench noise).
#include <iostream>

#include "cli/commands.h"
#include "cli/synth_flags.h"
#include "synthetic/synth_writer.h"

namespace mrid::cli {

void add_synth_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "synth", "Write synthetic bench (.mat) and CSV campaigns from a known Bouc-Wen truth");
  struct State {
    SynthOptions options;
    std::string out_dir = "fixtures";
  };
  auto state = std::make_shared<State>();
  add_synth_flags(*cmd, state->options, state->out_dir);
  cmd->callback([state] {
    write_synthetic_campaigns(state->options, state->out_dir);
    std::cout << "wrote " << state->out_dir << "/bench and " << state->out_dir << "/csv\n";
  });
}

}  // namespace mrid::cli
