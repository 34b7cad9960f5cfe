// A minimal parallel loop over independent jobs (per-run fits, per-current
// steady loops): a shared counter hands out indices to a few threads.
#pragma once
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <sched.h>
#include <thread>
#include <vector>

namespace mrid {

// The cores this process may run on: its CPU affinity (what Slurm, taskset
// or a cgroup cpuset allow), not every core of the machine.
inline unsigned usable_cores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) return std::max(1, CPU_COUNT(&set));
  return std::max(1u, std::thread::hardware_concurrency());
}

// `requested` threads (0 = one per usable core), never more than there are jobs.
inline int thread_count(int requested, std::size_t jobs) {
  const unsigned hw = usable_cores();
  const unsigned n = requested > 0 ? static_cast<unsigned>(requested) : hw;
  return static_cast<int>(std::max<std::size_t>(1, std::min<std::size_t>(n, jobs)));
}

// Runs body(i) for i in [0, count) on `threads` threads, handing the indices
// out in increasing order (a job may wait for an earlier one: it has
// started); rethrows the first error.
template <typename F>
void parallel_for(std::size_t count, int threads, F body) {
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    for (std::size_t i; (i = next++) < count;) {
      try {
        body(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace mrid
