// The fit.json argument of tables, validate and compare: the file, or the
// output folder of `mrid fit` holding it (as `mrid report OUT` takes it).
#pragma once
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>
#include <string>

#include "fit/fit_json.h"

namespace mrid::cli {

inline CLI::Validator fit_json_path() {
  return CLI::Validator(
      [](std::string& arg) -> std::string {
        namespace fs = std::filesystem;
        std::error_code ec;
        const fs::file_status st = fs::status(arg, ec);
        if (fs::is_directory(st)) {
          const fs::path inside = fs::path(arg) / "fit.json";
          if (!fs::exists(inside, ec))
            return arg + ": a folder without fit.json (run `mrid fit` first, or name the file)";
          arg = inside.string();
          return {};
        }
        if (fs::exists(st)) return {};  // a file (or a pipe): read_fit_json reports what it holds
        if (ec && ec != std::errc::no_such_file_or_directory) return arg + ": " + ec.message();
        return arg + ": no fit record here (run `mrid fit` first)";
      },
      "FIT_JSON (or the folder of `mrid fit` holding it)");
}

// read_fit_json, warning when a newer mrid wrote the record.
inline FitRecord read_fit_record(const std::string& file) {
  FitRecord record = read_fit_json(file);
  if (const auto w = newer_writer_warning(record, file, MRID_VERSION)) std::cerr << "mrid: warning: " << *w << "\n";
  return record;
}

}  // namespace mrid::cli
