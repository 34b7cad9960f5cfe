// Outputs are never half-written: each is written to a temporary file in the
// destination folder and renamed into place only once it is complete, so a
// failed or interrupted run leaves any previous good file untouched.
#pragma once
#include <filesystem>
#include <functional>
#include <ostream>
#include <string>
#include <string_view>

namespace mrid {

// Path of a fresh temporary file beside `target` (same folder, so rename is atomic).
std::filesystem::path temporary_path_for(const std::filesystem::path& target);

// Calls `write(tmp_path)` and renames tmp_path onto `target`; on any exception
// the temporary is removed and the exception propagates.
void write_atomically(const std::filesystem::path& target,
                      const std::function<void(const std::filesystem::path&)>& write);

// Convenience for text outputs.
void write_text_atomically(const std::filesystem::path& target,
                           const std::function<void(std::ostream&)>& write);

}  // namespace mrid
