// Runs the mrid binary as a user would and captures exit code and output.
#pragma once
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "test_io_support.h"

namespace mrid::testing {

struct CommandResult {
  int exit_code = -1;
  std::string out, err;
};

// `args` is appended to the mrid binary path as shell words (quote paths);
// `folder`, when given, is the folder mrid runs in (relative paths as a user types them).
inline CommandResult run_mrid(const std::string& args, const std::filesystem::path& folder = {}) {
  TempDir capture;
  const auto out = capture / "stdout", err = capture / "stderr";
  const std::string cd = folder.empty() ? "" : "cd '" + folder.string() + "' && ";
  const std::string cmd = cd + "'" + MRID_BINARY + "' " + args + " >'" + out.string() +
                          "' 2>'" + err.string() + "' </dev/null";
  const int status = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_file(out);
  r.err = read_file(err);
  return r;
}

inline std::string quoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

inline std::filesystem::path source_path(const std::string& relative) {
  return std::filesystem::path(MRID_SOURCE_DIR) / relative;
}

// Files in `dir` and below (names relative to dir), for "nothing written" checks.
inline std::vector<std::string> files_below(const std::filesystem::path& dir) {
  std::vector<std::string> names;
  if (!std::filesystem::exists(dir)) return names;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.is_regular_file()) names.push_back(std::filesystem::relative(e.path(), dir).string());
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace mrid::testing
