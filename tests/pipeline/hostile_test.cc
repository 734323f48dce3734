// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Decoder hardening: every prefix of a valid file, every flipped byte, and
// headers that lie about sizes: always an error (truncated, corrupt or bad
// input), never a crash, a hang, an undetected change or a huge allocation.
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>

#include "pipeline/format/bytes.h"
#include "pipeline/format/container.h"
#include "pipeline/mcw.h"
#include "tests/test_util.h"

namespace mcw {
namespace {

// A small real file: 20 frames of the bundled sample.
std::vector<uint8_t> SmallFile(Sequence* original) {
  auto in = OpenSequence(test::SamplePath("fox.pc2"));
  EXPECT_TRUE(in.ok());
  auto all = ReadAll(**in);
  EXPECT_TRUE(all.ok());
  *original = std::move(*all);
  original->frame_count = 20;
  original->positions.resize(size_t(20) * original->vertex_count * 3);
  auto r = MakeMemoryReader(*original);
  EncodeOptions o;
  o.target_value = 2.0;
  o.gof = 8;
  auto bytes = EncodeToMemory(*r, o);
  EXPECT_TRUE(bytes.ok());
  return *bytes;
}

// Decodes everything; the error, or OK with the frames in *out.
Status DecodeAll(const std::vector<uint8_t>& bytes, std::vector<float>* out) {
  DecodeOptions d;
  d.threads = 1;
  auto r = OpenMcwBytes(bytes, d);
  if (!r.ok()) return r.status();
  auto s = ReadAll(**r);
  if (!s.ok()) return s.status();
  *out = std::move(s->positions);
  return Status::Ok();
}

bool IsDataError(const Status& s) {
  return s.code() == StatusCode::kTruncated || s.code() == StatusCode::kCorrupt ||
         s.code() == StatusCode::kBadInput;
}

TEST(Hostile, EveryPrefixIsAnErrorNotACrash) {
  Sequence original;
  const auto bytes = SmallFile(&original);
  ASSERT_LT(bytes.size(), 20000u);
  std::vector<float> out;
  ASSERT_TRUE(DecodeAll(bytes, &out).ok());
  for (size_t len = 0; len < bytes.size(); ++len) {
    std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + len);
    Status s = DecodeAll(cut, &out);
    ASSERT_FALSE(s.ok()) << "prefix of " << len << " bytes decoded";
    ASSERT_TRUE(IsDataError(s)) << len << ": " << s.ToString();
  }
}

TEST(Hostile, EveryFlippedByteIsDetected) {
  Sequence original;
  const auto bytes = SmallFile(&original);
  std::vector<float> good;
  ASSERT_TRUE(DecodeAll(bytes, &good).ok());
  for (size_t i = 0; i < bytes.size(); ++i) {
    std::vector<uint8_t> bad = bytes;
    bad[i] ^= 0xFF;
    std::vector<float> out;
    Status s = DecodeAll(bad, &out);
    ASSERT_FALSE(s.ok()) << "flipping byte " << i << " went undetected";
    ASSERT_TRUE(IsDataError(s)) << i << ": " << s.ToString();
  }
}

TEST(Hostile, HeaderSizesAreCheckedBeforeAllocating) {
  Sequence original;
  auto bytes = SmallFile(&original);
  // Rewrite the header chunk with a huge vertex count and a valid CRC.
  FileHeader h;
  const uint64_t len = uint64_t(bytes[12]) | uint64_t(bytes[13]) << 8;
  ASSERT_TRUE(ParseHeader(bytes.data() + 20, len, &h).ok());
  h.config.vertices = kMaxVertices;
  std::vector<uint8_t> forged(kMcwSignature, kMcwSignature + 8);
  AppendChunk(&forged, kChunkHeader, SerializeHeader(h));
  forged.insert(forged.end(), bytes.begin() + 8 + 16 + len, bytes.end());
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<float> out;
  Status s = DecodeAll(forged, &out);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(s.code(), StatusCode::kCorrupt) << s.ToString();
  EXPECT_NE(s.message().find("impossible"), std::string::npos) << s.message();
  EXPECT_LT(secs, 1.0);
  // A 100-byte file is never more than an error, whatever it says.
  std::vector<uint8_t> tiny(forged.begin(), forged.begin() + std::min<size_t>(100, forged.size()));
  EXPECT_FALSE(DecodeAll(tiny, &out).ok());
}

// A varint is at most 64 bits: its 10th byte holds bit 63 only (spec
// section 1); anything above it is refused, not dropped.
TEST(Hostile, VarintBeyondSixtyFourBitsIsRefused) {
  std::vector<uint8_t> max(9, 0xff);
  max.push_back(0x01);  // 2^64 - 1
  ByteReader ok(max.data(), max.size());
  EXPECT_EQ(ok.Var(), ~uint64_t(0));
  EXPECT_TRUE(ok.ok());
  for (uint8_t last : {0x02, 0x40, 0x7f}) {
    std::vector<uint8_t> v(9, 0x80);
    v.push_back(last);
    ByteReader r(v.data(), v.size());
    r.Var();
    EXPECT_FALSE(r.ok()) << int(last);
  }
}

}  // namespace
}  // namespace mcw
