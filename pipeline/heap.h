// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Process set-up for programs that run the codec (mcw, mcwd, the benchmarks,
// the Python module): not codec API, and not for libraries, since it sets
// process-wide malloc options.
#pragma once

namespace mcw {

// Keeps freed buffers of up to 64 MiB in the heap instead of returning them
// to the kernel, on one arena for every thread, and grows the heap once on
// huge pages. Every GOF allocates and frees several n x 3V int buffers;
// without this each is a fresh mmap whose pages are faulted in and zeroed
// again (measured 17% of a 1-thread samba encode). Call it once, at the start
// of main, before any thread is started; the codec's results do not depend
// on it.
void KeepBuffersAllocated();

}  // namespace mcw
