#include "core/isolated.h"

#include "core/child_reply.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <new>
#include <fstream>

#if defined(__SANITIZE_ADDRESS__)
#define MRID_ISOLATED_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define MRID_ISOLATED_ASAN 1
#endif
#endif
#ifdef MRID_ISOLATED_ASAN
#include <sanitizer/common_interface_defs.h>
#endif

namespace mrid {
namespace {

using namespace child_reply;

// Address space the process has mapped now (first field of /proc/self/statm, in pages).
std::size_t mapped_bytes() {
  std::ifstream statm("/proc/self/statm");
  std::size_t pages = 0;
  statm >> pages;
  return pages * static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
}

void limit_memory(std::size_t extra_bytes) {
#ifdef MRID_ISOLATED_ASAN
  (void)extra_bytes;
#else
  if (extra_bytes == 0) return;
  const rlim_t limit = static_cast<rlim_t>(mapped_bytes() + extra_bytes);
  rlimit current{};
  if (::getrlimit(RLIMIT_AS, &current) == 0 && current.rlim_cur < limit) return;  // already tighter
  const rlimit wanted{limit, current.rlim_max < limit ? current.rlim_max : limit};
  ::setrlimit(RLIMIT_AS, &wanted);
#endif
}

// Crash handlers inherited from the parent (a sanitizer's, libFuzzer's) would
// report the child's crash as the parent's own and, under libFuzzer, save it
// as a finding; the child should simply die and let the parent judge.
void prepare_child(std::size_t memory_limit_bytes) {
  limit_memory(memory_limit_bytes);
  for (int s : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) ::signal(s, SIG_DFL);
#ifdef MRID_ISOLATED_ASAN
  __sanitizer_set_death_callback(nullptr);
#endif
  const int devnull = ::open("/dev/null", O_WRONLY);
  if (devnull >= 0) {
    ::dup2(devnull, STDERR_FILENO);
    ::close(devnull);
  }
}

[[noreturn]] void run_child(int fd, const std::function<std::string()>& work,
                            std::size_t memory_limit_bytes) {
  prepare_child(memory_limit_bytes);
  std::string payload;
  const char status = child_reply::run(work, payload);
  if (status == kOutOfMemory) payload.clear();
  // The status byte, then the payload's length, so the parent can size its
  // buffer once instead of growing it page fault by page fault.
  const std::uint64_t length = payload.size();
  write_all_or_exit(fd, &status, 1);
  write_all_or_exit(fd, reinterpret_cast<const char*>(&length), sizeof length);
  write_all_or_exit(fd, payload.data(), payload.size());
  // _exit, not exit: exit would run the parent's atexit handlers and flush
  // copies of its stdio buffers a second time.
  ::_exit(0);
}

constexpr size_t kHeaderBytes = 1 + sizeof(std::uint64_t);

// Reserves room for the whole reply once its header has arrived.
void reserve_for_reply(std::string& out) {
  std::uint64_t length = 0;
  std::memcpy(&length, out.data() + 1, sizeof length);
  constexpr std::uint64_t kSaneReplyBytes = std::uint64_t{1} << 36;  // 64 GiB
  if (length < kSaneReplyBytes) out.reserve(kHeaderBytes + length);
}

// Reads until end of file; false if the deadline passed first.
bool read_until_eof(int fd, std::chrono::steady_clock::time_point deadline, std::string& out) {
  char buffer[1 << 16];
  bool reserved = false;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return false;
    pollfd p{fd, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(left.count()) + 1);
    if (ready < 0 && errno == EINTR) continue;
    if (ready == 0) continue;
    if (ready < 0) return true;  // judged by how the child ended
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (n <= 0) return true;
    out.append(buffer, static_cast<size_t>(n));
    if (!reserved && out.size() >= kHeaderBytes) {
      reserve_for_reply(out);
      reserved = true;
    }
  }
}

IsolatedOutcome judge(int status, std::string received) {
  IsolatedOutcome out;
  if (WIFSIGNALED(status)) {
    out.kind = IsolatedOutcome::Kind::crashed;
    out.signal = WTERMSIG(status);
  } else if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || received.size() < kHeaderBytes) {
    out.kind = IsolatedOutcome::Kind::crashed;
    out.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  } else {
    out.kind = received[0] == kReturned       ? IsolatedOutcome::Kind::ok
               : received[0] == kOutOfMemory ? IsolatedOutcome::Kind::out_of_memory
                                             : IsolatedOutcome::Kind::error;
    received.erase(0, kHeaderBytes);  // in place: no second buffer of the reply's size
    out.payload = std::move(received);
  }
  return out;
}

IsolatedOutcome not_started(const char* what) {
  IsolatedOutcome out;
  out.kind = IsolatedOutcome::Kind::not_started;
  out.payload = std::string(what) + ": " + std::strerror(errno);
  return out;
}

}  // namespace

IsolatedOutcome run_isolated(const std::function<std::string()>& work,
                             std::chrono::milliseconds time_limit, std::size_t memory_limit_bytes) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) return not_started("cannot create a pipe");
  std::fflush(nullptr);  // or the child's copies of unflushed output could appear twice
  const pid_t pid = ::fork();
  if (pid < 0) {
    const IsolatedOutcome failed = not_started("cannot start a reader process");
    ::close(fds[0]);
    ::close(fds[1]);
    return failed;
  }
  if (pid == 0) {
    ::close(fds[0]);
    run_child(fds[1], work, memory_limit_bytes);
  }
  ::close(fds[1]);
  std::string received;
  const bool finished =
      read_until_eof(fds[0], std::chrono::steady_clock::now() + time_limit, received);
  ::close(fds[0]);
  if (!finished) ::kill(pid, SIGKILL);
  const int status = child_reply::wait_for_exit(pid);
  if (!finished) {
    IsolatedOutcome out;
    out.kind = IsolatedOutcome::Kind::timed_out;
    return out;
  }
  return judge(status, std::move(received));
}

std::string signal_name(int signal) {
  const char* abbrev = ::sigabbrev_np(signal);
  return abbrev ? std::string("SIG") + abbrev : "signal " + std::to_string(signal);
}

}  // namespace mrid
