#include "core/heap.h"

// A C library header first: it defines __GLIBC__, which the test below
// needs (a precompiled header used to provide it; without one the policy
// was silently left out).
#include <cstdint>
#include <cstdlib>

// The sanitizers bring allocators of their own.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define MRID_HEAP_REPLACED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define MRID_HEAP_REPLACED 1
#endif
#endif

#if defined(__GLIBC__) && !defined(MRID_HEAP_REPLACED)
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace mrid {

#if defined(__GLIBC__) && !defined(MRID_HEAP_REPLACED)
namespace {
constexpr std::size_t kHuge = std::size_t{2} << 20;

// Held for the process's life; volatile, so the allocations are not elided.
void* volatile kept_below_boundary = nullptr;
void* volatile kept_in_worker = nullptr;

// The heap's top chunk: from its header to the heap's end (sbrk(0)); its
// size is mallinfo2's keepcost.
struct Top {
  std::uintptr_t header, end;
};
Top heap_top() {
  const auto end = reinterpret_cast<std::uintptr_t>(sbrk(0));
  return {end - mallinfo2().keepcost, end};
}

// The top's whole 2 MiB pages, offered to transparent huge pages (advice
// only: one fault per 2 MiB where the kernel's THP mode is `madvise` or
// `always`, nothing changes where it is `never`).
void advise_top() {
  const Top top = heap_top();
  const auto from = (top.header + kHuge - 1) & ~(kHuge - 1);
  if (top.end > from) madvise(reinterpret_cast<void*>(from), top.end - from, MADV_HUGEPAGE);
}

// What is cut from the top first is the stretch below its next 2 MiB
// boundary, which cannot be a huge page (other allocations share those
// 2 MiB). That stretch is kept allocated and never touched (it costs
// address space, not memory), so that the top starts on the boundary.
// glibc serves a request from its caches or bins before the top when a
// free block fits (the start-up's are small; a batch parent's may be
// megabytes), so a stretch under 64 KiB is taken to the boundary after
// (3 % of start-ups; a test of this once met a 4.9 KiB stretch that a free
// block served instead), and a filler that came from elsewhere is kept too
// (a free block less for the rest to reuse) and the top tried again, a few
// times.
void* skip_to_boundary() {
  void* filler = nullptr;
  for (int attempt = 0; attempt < 4; ++attempt) {
    const Top top = heap_top();
    auto boundary = (top.header + kHuge - 1) & ~(kHuge - 1);
    if (boundary - top.header < (std::size_t{64} << 10)) boundary += kHuge;
    if (boundary + kHuge > top.end) return filler;  // no whole huge page left to gain
    // A chunk of boundary − header bytes (8 of header, 16-byte steps): the
    // top then starts on the boundary.
    void* block = std::malloc(boundary - top.header - 16);
    if (!block) return filler;
    filler = block;
    if (reinterpret_cast<std::uintptr_t>(block) == top.header + 16) return filler;
  }
  return filler;
}
}  // namespace
#endif

void prepare_heap() {
#if defined(__GLIBC__) && !defined(MRID_HEAP_REPLACED)
  // The fitter allocates and frees n-sized buffers on every Ceres evaluation;
  // glibc would mmap and unmap each one (page faults were ~20 % of a fit's
  // CPU). Keep freed memory in the heap instead.
  // glibc before 2.35 refuses thresholds above 32 MiB (HEAP_MAX_SIZE / 2).
  const bool wide = mallopt(M_MMAP_THRESHOLD, 256 << 20) == 1;
  if (!wide) mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  // What is left are first touches: a campaign's fit and tables touch ~10 MB
  // of fresh heap, ~2 600 page faults of 4 KiB at ~6 µs each on the
  // paravirtualised machines mrid is measured on (~15 % of a batch
  // campaign's CPU; every batch worker is a fresh fork and faults them all
  // again). So the heap's first 32 MiB are offered to transparent huge
  // pages (one fault per 2 MiB where the kernel's THP mode is `madvise` or
  // `always`; nothing changes where it is `never`) — what glibc's own
  // glibc.malloc.hugetlb=1 tunable does for all of the heap, which only the
  // environment can set. The heap grows 32 MiB at a time beyond that, in 4 KiB
  // pages (a campaign of the bench fixture's size touches ~10 MB).
  constexpr std::size_t kPad = std::size_t{32} << 20;
  mallopt(M_TOP_PAD, static_cast<int>(kPad));
  // Threads allocate from this heap too, not from arenas of their own (each
  // a fresh 64 MiB mapping faulted 4 KiB at a time). They then share one
  // lock: --model auto on fixtures/real, 2 threads allocating in every
  // evaluation, took the same time with it (5.9 s).
  mallopt(M_ARENA_MAX, 1);
  // A block larger than whatever the start-up left free in the heap makes
  // glibc extend the heap now; freed, it is the heap's top, from which later
  // allocations are cut, and its whole 2 MiB pages are advised.
  void* block = std::malloc(wide ? kPad : kPad - (std::size_t{1} << 20));  // below the threshold
  if (!block) return;
  std::free(block);
  advise_top();
  // The start-up's allocations share the first 2 MiB: up to 2 MiB in 4 KiB
  // faults were used first (185 of `mrid tables`' 300).
  kept_below_boundary = skip_to_boundary();
#endif
}

void start_worker_heap() {
#if defined(__GLIBC__) && !defined(MRID_HEAP_REPLACED)
  // Where the parent's heap grew past its advised part, that part is a
  // mapping of its own, without the advice: advised here.
  advise_top();
  kept_in_worker = skip_to_boundary();
#endif
}

}  // namespace mrid
