// Helpers shared by the tests/test_io_*.cpp executables.
#pragma once
#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <vector>
#include <unistd.h>

#include "core/error.h"

namespace mrid::testing {

// A fresh folder under the system temp dir, removed with everything in it.
class TempDir {
 public:
  TempDir() {
    static std::atomic<unsigned> counter{0};
    std::random_device random;
    path_ = std::filesystem::temp_directory_path() /
            ("mrid_io_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + "_" +
             std::to_string(random()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

inline void write_file(const std::filesystem::path& file, const std::string& content) {
  std::ofstream out(file, std::ios::binary);
  out << content;
}

inline std::string read_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The comma-separated cells of every line of a small CSV file.
inline std::vector<std::vector<std::string>> csv_cells(const std::filesystem::path& file) {
  std::istringstream in(read_file(file));
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream cs(line);
    for (std::string c; std::getline(cs, c, ',');) cells.push_back(c);
    rows.push_back(std::move(cells));
  }
  return rows;
}

// Writes cells as csv_cells reads them back (comma-separated, one row a line).
inline void write_csv_cells(const std::filesystem::path& file, const std::vector<std::vector<std::string>>& cells) {
  std::string text;
  for (const auto& row : cells) {
    for (std::size_t k = 0; k < row.size(); ++k) text += (k ? "," : "") + row[k];
    text += "\n";
  }
  write_file(file, text);
}

// The mrid::Error message `action` throws; "<no error>" when it does not throw,
// so a Contains() check on the result fails visibly.
inline std::string error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const mrid::Error& e) {
    return e.what();
  }
  return "<no error>";
}

// Names of the files in `folder` (to prove no temporary was left behind).
inline std::vector<std::string> files_in(const std::filesystem::path& folder) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(folder))
    names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace mrid::testing
