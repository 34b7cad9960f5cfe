// The process heap's policy, set once at start-up (mrid's main): freed memory
// is kept for reuse, large blocks come from the heap too, and the heap's
// first 32 MiB are offered to the kernel's 2 MiB (transparent huge) pages.
#pragma once

namespace mrid {

// Call before any thread starts. A no-op where the allocator is not glibc's
// or is replaced (AddressSanitizer, ThreadSanitizer, MemorySanitizer).
void prepare_heap();

}  // namespace mrid
