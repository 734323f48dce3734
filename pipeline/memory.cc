// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Process-wide allocator settings for the programs (see mcw.h).
#include <malloc.h>

#include "pipeline/mcw.h"

namespace mcw {

void KeepBuffersAllocated() {
  mallopt(M_MMAP_THRESHOLD, 64 << 20);   // allocations below this come from the heap...
  mallopt(M_TRIM_THRESHOLD, 256 << 20);  // ...which keeps this much free memory at its top
}

}  // namespace mcw
