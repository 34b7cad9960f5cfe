// core/heap: the policy mrid's main sets. What it promises is checked in the
// process's own memory map: large blocks come from the heap (not mappings of
// their own, faulted anew after every free), freed memory is reused, and the
// heap is advised for transparent huge pages.
#include <catch2/catch.hpp>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "core/heap.h"

namespace {

struct Mapping {
  std::string name, flags;
};

// The /proc/self/smaps entry holding `address`.
Mapping mapping_of(const void* address) {
  const auto a = reinterpret_cast<std::uintptr_t>(address);
  std::ifstream smaps("/proc/self/smaps");
  std::string line;
  bool inside = false;
  Mapping m;
  while (std::getline(smaps, line)) {
    std::uintptr_t lo = 0, hi = 0;
    char dash = 0;
    std::istringstream head(line);
    if (head >> std::hex >> lo >> dash >> hi && dash == '-') {
      if (inside) return m;
      inside = lo <= a && a < hi;
      if (inside) {
        std::string perms, offset, device, inode;
        head >> perms >> offset >> device >> inode;
        std::getline(head >> std::ws, m.name);
      }
    } else if (inside && line.rfind("VmFlags:", 0) == 0) {
      m.flags = line.substr(8);
    }
  }
  return m;
}

std::string thp_mode() {
  std::ifstream f("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string s;
  std::getline(f, s);
  return s;
}

}  // namespace

TEST_CASE("prepare_heap: large blocks from the heap, reused after free, advised for huge pages", "[core][heap]") {
#if !defined(__GLIBC__)
  WARN("the allocator is not glibc's: prepare_heap does nothing");
#else
  mrid::prepare_heap();
  // A sanitizer's or a preloaded allocator does not cut small blocks from
  // glibc's [heap] (and prepare_heap leaves it alone).
  void* small = std::malloc(64);
  const bool glibc_heap = mapping_of(small).name == "[heap]";
  std::free(small);
  if (!glibc_heap) {
    WARN("the allocator is not glibc's main heap here: prepare_heap does nothing");
    return;
  }
  // What is cut from the heap's top after prepare_heap lies in the advised
  // part, not in the 4 KiB pages below its first 2 MiB boundary (up to 2
  // MiB of them were used first: 185 of `mrid tables`' 300 page faults).
  // 256 KiB: larger than the start-up's freed blocks, so from the top.
  void* next = std::malloc(std::size_t{256} << 10);
  REQUIRE(next);
  const std::string mode = thp_mode();
  const bool thp = mode.find("[never]") == std::string::npos && !mode.empty();
  if (thp) CHECK(mapping_of(next).flags.find(" hg") != std::string::npos);
  std::free(next);
  // 8 MiB: above glibc's default mmap threshold (128 KiB, at most 32 MiB
  // when it adapts), below the 32 MiB the heap was grown by.
  constexpr std::size_t kBlock = std::size_t{8} << 20;
  void* first = std::malloc(kBlock);
  REQUIRE(first);
  // Its last byte: the heap's first 2 MiB boundary may lie inside the block.
  const Mapping m = mapping_of(static_cast<char*>(first) + kBlock - 1);
  CHECK(m.name == "[heap]");
  if (thp) CHECK(m.flags.find(" hg") != std::string::npos);
  else WARN("transparent huge pages are off here (" << mode << "): no advice to check");
  std::free(first);
  // Kept for reuse: glibc's default would have unmapped an mmapped block, or
  // trimmed the heap's top (128 KiB threshold) past a heap block.
  CHECK(mapping_of(static_cast<char*>(first) + kBlock - 1).name == "[heap]");
  // A batch worker (a fork) starts cutting on a 2 MiB page of its own: the
  // next block from the top begins just past a boundary (its header on it).
  mrid::start_worker_heap();
  void* worker = std::malloc(std::size_t{256} << 10);
  REQUIRE(worker);
  CHECK(reinterpret_cast<std::uintptr_t>(worker) % (std::uintptr_t{2} << 20) == 16);
  std::free(worker);
#endif
}
