#include "core/atomic_file.h"

#include <atomic>
#include <fstream>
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

void write_atomically(const std::filesystem::path& target,
                      const std::function<void(const std::filesystem::path&)>& write) {
  const auto tmp = temporary_path_for(target);
  try {
    write(tmp);
    std::error_code ec;
    std::filesystem::rename(tmp, target, ec);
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
