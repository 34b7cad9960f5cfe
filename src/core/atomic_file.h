// Outputs are never half-written: each is written to a temporary file in the
// destination folder and renamed into place only once it is complete, so a
// failed or interrupted run leaves any previous good file untouched.
#pragma once
#include <filesystem>
#include <functional>
#include <ostream>
#include <string>
#include <string_view>
#include <system_error>

namespace mrid {

// Path of a fresh temporary file beside `target` (same folder, so rename is atomic).
std::filesystem::path temporary_path_for(const std::filesystem::path& target);

// Puts the complete file `from` in place as `to` (same file system) in one
// atomic step. A regular file already at `to` is swapped out
// (renameat2's RENAME_EXCHANGE) and then deleted, rather than replaced by
// rename: ext4 flushes the new file's data on a replacing rename (its
// auto_da_alloc heuristic), which cost the eight tables 3-4 ms of their ~20.
// write_atomically starts the new file's writeback before it is put in place
// (in the writing thread), so a power cut still leaves the old file or the
// complete new one under the name; without fsync, the newest version may be
// the one lost.
// Where the file system cannot exchange names, this is a plain rename.
// Returns the error of the step that failed.
std::error_code replace_file(const std::filesystem::path& from, const std::filesystem::path& to);

// replace_file without the deletion: where a previous file was swapped out,
// it is left at `from` and `previous_at_from` set, for the caller to delete.
// Deleting frees the file's cached pages (0.3-0.5 ms per MB on the machines
// mrid is measured on), which a caller putting several files in place can do
// in parallel, once all of them are in place.
std::error_code put_in_place(const std::filesystem::path& from, const std::filesystem::path& to,
                             bool& previous_at_from);

// Calls `write(tmp_path)` and renames tmp_path onto `target`; on any exception
// the temporary is removed and the exception propagates.
void write_atomically(const std::filesystem::path& target,
                      const std::function<void(const std::filesystem::path&)>& write);

// Convenience for text outputs.
void write_text_atomically(const std::filesystem::path& target,
                           const std::function<void(std::ostream&)>& write);

}  // namespace mrid
