// mrid command line.
#include <CLI/CLI.hpp>

#include <iostream>

#include "cli/commands.h"
#include "core/error.h"
#include "core/heap.h"

int main(int argc, char** argv) {
  mrid::prepare_heap();
  CLI::App app{"mrid — MR damper identification: bench traces to Bouc-Wen models and lookup tables"};
  app.set_version_flag("--version", std::string("mrid ") + MRID_VERSION);
  app.require_subcommand(1);
  mrid::cli::add_fit_command(app);
  mrid::cli::add_tables_command(app);
  mrid::cli::add_synth_command(app);
  mrid::cli::add_compare_command(app);
  mrid::cli::add_validate_command(app);
  mrid::cli::add_report_command(app);
  mrid::cli::add_batch_command(app);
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
