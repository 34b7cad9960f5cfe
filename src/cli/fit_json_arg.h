// The fit.json argument of tables, validate and compare: the file, or the
// output folder of `mrid fit` holding it (as `mrid report OUT` takes it).
#pragma once
#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>

namespace mrid::cli {

inline CLI::Validator fit_json_path() {
  return CLI::Validator(
      [](std::string& arg) -> std::string {
        namespace fs = std::filesystem;
        std::error_code ec;
        if (fs::is_directory(arg, ec)) {
          const fs::path inside = fs::path(arg) / "fit.json";
          if (!fs::is_regular_file(inside, ec))
            return arg + ": a folder without fit.json (name fit.json, or the output folder of `mrid fit`)";
          arg = inside.string();
          return {};
        }
        if (!fs::is_regular_file(arg, ec)) return arg + ": no such fit.json";
        return {};
      },
      "FIT_JSON (or the folder of `mrid fit` holding it)");
}

}  // namespace mrid::cli
