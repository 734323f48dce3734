// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The parallel pipeline: same bytes whatever the thread count, frames in
// order, a bound on GOFs in flight, and cancellation.
#include <gtest/gtest.h>

#include <atomic>
#include <cstring>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "pipeline/mcw.h"
#include "pipeline/pool.h"
#include "tests/test_util.h"

namespace mcw {
namespace {

std::unique_ptr<FrameReader> Sample() {
  auto r = OpenSequence(test::SamplePath("fox.pc2"));
  EXPECT_TRUE(r.ok());
  return std::move(*r);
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
      if (first.empty()) first = *bytes;
      else EXPECT_EQ(*bytes, first) << TargetKindName(t) << " with " << threads << " threads";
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
      EXPECT_EQ(0, std::memcmp(seq->positions.data(), reference.data(), reference.size() * 4)) << threads;
    }
    // Frame by frame, as a streaming writer reads, gives the same.
    auto dec2 = OpenMcwBytes(*bytes, d);
    ASSERT_TRUE(dec2.ok());
    std::vector<float> frame(size_t(in->vertex_count()) * 3);
    for (uint32_t f = 0; f < in->frame_count(); f += 37) {
      ASSERT_TRUE((*dec2)->ReadFrames(f, 1, frame.data()).ok());
      EXPECT_EQ(0, std::memcmp(frame.data(), &reference[size_t(f) * frame.size()], frame.size() * 4)) << f;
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
