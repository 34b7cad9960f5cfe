// run_isolated: the child process the .mat readers run in. Each outcome the
// parent can see is produced on purpose here, with work whose result is known.
#include <catch2/catch.hpp>
#include <unistd.h>

#include <chrono>
#include <map>
#include <signal.h>
#include <csignal>
#include <stdexcept>
#include <new>
#include <thread>
#include <vector>

#include "core/error.h"
#include "core/isolated.h"
#include "core/process_pool.h"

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

// ------------------------------------------------------------ run_process_pool

namespace {
volatile std::sig_atomic_t g_usr1 = 0;
extern "C" void on_usr1(int) { g_usr1 = 1; }
}  // namespace

TEST_CASE("run_process_pool returns each task's result, its exception or how it died", "[core][pool]") {
  std::map<std::size_t, mrid::TaskEnd> ends;
  mrid::ProcessPoolOptions o;
  o.jobs = 2;
  // 200 kB is beyond a pipe's 64 kB: the parent must read while children write.
  const std::string big(200000, 'x');
  mrid::run_process_pool(
      5, o,
      [&](std::size_t i) -> std::string {
        if (i == 1) throw mrid::Error("campaign 1: no runs");
        if (i == 2) std::raise(SIGKILL);  // a crash no handler can intercept
        if (i == 3) ::_exit(9);
        return i == 4 ? big : "task " + std::to_string(i);
      },
      [&](std::size_t i, const mrid::TaskEnd& end) { ends[i] = end; });
  REQUIRE(ends.size() == 5);
  CHECK(ends[0].returned);
  CHECK(ends[0].payload == "task 0");
  CHECK_FALSE(ends[1].returned);
  CHECK(ends[1].payload == "campaign 1: no runs");
  CHECK_FALSE(ends[2].returned);
  CHECK(ends[2].signal == SIGKILL);
  CHECK_FALSE(ends[3].returned);
  CHECK(ends[3].exit_status == 9);
  CHECK(ends[4].returned);
  CHECK(ends[4].payload == big);
}

TEST_CASE("run_process_pool starts no task after a stop and passes the stop on to running ones", "[core][pool]") {
  // Installed in the parent, so each child has it from its first instruction.
  struct sigaction sa {}, old {};
  sa.sa_handler = on_usr1;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGUSR1, &sa, &old);
  std::vector<std::size_t> order;
  std::map<std::size_t, std::string> payloads;
  mrid::ProcessPoolOptions o;
  o.jobs = 2;
  o.stop = [&] { return !order.empty(); };  // stop once the first task is done
  o.forward_signal = SIGUSR1;
  mrid::run_process_pool(
      6, o,
      [](std::size_t i) -> std::string {
        if (i == 0) return "quick";
        // Waits for the forwarded signal (a minute at most, so a failing
        // test ends).
        for (int k = 0; k < 6000 && !g_usr1; ++k) std::this_thread::sleep_for(std::chrono::milliseconds(10));
        return g_usr1 ? "stopped" : "never told";
      },
      [&](std::size_t i, const mrid::TaskEnd& end) {
        order.push_back(i);
        payloads[i] = end.payload;
      });
  sigaction(SIGUSR1, &old, nullptr);
  CHECK(order == std::vector<std::size_t>{0, 1});
  CHECK(payloads[0] == "quick");
  CHECK(payloads[1] == "stopped");
}
