// Small file-system queries shared by the stages.
#pragma once
#include <cstdint>
#include <filesystem>
#include <system_error>

namespace mrid {

// The file's size in bytes, or 0 when it cannot be read (missing, not a
// regular file): for limits and log offsets, where "nothing there" is 0.
inline std::uintmax_t file_size_or_zero(const std::filesystem::path& file) {
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(file, ec);
  return ec ? 0 : bytes;
}

}  // namespace mrid
