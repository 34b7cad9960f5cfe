// Independent tasks in forked child processes, a few at a time: what
// `mrid batch` runs its campaigns in.
//
// Why processes and not threads: a campaign reads its .mat files in a forked
// reader (core/isolated.h), and a fork taken while another thread runs may
// leave the child holding a lock that thread had — under AddressSanitizer
// the allocator's, which hung the reader until its time limit (seen in CI).
// A child of a single-threaded process cannot inherit a held lock. Each task
// also gets its own address space: a crash, or memory a fit never gives
// back, ends with its campaign.
#pragma once
#include <cstddef>
#include <functional>
#include <string>

namespace mrid {

// How one task's process ended.
struct TaskEnd {
  bool returned = false;  // the task returned normally; `payload` is its result
  std::string payload;    // the task's result, or its exception's message
  int signal = 0;         // the signal that killed the child (0: it exited)
  int exit_status = 0;    // its exit status when it did not return normally
};

struct ProcessPoolOptions {
  int jobs = 1;                   // children running at once (at least 1)
  std::function<bool()> stop;     // checked between tasks: true = start no more
  int forward_signal = 0;         // sent once to every running child when `stop` turns true
};

// Runs task(i) for i = 0 … count−1, each in a child forked from this process,
// and calls finished(i, end) in this process as each child ends (in the order
// they end). Call it from a single-threaded process (see above). The child
// keeps this process's stdout and stderr; it leaves by _exit, so it neither
// runs this process's atexit handlers nor flushes copies of its buffers.
void run_process_pool(std::size_t count, const ProcessPoolOptions& options,
                      const std::function<std::string(std::size_t)>& task,
                      const std::function<void(std::size_t, TaskEnd)>& finished);

}  // namespace mrid
