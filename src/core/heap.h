// The process heap's policy, set once at start-up (mrid's main): freed memory
// is kept for reuse, large blocks come from the heap too, and the heap's
// first 32 MiB are offered to the kernel's 2 MiB (transparent huge) pages.
#pragma once

namespace mrid {

// Call before any thread starts. A no-op where the allocator is not glibc's
// or is replaced (AddressSanitizer, ThreadSanitizer, MemorySanitizer).
void prepare_heap();

// In a forked worker, before it allocates: what it cuts from the heap next
// starts on a 2 MiB page of its own. The parent's pages are shared
// copy-on-write, and a huge page the parent has touched is split into 4 KiB
// faults when the worker writes to it (batch, fit + tables: 0.080 → 0.085 s
// of CPU per campaign once prepare_heap put the parent's allocations on huge
// pages).
void start_worker_heap();

}  // namespace mrid
