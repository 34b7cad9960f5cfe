// Each mrid subcommand registers itself on the app; its callback maps flags
// (and manifest keys) onto the stages' Options structs and runs the stage.
// Callbacks report failure by throwing mrid::Error (printed by main, exit 2)
// or mrid::ExitCode for a specific status after printing their own message.
#pragma once
#include <CLI/CLI.hpp>

namespace mrid::cli {

struct ExitCode {
  int code;
};

void add_init_command(CLI::App& app);
void add_fit_command(CLI::App& app);
void add_tables_command(CLI::App& app);
void add_report_command(CLI::App& app);
void add_batch_command(CLI::App& app);
void add_synth_command(CLI::App& app);
void add_compare_command(CLI::App& app);
void add_validate_command(CLI::App& app);
void add_simulate_command(CLI::App& app);
void add_loop_command(CLI::App& app);

}  // namespace mrid::cli
