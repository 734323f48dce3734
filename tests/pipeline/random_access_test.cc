// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Random access through one open reader: whatever the order of the reads
// (the decoder's GOF cache, the key frames it keeps, its preferred batch
// reads), every frame is the frame of a full decode; and an archive written
// to a cache file through WriteSequence is byte for byte the full decode.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "pipeline/mcw.h"
#include "tests/test_util.h"

namespace mcw {
namespace {

struct Encoded {
  std::unique_ptr<FrameReader> in;
  std::vector<uint8_t> bytes;
  Sequence all;  // the full decode, whole GOFs straight into the output
};

Encoded EncodeFox(uint32_t gof, EncodeOptions o = {}) {
  Encoded e;
  auto r = OpenSequence(test::SamplePath("fox.pc2"));
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  e.in = std::move(*r);
  o.gof = gof;
  auto bytes = EncodeToMemory(*e.in, o);
  EXPECT_TRUE(bytes.ok()) << bytes.status().ToString();
  e.bytes = std::move(*bytes);
  auto full = OpenMcwBytes(e.bytes);
  EXPECT_TRUE(full.ok());
  auto all = ReadAll(**full);
  EXPECT_TRUE(all.ok());
  e.all = std::move(*all);
  return e;
}

TEST(RandomAccess, ReadsInAnyOrderOnOneReaderEqualTheFullDecode) {
  const Encoded e = EncodeFox(16);
  const uint32_t F = e.all.frame_count;
  const size_t lanes = size_t(e.all.vertex_count) * 3;
  for (int threads : {1, 2, 3}) {
    DecodeOptions d;
    d.threads = threads;
    auto reader = OpenMcwBytes(e.bytes, d);
    ASSERT_TRUE(reader.ok());
    std::mt19937 rng(7 + threads);
    std::vector<float> out;
    for (int i = 0; i < 300; ++i) {
      // Mostly single frames (a seek), some ranges of up to five GOFs.
      const uint32_t a = rng() % F;
      const uint32_t n = i % 4 == 3 ? 1 + rng() % std::min<uint32_t>(80, F - a) : 1;
      out.assign(n * lanes, -1.f);
      ASSERT_TRUE((*reader)->ReadFrames(a, n, out.data()).ok());
      ASSERT_EQ(0, std::memcmp(out.data(), e.all.frame(a), out.size() * 4))
          << "frames " << a << ":" << a + n << ", threads " << threads << ", read " << i;
    }
  }
}

// Partial reads (DecodeOptions::partial_reads: single frames and short
// ranges within a GOF, decoded from the coefficients they need alone, the
// same GOF read again too) equal the full decode, for every lifting scheme, some level counts and
// GOF lengths (fox's last GOF is short), and with a correction layer (decoded whole).
TEST(RandomAccess, PartialReadsDecodingPartOfAGofEqualTheFullDecode) {
  struct Config {
    Scheme scheme;
    uint32_t levels, gof;
    TargetKind target;
  };
  for (const Config& c :
       {Config{Scheme::k42, 0, 16, TargetKind::kKg}, Config{Scheme::k22, 0, 13, TargetKind::kKg},
        Config{Scheme::k20, 0, 16, TargetKind::kKg}, Config{Scheme::k42, 2, 9, TargetKind::kKg},
        Config{Scheme::k22, 1, 7, TargetKind::kKg},
        Config{Scheme::k42, 0, 32, TargetKind::kMaxError}}) {
    EncodeOptions o;
    o.scheme = c.scheme;
    o.levels = c.levels;
    o.target = c.target;
    if (c.target == TargetKind::kMaxError) o.target_value = 0.002;
    const Encoded e = EncodeFox(c.gof, o);
    const uint32_t F = e.all.frame_count;
    const size_t lanes = size_t(e.all.vertex_count) * 3;
    DecodeOptions d;
    d.partial_reads = true;
    auto reader = OpenMcwBytes(e.bytes, d);
    ASSERT_TRUE(reader.ok());
    std::vector<float> out;
    uint32_t last = 0;
    for (uint32_t i = 0; i < 2 * F; ++i) {
      // Stepping 2T + 1 frames: another GOF than the last read's; every
      // fourth read is one frame on from the last, mostly in its GOF.
      const uint32_t a = i % 4 == 3 ? std::min(F - 1, last + 1) : (1 + i * (2 * c.gof + 1)) % F;
      last = a;
      const uint32_t n = i % 5 == 4 ? std::min<uint32_t>(3, F - a) : 1;
      out.assign(n * lanes, -1.f);
      ASSERT_TRUE((*reader)->ReadFrames(a, n, out.data()).ok());
      ASSERT_EQ(0, std::memcmp(out.data(), e.all.frame(a), out.size() * 4))
          << "frames " << a << ":" << a + n << ", scheme " << int(c.scheme) << ", levels "
          << c.levels << ", gof " << c.gof;
    }
  }
}

// A read that fails on a damaged key frame leaves the key frames the reader
// keeps as they were: GOF 3's chunk is damaged, so a read of GOF 2 (which
// needs key frames 2 and 3) fails; GOF 1, read again once out of the GOF
// cache, still needs key frame 2 and must get it whole, not an empty one
// taken for "no next GOF".
TEST(RandomAccess, AFailedReadKeepsTheKeyFramesItTook) {
  const Encoded e = EncodeFox(8);
  const uint32_t F = e.all.frame_count;
  const size_t lanes = size_t(e.all.vertex_count) * 3;
  auto info = ReadInfoBytes(e.bytes);
  ASSERT_TRUE(info.ok());
  ASSERT_GE(info->gofs.size(), 5u);
  std::vector<uint8_t> bad = e.bytes;
  bad[info->gofs[3].offset + 40] ^= 0x10;  // caught by the chunk's CRC
  for (int threads : {1, 2}) {
    DecodeOptions d;
    d.threads = threads;
    auto reader = OpenMcwBytes(bad, d);
    ASSERT_TRUE(reader.ok());
    std::vector<float> out(8 * lanes);
    auto read = [&](uint32_t gof) { return (*reader)->ReadFrames(8 * gof, 8, out.data()); };
    auto same = [&](uint32_t gof) {
      return std::memcmp(out.data(), e.all.frame(8 * gof), out.size() * 4) == 0;
    };
    ASSERT_TRUE(read(1).ok());
    EXPECT_EQ(read(2).code(), StatusCode::kCorrupt);
    // Out of the cache: other GOFs read in between.
    for (uint32_t g : {0u, 4u, 0u}) {
      if (8 * g + 8 > F) continue;
      ASSERT_TRUE(read(g).ok()) << "GOF " << g;
      EXPECT_TRUE(same(g)) << "GOF " << g << " at " << threads << " threads";
    }
    ASSERT_TRUE(read(1).ok());
    EXPECT_TRUE(same(1)) << "GOF 1 read again at " << threads << " threads";
    EXPECT_EQ(read(2).code(), StatusCode::kCorrupt);
  }
}

TEST(RandomAccess, PreferredReadsAreWholeGofBatchesAndEqualTheFullDecode) {
  const Encoded e = EncodeFox(16);
  const uint32_t F = e.all.frame_count;
  const size_t lanes = size_t(e.all.vertex_count) * 3;
  for (int threads : {1, 2}) {
    DecodeOptions d;
    d.threads = threads;
    auto reader = OpenMcwBytes(e.bytes, d);
    ASSERT_TRUE(reader.ok());
    const uint32_t chunk = (*reader)->preferred_frames_per_read();
    ASSERT_GT(chunk, 0u);
    EXPECT_EQ(chunk % 16, 0u) << chunk;
    EXPECT_EQ(chunk, threads == 1 ? 16u : 16u * 2 * uint32_t(threads));
    std::vector<float> out(size_t(chunk) * lanes);
    for (uint32_t f = 0; f < F; f += chunk) {
      const uint32_t n = std::min(chunk, F - f);
      ASSERT_TRUE((*reader)->ReadFrames(f, n, out.data()).ok());
      ASSERT_EQ(0, std::memcmp(out.data(), e.all.frame(f), size_t(n) * lanes * 4)) << f;
    }
  }
}

TEST(RandomAccess, WrittenCacheEqualsTheFullDecode) {
  const Encoded e = EncodeFox(32);
  test::TempDir dir;
  for (const char* name : {"a.pc2", "a.mdd"}) {
    DecodeOptions d;
    d.threads = 2;
    auto reader = OpenMcwBytes(e.bytes, d);
    ASSERT_TRUE(reader.ok());
    WriteOptions w;
    w.overwrite = true;
    ASSERT_TRUE(WriteSequence(**reader, dir / name, w).ok());
    auto full = MakeMemoryReader(e.all);
    ASSERT_TRUE(WriteSequence(*full, dir / (std::string("want-") + name), w).ok());
    EXPECT_EQ(test::ReadBytes(dir / name), test::ReadBytes(dir / (std::string("want-") + name)))
        << name;
    EXPECT_EQ(test::ReadBytes(dir / "a.obj"), test::ReadBytes(dir / "want-a.obj")) << name;
  }
}

}  // namespace
}  // namespace mcw
