// mrid synth: the synthetic campaigns of fixtures/ (known truth, bench noise).
#include <iostream>

#include "cli/commands.h"
#include "cli/synth_flags.h"
#include "core/error.h"
#include "synthetic/family_synth.h"
#include "synthetic/synth_writer.h"

namespace mrid::cli {

void add_synth_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "synth", "Write synthetic bench (.mat) and CSV campaigns from a known Bouc-Wen truth");
  struct State {
    SynthOptions options;
    std::string out_dir = "fixtures";
    std::string model;
  };
  auto state = std::make_shared<State>();
  add_synth_flags(*cmd, state->options, state->out_dir);
  cmd->add_option("--model", state->model,
                  "A model family's campaign instead (" + family_names() +
                      "): OUT/<family>/ with .mat runs and truth.json");
  cmd->callback([state] {
    if (state->model.empty()) {
      write_synthetic_campaigns(state->options, state->out_dir);
      std::cout << "wrote " << state->out_dir << "/bench and " << state->out_dir << "/csv\n";
      return;
    }
    const Family* f = find_family(state->model);
    if (!f) throw Error("--model '" + state->model + "' is not a model family (" + family_names() + ")");
    const std::filesystem::path dir = std::filesystem::path(state->out_dir) / f->name();
    write_family_campaign(default_family_truth(*f), state->options, dir);
    std::cout << "wrote " << dir.string() << "\n";
  });
}

}  // namespace mrid::cli
