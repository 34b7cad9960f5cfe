// mrid command line: maps flags onto the stages' Options structs.
#include <CLI/CLI.hpp>

#include <iostream>

#include "core/error.h"

int main(int argc, char** argv) {
  CLI::App app{"mrid — MR damper identification: bench traces to Bouc-Wen models and lookup tables"};
  app.set_version_flag("--version", std::string("mrid ") + MRID_VERSION);
  app.require_subcommand(1);
  CLI11_PARSE(app, argc, argv);
  return 0;
}
