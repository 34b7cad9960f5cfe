// mrid synth: the synthetic campaigns of fixtures/ (known truth, bench noise).
#include <iostream>

#include "cli/commands.h"
#include "cli/synth_flags.h"
#include "core/error.h"
#include "synthetic/family_synth.h"
#include "synthetic/synth_writer.h"
#include "synthetic/white_noise.h"

namespace mrid::cli {

void add_synth_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "synth", "Write synthetic bench (.mat) and CSV campaigns from a known Bouc-Wen truth");
  struct State {
    SynthOptions options;
    std::string out_dir = "fixtures";
    std::string model;
    bool white_noise = false;
    WhiteNoiseOptions wn;
  };
  auto state = std::make_shared<State>();
  add_synth_flags(*cmd, state->options, state->out_dir);
  cmd->add_option("--model", state->model,
                  "A model family's campaign instead (" + family_names() +
                      "): OUT/<family>/ with .mat runs and truth.json");
  cmd->add_flag("--white-noise", state->white_noise,
                "With --model: a white-noise test with a current channel instead "
                "(OUT/<family>-white-noise/: CSV, campaign.toml fit window, validate.toml held-out "
                "window, truth.json; 3 kHz, 20 s unless --sample-rate/--duration say otherwise)");
  cmd->add_option("--current-lag-hz", state->wn.eta_per_s,
                  "With --white-noise: the coil's lag as a corner frequency [Hz] (default 30.2 Hz, "
                  "eta = 190 1/s)")
      ->check(CLI::PositiveNumber)
      ->transform([](std::string s) { return std::to_string(2.0 * M_PI * std::stod(s)); });
  cmd->add_option("--levels", state->wn.levels,
                  "With --white-noise: current levels 0 … max the command switches among (2: on/off)")
      ->check(CLI::Range(2, 100))
      ->capture_default_str();
  cmd->add_option("--max-current", state->wn.current_max_a,
                  "With --white-noise: the largest current level [A]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->callback([state, cmd] {
    if (state->white_noise && state->model.empty()) throw Error("--white-noise needs --model NAME");
    if (state->model.empty()) {
      write_synthetic_campaigns(state->options, state->out_dir);
      std::cout << "wrote " << state->out_dir << "/bench and " << state->out_dir << "/csv\n";
      return;
    }
    const Family* f = find_family(state->model);
    if (!f) throw Error("--model '" + state->model + "' is not a model family (" + family_names() + ")");
    if (state->white_noise) {
      if (cmd->get_option("--sample-rate")->count()) state->wn.sample_rate_hz = state->options.sample_rate_hz;
      if (cmd->get_option("--duration")->count()) {
        state->wn.duration_s = state->options.duration_s;
        state->wn.fit_until_s = state->wn.duration_s / 2.0;
      }
      const std::filesystem::path dir = std::filesystem::path(state->out_dir) / (f->name() + "-white-noise");
      write_white_noise_campaign(default_family_truth(*f), state->wn, state->options, dir);
      std::cout << "wrote " << dir.string() << "\n";
      return;
    }
    const std::filesystem::path dir = std::filesystem::path(state->out_dir) / f->name();
    write_family_campaign(default_family_truth(*f), state->options, dir);
    std::cout << "wrote " << dir.string() << "\n";
  });
}

}  // namespace mrid::cli
