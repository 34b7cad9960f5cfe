#include "core/atomic_file.h"

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <fcntl.h>
#include <fstream>
#include <sys/stat.h>
#include <unistd.h>

#include "core/error.h"

namespace mrid {

std::filesystem::path temporary_path_for(const std::filesystem::path& target) {
  static std::atomic<unsigned> counter{0};
  // Hidden, and unique per process and call, so concurrent writers never collide.
  std::string name = ".";
  name += target.filename().string();
  name += ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  return target.parent_path() / name;
}

std::error_code put_in_place(const std::filesystem::path& from, const std::filesystem::path& to,
                             bool& previous_at_from) {
  previous_at_from = false;
  struct stat existing {};
  // Only a regular file is exchanged: anything else (a folder in the way)
  // must reach rename, which refuses it with the error the user should see.
  if (::lstat(to.c_str(), &existing) == 0 && S_ISREG(existing.st_mode)) {
    if (::renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(), RENAME_EXCHANGE) == 0) {
      previous_at_from = true;
      return {};
    }
    // EINVAL or ENOSYS: no exchange on this file system (or kernel); other
    // errors will be met again, and reported, by rename.
  }
  std::error_code ec;
  std::filesystem::rename(from, to, ec);
  return ec;
}

std::error_code replace_file(const std::filesystem::path& from, const std::filesystem::path& to) {
  bool previous_at_from = false;
  const std::error_code ec = put_in_place(from, to, previous_at_from);
  // Failing to delete the previous file leaves a hidden leftover, not a
  // wrong output, so it is not an error.
  if (previous_at_from) ::unlink(from.c_str());
  return ec;
}

namespace {

// Starts writing the file's data to disk without waiting for it. ext4 then
// allocates its blocks now, in the journal transaction before the one that
// puts the file in place, so after a power cut the name holds the old file or
// the complete new one, as a rename over the old file gave (ext4 flushes on
// such a rename; the exchange in replace_file skips that). Advice only: on
// file systems without delayed allocation it changes nothing but the timing.
void start_writeback(const std::filesystem::path& file) {
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return;
  ::sync_file_range(fd, 0, 0, SYNC_FILE_RANGE_WRITE);
  ::close(fd);
}

}  // namespace

void write_atomically(const std::filesystem::path& target,
                      const std::function<void(const std::filesystem::path&)>& write) {
  const auto tmp = temporary_path_for(target);
  try {
    write(tmp);
    start_writeback(tmp);
    const std::error_code ec = replace_file(tmp, target);
    // Reported as an mrid::Error so the user sees which output could not be
    // put in place (e.g. a folder of that name is in the way).
    if (ec) throw Error(target.string() + ": cannot replace it with the new file: " + ec.message());
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw;
  }
}

void write_text_atomically(const std::filesystem::path& target,
                           const std::function<void(std::ostream&)>& write) {
  write_atomically(target, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw Error(target.string() + ": cannot open for writing (missing folder or no permission?)");
    write(out);
    out.close();  // close() flushes; a failure there is a lost write too
    if (!out) throw Error(target.string() + ": write failed (disk full?)");
  });
}

}  // namespace mrid
