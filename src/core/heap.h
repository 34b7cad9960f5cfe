// The process heap's policy, set once at start-up (mrid's main): freed memory
// is kept for reuse, and the heap is grown in large steps that the kernel may
// back with 2 MiB pages.
#pragma once

namespace mrid {

// Call before any thread starts. A no-op where the allocator is not glibc's
// or is replaced (AddressSanitizer).
void prepare_heap();

}  // namespace mrid
