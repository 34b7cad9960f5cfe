#include "core/process_pool.h"

#include "core/child_reply.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <iostream>
#include <vector>

#include "core/error.h"
#include "core/heap.h"

namespace mrid {
namespace {

using namespace child_reply;

struct Child {
  std::size_t task = 0;
  pid_t pid = -1;
  int fd = -1;  // read end of the pipe the child answers on
  std::string received;
};

[[noreturn]] void run_child(int fd, std::size_t i, const std::function<std::string(std::size_t)>& task) {
  start_worker_heap();
  std::string payload;
  const char status = child_reply::run([&] { return task(i); }, payload);
  write_all_or_exit(fd, &status, 1);
  write_all_or_exit(fd, payload.data(), payload.size());
  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);
  ::_exit(0);
}

Child start(std::size_t i, const std::function<std::string(std::size_t)>& task) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) throw Error(std::string("cannot create a pipe: ") + std::strerror(errno));
  // Unflushed output would otherwise be written twice, once by each process.
  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int e = errno;
    ::close(fds[0]);
    ::close(fds[1]);
    throw Error(std::string("cannot start a worker process: ") + std::strerror(e));
  }
  if (pid == 0) {
    ::close(fds[0]);
    run_child(fds[1], i, task);
  }
  ::close(fds[1]);
  return Child{i, pid, fds[0], {}};
}

TaskEnd judge(const Child& c, int status) {
  TaskEnd end;
  if (WIFSIGNALED(status)) {
    end.signal = WTERMSIG(status);
  } else if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && !c.received.empty()) {
    end.returned = c.received[0] == kReturned;
    end.payload = c.received.substr(1);
  } else {
    end.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  return end;
}

// One read per readiness; true once the child has closed its end.
bool drain(Child& c) {
  char buffer[1 << 16];
  for (;;) {
    const ssize_t n = ::read(c.fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return true;  // end of file (or an error: judged by how the child ended)
    c.received.append(buffer, static_cast<std::size_t>(n));
    return false;
  }
}

}  // namespace

void run_process_pool(std::size_t count, const ProcessPoolOptions& options,
                      const std::function<std::string(std::size_t)>& task,
                      const std::function<void(std::size_t, TaskEnd)>& finished) {
  const std::size_t jobs = static_cast<std::size_t>(std::max(1, options.jobs));
  auto stopping = [&] { return options.stop && options.stop(); };
  std::vector<Child> running;
  std::size_t next = 0;
  bool forwarded = false;
  for (;;) {
    while (running.size() < jobs && next < count && !stopping()) running.push_back(start(next++, task));
    if (running.empty()) return;
    if (stopping() && !forwarded && options.forward_signal != 0) {
      for (const Child& c : running) ::kill(c.pid, options.forward_signal);
      forwarded = true;
    }
    std::vector<pollfd> polls;
    for (const Child& c : running) polls.push_back({c.fd, POLLIN, 0});
    // A bounded wait: a stop signal arriving just before poll is noticed
    // within the timeout instead of only when a child ends.
    const int ready = ::poll(polls.data(), polls.size(), 100);
    if (ready < 0 && errno != EINTR) throw Error(std::string("waiting for worker processes: ") + std::strerror(errno));
    for (std::size_t k = running.size(); k-- > 0;) {
      if (ready <= 0 || polls[k].revents == 0) continue;
      if (!drain(running[k])) continue;
      Child done = std::move(running[k]);
      running.erase(running.begin() + static_cast<std::ptrdiff_t>(k));
      ::close(done.fd);
      const TaskEnd end = judge(done, child_reply::wait_for_exit(done.pid));
      finished(done.task, end);
    }
  }
}

}  // namespace mrid
