// mrid command line.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <iostream>
#include <iterator>
#include <string_view>

#include "cli/commands.h"
#include "core/error.h"
#include "core/heap.h"

namespace {

struct Command {
  std::string_view name;
  void (*add)(CLI::App&);
};

// In the order `mrid --help` lists them.
constexpr Command kCommands[] = {
    {"init", mrid::cli::add_init_command},       {"fit", mrid::cli::add_fit_command},         {"tables", mrid::cli::add_tables_command},
    {"synth", mrid::cli::add_synth_command},     {"compare", mrid::cli::add_compare_command},
    {"validate", mrid::cli::add_validate_command}, {"simulate", mrid::cli::add_simulate_command},
    {"loop", mrid::cli::add_loop_command},
    {"report", mrid::cli::add_report_command},
    {"batch", mrid::cli::add_batch_command}};

// Only the command named first gets its options built (building all ten
// cost every start ~0.4 ms, a fiftieth of `mrid tables`); anything else
// (--help, --version, a misspelt name) meets all of them, as CLI11 expects.
void add_commands(CLI::App& app, std::string_view first_argument) {
  const auto named = std::find_if(std::begin(kCommands), std::end(kCommands),
                                  [&](const Command& c) { return c.name == first_argument; });
  for (const Command& c : kCommands)
    if (named == std::end(kCommands) || &c == named) c.add(app);
}

}  // namespace

int main(int argc, char** argv) {
  mrid::prepare_heap();
  CLI::App app{"mrid — MR damper identification: bench traces to Bouc-Wen models and lookup tables"};
  app.set_version_flag("--version", std::string("mrid ") + MRID_VERSION);
  app.require_subcommand(1);
  add_commands(app, argc > 1 ? argv[1] : "");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version end here too, with exit code 0.
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
    // A usage error is bad input like any other: same prefix, exit code 2.
    std::cerr << "mrid: error: " << e.what() << "\nRun with --help for more information.\n";
    return 2;
  } catch (const mrid::cli::ExitCode& e) {
    return e.code;
  } catch (const mrid::Error& e) {
    std::cerr << "mrid: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "mrid: internal error: " << e.what() << "\n";
    return 3;
  }
  return 0;
}
