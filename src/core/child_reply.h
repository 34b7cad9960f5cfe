// What a forked child sends its parent: a status byte, then the payload.
// Shared by core/isolated (the .mat readers) and core/process_pool (batch
// campaigns).
#pragma once
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <exception>
#include <functional>
#include <new>
#include <string>

namespace mrid::child_reply {

constexpr char kReturned = 'R';
constexpr char kThrew = 'T';
constexpr char kOutOfMemory = 'M';
constexpr int kWriteFailed = 120;  // the child's exit status when its parent stopped listening

// Runs `work`; its result (or its exception's message) goes to `payload`.
inline char run(const std::function<std::string()>& work, std::string& payload) {
  try {
    payload = work();
    return kReturned;
  } catch (const std::bad_alloc&) {
    payload = "out of memory";
    return kOutOfMemory;
  } catch (const std::exception& e) {
    payload = e.what();
  } catch (...) {
    payload = "unknown exception";
  }
  return kThrew;
}

inline void write_all_or_exit(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) ::_exit(kWriteFailed);
    data += n;
    size -= static_cast<std::size_t>(n);
  }
}

// The child's wait status, once it has ended (waitpid, retried when a signal
// interrupts it).
inline int wait_for_exit(pid_t pid) {
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return status;
}

}  // namespace mrid::child_reply
