// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The parallel pipeline: same bytes whatever the thread count, frames in
// order, a bound on GOFs in flight, and cancellation.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "pipeline/heap.h"
#include "pipeline/mcw.h"
#include "pipeline/pool.h"
#include "tests/test_util.h"

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define MCW_CLANG_ASAN 1
#endif
#endif

namespace mcw {
namespace {

std::unique_ptr<FrameReader> Sample() {
  auto r = OpenSequence(test::SamplePath("fox.pc2"));
  EXPECT_TRUE(r.ok());
  return std::move(*r);
}

// The heap's mappings from /proc/self/smaps: [begin, end) and whether the
// kernel was asked for huge pages there (VmFlags "hg").
struct HeapMapping {
  uintptr_t begin = 0, end = 0;
  bool huge = false;
};
std::vector<HeapMapping> HeapMappings() {
  std::vector<HeapMapping> out;
  std::ifstream smaps("/proc/self/smaps");
  std::string line;
  bool in_heap = false;
  while (std::getline(smaps, line)) {
    if (line.rfind("VmFlags:", 0) == 0) {
      if (in_heap) out.back().huge = (line + " ").find(" hg ") != std::string::npos;
      continue;
    }
    const size_t dash = line.find('-'), space = line.find(' ');
    if (dash == std::string::npos || space == std::string::npos || dash > space)
      continue;  // a "Key: value" line
    in_heap = line.size() >= 6 && line.compare(line.size() - 6, 6, "[heap]") == 0;
    if (in_heap) {
      HeapMapping m;
      m.begin = std::stoull(line.substr(0, dash), nullptr, 16);
      m.end = std::stoull(line.substr(dash + 1, space - dash - 1), nullptr, 16);
      out.push_back(m);
    }
  }
  return out;
}

// KeepBuffersAllocated (what mcw and mcwd run first): at least 100 MiB of
// the heap marked for huge pages, and a worker thread's allocation served
// from that one heap (not from an arena of its own, on 4 KiB pages).
TEST(Parallel, ProgramsBuffersComeFromOneHeapOnHugePages) {
  if (!std::filesystem::exists("/sys/kernel/mm/transparent_hugepage/enabled"))
    GTEST_SKIP() << "no THP in this kernel";
#if defined(__SANITIZE_ADDRESS__) || defined(MCW_CLANG_ASAN)
  // AddressSanitizer replaces malloc: glibc's heap, which KeepBuffersAllocated
  // sets up, is not the one the programs use in this build (the Release
  // build runs this test).
  GTEST_SKIP() << "AddressSanitizer build: malloc is not glibc's";
#endif
  KeepBuffersAllocated();
  uint64_t huge_bytes = 0;
  for (const HeapMapping& m : HeapMappings())
    if (m.huge) huge_bytes += m.end - m.begin;
  EXPECT_GE(huge_bytes, uint64_t(100) << 20);
  uintptr_t from_thread = 0;
  std::thread([&] {
    void* volatile p = std::malloc(1000);
    from_thread = reinterpret_cast<uintptr_t>(p);
    std::free(p);
  }).join();
  bool in_heap = false;
  for (const HeapMapping& m : HeapMappings())
    in_heap = in_heap || (from_thread >= m.begin && from_thread < m.end);
  EXPECT_TRUE(in_heap) << std::hex << from_thread;
}

TEST(Parallel, SameBytesWhateverTheThreadCount) {
  auto in = Sample();
  for (TargetKind t : {TargetKind::kKg, TargetKind::kBpvf, TargetKind::kMaxError}) {
    std::vector<uint8_t> first;
    for (int threads : {1, 2, 3, 8}) {
      EncodeOptions o;
      o.target = t;
      o.target_value = t == TargetKind::kKg ? 0.5 : (t == TargetKind::kBpvf ? 3.0 : 0.01);
      o.gof = 16;  // 30 GOFs: plenty to reorder
      o.threads = threads;
      auto bytes = EncodeToMemory(*in, o);
      ASSERT_TRUE(bytes.ok()) << bytes.status().ToString();
      if (first.empty())
        first = *bytes;
      else
        EXPECT_EQ(*bytes, first) << TargetKindName(t) << " with " << threads << " threads";
    }
  }
}

// A GOF's body holds its buffer across a nested parallel loop, during which
// the waiting thread may run another GOF's body: each must still have its own.
TEST(Parallel, PoolGivesEveryConcurrentUserItsOwnBuffer) {
  BufferPool pool;
  std::atomic<int> clobbered{0};
  tbb::task_arena arena(4);
  arena.execute([&] {
    tbb::parallel_for(0, 256, [&](int id) {
      ScopedBuffer buf(&pool, 1000);
      std::fill(buf.data(), buf.data() + buf.size(), id);
      tbb::parallel_for(0, 64, [&](int) {
        volatile int sink = 0;
        for (int k = 0; k < 2000; ++k) sink = sink + k;
      });
      for (size_t i = 0; i < buf.size(); ++i)
        if (buf[i] != id) ++clobbered;
    });
  });
  EXPECT_EQ(clobbered.load(), 0);
  // Buffers come back for reuse: a Get after the loop allocates nothing new.
  Buffer b = pool.Get();
  EXPECT_GE(b.capacity(), 1000u);
  const int32_t* p = b.data();
  pool.Put(std::move(b));
  EXPECT_EQ(GetBuffer(&pool, 500).data(), p);
}

TEST(Parallel, DecodedFramesComeInOrderWhateverTheThreadCount) {
  auto in = Sample();
  EncodeOptions o;
  o.gof = 8;
  auto bytes = EncodeToMemory(*in, o);
  ASSERT_TRUE(bytes.ok());
  std::vector<float> reference;
  for (int threads : {1, 2, 5}) {
    DecodeOptions d;
    d.threads = threads;
    auto dec = OpenMcwBytes(*bytes, d);
    ASSERT_TRUE(dec.ok());
    auto seq = ReadAll(**dec);
    ASSERT_TRUE(seq.ok());
    if (reference.empty()) {
      reference = seq->positions;
    } else {
      ASSERT_EQ(seq->positions.size(), reference.size());
      EXPECT_EQ(0, std::memcmp(seq->positions.data(), reference.data(), reference.size() * 4))
          << threads;
    }
    // Frame by frame, as a streaming writer reads, gives the same.
    auto dec2 = OpenMcwBytes(*bytes, d);
    ASSERT_TRUE(dec2.ok());
    std::vector<float> frame(size_t(in->vertex_count()) * 3);
    for (uint32_t f = 0; f < in->frame_count(); f += 37) {
      ASSERT_TRUE((*dec2)->ReadFrames(f, 1, frame.data()).ok());
      EXPECT_EQ(0,
                std::memcmp(frame.data(), &reference[size_t(f) * frame.size()], frame.size() * 4))
          << f;
    }
  }
}

TEST(Parallel, GofsInFlightStayWithinTheBound) {
  auto in = Sample();
  for (uint32_t bound : {1u, 2u, 5u}) {
    EncodeOptions o;
    o.gof = 8;
    o.threads = 4;
    o.max_gofs_in_flight = bound;
    EncodeStats st;
    auto bytes = EncodeToMemory(*in, o, &st);
    ASSERT_TRUE(bytes.ok());
    EXPECT_LE(st.peak_gofs_in_flight, bound);
    EXPECT_GE(st.peak_gofs_in_flight, 1u);
  }
}

TEST(Parallel, CancellationStopsWithoutOutput) {
  auto in = Sample();
  std::atomic<bool> cancel{false};
  EncodeOptions o;
  o.gof = 8;
  o.threads = 2;
  o.cancel = &cancel;
  o.progress = [&](const Progress& p) {
    if (p.gofs_done == 3) cancel = true;
  };
  test::TempDir dir;
  auto st = EncodeToFile(*in, dir / "x.mcw", o);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.status().code(), StatusCode::kUnavailable);
  EXPECT_TRUE(dir.List().empty()) << "a cancelled encode leaves nothing";
}

}  // namespace
}  // namespace mcw
