// The -o folder of a command: checked before any work (a fit can take
// seconds, and a folder that cannot be made should not cost them) and made
// with an error that names it.
#pragma once
#include <filesystem>
#include <string>
#include <system_error>

#include "core/error.h"

namespace mrid::cli {

// Throws mrid::Error unless `out` is a folder or could be made one: the path
// itself, or the nearest part of it that exists, must be a folder.
inline void check_output_folder(const std::filesystem::path& out) {
  namespace fs = std::filesystem;
  if (out.empty()) throw Error("the output folder (-o) is empty; name a folder");
  std::error_code ec;
  for (fs::path p = out;; p = p.parent_path()) {
    const fs::file_status st = fs::status(p, ec);
    if (fs::exists(st)) {
      if (fs::is_directory(st)) return;
      throw Error(out.string() + ": cannot be the output folder: " +
                  (p == out ? std::string("it is a file") : p.string() + " is a file, not a folder"));
    }
    if (!p.has_relative_path() || p.parent_path() == p || p.parent_path().empty()) return;
  }
}

inline void create_output_folder(const std::filesystem::path& out) {
  check_output_folder(out);
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) throw Error(out.string() + ": cannot create the output folder: " + ec.message());
}

}  // namespace mrid::cli
