// run_isolated: the child process the .mat readers run in. Each outcome the
// parent can see is produced on purpose here, with work whose result is known.
#include <catch2/catch.hpp>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <stdexcept>
#include <new>
#include <thread>
#include <vector>

#include "core/error.h"
#include "core/isolated.h"

using mrid::IsolatedOutcome;
using Kind = IsolatedOutcome::Kind;

namespace {
constexpr std::chrono::seconds kGenerous{60};
}

TEST_CASE("run_isolated returns the child's result, even when it is larger than a pipe holds",
          "[core][isolated]") {
  // 3 MB is far beyond Linux's 64 KB pipe buffer: the parent must read while
  // the child writes, or both would wait forever.
  std::string expected(3 << 20, '\0');
  for (size_t i = 0; i < expected.size(); ++i) expected[i] = static_cast<char>(i * 7919 % 251);
  const IsolatedOutcome r = mrid::run_isolated([&] { return expected; }, kGenerous);
  REQUIRE(r.kind == Kind::ok);
  CHECK(r.payload == expected);

  const IsolatedOutcome empty = mrid::run_isolated([] { return std::string(); }, kGenerous);
  CHECK(empty.kind == Kind::ok);
  CHECK(empty.payload.empty());
}

TEST_CASE("run_isolated passes back the message of an exception thrown in the child",
          "[core][isolated]") {
  const IsolatedOutcome r = mrid::run_isolated(
      []() -> std::string { throw mrid::Error("run.mat: no variable 'C1V'"); }, kGenerous);
  CHECK(r.kind == Kind::error);
  CHECK(r.payload == "run.mat: no variable 'C1V'");
}

TEST_CASE("run_isolated reports a child that crashes or exits without answering",
          "[core][isolated]") {
  SECTION("killed by a signal") {
    const IsolatedOutcome r = mrid::run_isolated(
        []() -> std::string {
          std::raise(SIGSEGV);
          return "unreachable";
        },
        kGenerous);
    CHECK(r.kind == Kind::crashed);
    CHECK(r.signal == SIGSEGV);
    CHECK(mrid::signal_name(r.signal) == "SIGSEGV");
  }
  SECTION("exits with a status of its own, as a sanitizer does after its report") {
    const IsolatedOutcome r = mrid::run_isolated(
        []() -> std::string {
          ::_exit(7);
        },
        kGenerous);
    CHECK(r.kind == Kind::crashed);
    CHECK(r.signal == 0);
    CHECK(r.exit_status == 7);
  }
  // The parent is unharmed: it goes on to run more work.
  CHECK(mrid::run_isolated([] { return std::string("next"); }, kGenerous).payload == "next");
}

TEST_CASE("run_isolated kills a child that outlives its time limit", "[core][isolated]") {
  const auto start = std::chrono::steady_clock::now();
  const IsolatedOutcome r = mrid::run_isolated(
      []() -> std::string {
        std::this_thread::sleep_for(std::chrono::minutes(5));
        return "too late";
      },
      std::chrono::milliseconds(200));
  CHECK(r.kind == Kind::timed_out);
  // Not a speed target: the point is that the call returns at all instead of
  // waiting the child's five minutes out; 60 s allows any loaded machine.
  CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(60));
}

TEST_CASE("run_isolated reports a child that runs out of memory", "[core][isolated]") {
  SECTION("work that throws std::bad_alloc") {
    const IsolatedOutcome r =
        mrid::run_isolated([]() -> std::string { throw std::bad_alloc(); }, kGenerous);
    CHECK(r.kind == Kind::out_of_memory);
  }
#if !defined(__SANITIZE_ADDRESS__)  // the limit is not applied under ASan (see isolated.h)
  SECTION("an allocation beyond the memory limit fails in the child, not in the parent") {
    const IsolatedOutcome r = mrid::run_isolated(
        []() -> std::string {
          std::vector<char> huge(std::size_t{4} << 30);  // 4 GiB against a 256 MiB limit
          return std::string(1, huge[12345]);
        },
        kGenerous, std::size_t{256} << 20);
    CHECK(r.kind == Kind::out_of_memory);
    // The parent's own allocations are unaffected.
    std::vector<char> fine(std::size_t{512} << 20, 1);
    CHECK(fine[12345] == 1);
  }
#endif
}

TEST_CASE("signal_name spells the usual crash signals", "[core][isolated]") {
  CHECK(mrid::signal_name(SIGABRT) == "SIGABRT");
  CHECK(mrid::signal_name(SIGBUS) == "SIGBUS");
  CHECK(mrid::signal_name(SIGKILL) == "SIGKILL");
}
