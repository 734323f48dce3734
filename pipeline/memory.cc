// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Process-wide allocator settings for the programs (see heap.h).
#include <malloc.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>

#include "kernels/kernels.h"
#include "pipeline/heap.h"

namespace mcw {
namespace {

// Grows the heap by `bytes` at once and marks the whole 2 MiB pages of the
// new part for transparent huge pages (THP in madvise mode): a short process
// (one `mcw decode`) faults its first buffers (connectivity, topology,
// coefficient coder, payloads) in one fault per 2 MiB instead of one per
// 4 KiB, as glibc's glibc.malloc.hugetlb=1 tunable would. The memory stays
// untouched until used (RSS grows only with use); where brk cannot grow or
// the kernel has no THP, nothing changes.
void GrowHeapOnHugePages(size_t bytes) {
  const uintptr_t before = reinterpret_cast<uintptr_t>(::sbrk(0));
  mallopt(M_TOP_PAD, int(bytes));  // the next heap growth takes `bytes` more...
  void* volatile p =
      std::malloc(1 << 20);       // ...which this one forces (volatile: not optimized away)
  mallopt(M_TOP_PAD, 128 << 10);  // glibc's default again
  std::free(p);                   // back to the top chunk, below the trim threshold: kept
  const uintptr_t after = reinterpret_cast<uintptr_t>(::sbrk(0));
  if (before != uintptr_t(-1) && after > before)
    kernels::AdviseHugePages(reinterpret_cast<void*>(before), after - before);
}

}  // namespace

void KeepBuffersAllocated() {
  mallopt(M_MMAP_THRESHOLD, 64 << 20);   // allocations below this come from the heap...
  mallopt(M_TRIM_THRESHOLD, 256 << 20);  // ...which keeps this much free memory at its top
  // One heap for every thread: the worker threads' buffers come from the
  // huge pages below too (each thread's own arena would be a fresh mmap on
  // 4 KiB pages). The codec mallocs little (buffers are pooled: a samba
  // encode makes 16,600 mallocs in 0.68 s of CPU), so one lock costs nothing
  // measurable.
  mallopt(M_ARENA_MAX, 1);
  GrowHeapOnHugePages(size_t(128) << 20);
}

}  // namespace mcw
