// Runs work that calls into a library mrid cannot trust with hostile input in
// a child process. matio and HDF5 crash on some corrupt .mat files (found by
// fuzz/fuzz_mat: a SEGV in H5F__accum_read, heap overreads in
// H5O__attr_open_by_name); in a child such a crash becomes an outcome the
// caller turns into an error naming the file, and cannot take the whole run,
// or the memory of a batch holding other campaigns' results, down with it.
#pragma once
#include <chrono>
#include <cstddef>
#include <functional>
#include <string>

namespace mrid {

struct IsolatedOutcome {
  enum class Kind {
    ok,         // work returned; `payload` is what it returned
    error,      // work threw; `payload` is the exception's what()
    crashed,    // the child died: `signal` (0 if it exited) or `exit_status`
    timed_out,  // the child was still running at the deadline and was killed
    out_of_memory,  // work threw std::bad_alloc (see memory_limit_bytes)
    not_started,  // no pipe or no fork; `payload` says why
  };
  Kind kind = Kind::ok;
  std::string payload;
  int signal = 0;
  int exit_status = 0;
};

// Forks, runs `work` in the child and returns its result to the parent
// through a pipe. The child's stderr goes to /dev/null: whatever a library
// prints while failing is summarised by the caller's one message instead.
// Not for concurrent use with other threads that fork; the caller serialises.
// In a multithreaded parent the child starts with only this thread: should
// another thread have held a lock the child then needs, the child hangs, the
// time limit ends it, and the caller sees `timed_out` instead of a deadlock.
//
// `memory_limit_bytes` (0: none) caps how much address space the child may
// add to what it inherits (RLIMIT_AS), so a corrupt size field cannot make it
// take the machine's memory: allocations beyond fail inside the child. Not
// applied under AddressSanitizer, whose shadow memory needs terabytes of
// address space.
IsolatedOutcome run_isolated(const std::function<std::string()>& work,
                             std::chrono::milliseconds time_limit,
                             std::size_t memory_limit_bytes = 0);

// "SIGSEGV", "SIGABRT", … (or "signal N").
std::string signal_name(int signal);

}  // namespace mrid
