// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// PC2 and MDD: round trips, header fields, real files.
#include <gtest/gtest.h>

#include <cstring>

#include "io/io.h"
#include "tests/test_util.h"

namespace mcw {
namespace {

using test::TempDir;

void ExpectSameFrames(const Sequence& a, const Sequence& b) {
  ASSERT_EQ(a.vertex_count, b.vertex_count);
  ASSERT_EQ(a.frame_count, b.frame_count);
  ASSERT_EQ(a.positions.size(), b.positions.size());
  EXPECT_EQ(0, std::memcmp(a.positions.data(), b.positions.data(), a.positions.size() * 4));
}

TEST(Pc2, RoundTripKeepsHeaderAndFrames) {
  TempDir dir;
  Sequence s = test::MakeWaveSequence(5, 7);
  s.info.format = SourceFormat::kPc2;
  s.info.pc2_start_frame = 12.5f;
  s.info.pc2_sample_rate = 0.5f;
  auto reader = MakeMemoryReader(s);
  ASSERT_TRUE(WriteSequence(*reader, dir / "a.pc2").ok());
  // The mesh travels beside the cache.
  ASSERT_TRUE(test::ReadBytes(dir / "a.obj").size() > 0);
  auto back = OpenSequence(dir / "a.pc2");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ((*back)->info().pc2_start_frame, 12.5f);
  EXPECT_EQ((*back)->info().pc2_sample_rate, 0.5f);
  ASSERT_TRUE((*back)->has_mesh());
  EXPECT_EQ((*back)->mesh(), s.mesh);
  auto seq = ReadAll(**back);
  ASSERT_TRUE(seq.ok());
  ExpectSameFrames(s, *seq);
}

TEST(Pc2, StreamsArbitraryFrameRanges) {
  TempDir dir;
  Sequence s = test::MakeWaveSequence(4, 20);
  auto reader = MakeMemoryReader(s);
  WriteOptions w;
  w.frames_per_read = 3;  // chunked writing must not change the result
  ASSERT_TRUE(WriteSequence(*reader, dir / "a.pc2", w).ok());
  auto back = OpenSequence(dir / "a.pc2");
  ASSERT_TRUE(back.ok());
  std::vector<float> buf(size_t(5) * s.vertex_count * 3);
  ASSERT_TRUE((*back)->ReadFrames(13, 5, buf.data()).ok());
  EXPECT_EQ(0, std::memcmp(buf.data(), s.frame(13), buf.size() * 4));
  EXPECT_FALSE((*back)->ReadFrames(18, 5, buf.data()).ok());
}

TEST(Mdd, RoundTripKeepsFrameTimes) {
  TempDir dir;
  Sequence s = test::MakeWaveSequence(6, 9);
  s.info.format = SourceFormat::kMdd;
  for (uint32_t f = 0; f < 9; ++f) s.info.mdd_times.push_back(0.25f * f + 1.f);
  auto reader = MakeMemoryReader(s);
  ASSERT_TRUE(WriteSequence(*reader, dir / "a.mdd").ok());
  auto back = OpenSequence(dir / "a.mdd");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ((*back)->info().mdd_times, s.info.mdd_times);
  EXPECT_DOUBLE_EQ((*back)->info().frame_rate, 4.0);
  EXPECT_TRUE((*back)->warnings().empty());
  auto seq = ReadAll(**back);
  ASSERT_TRUE(seq.ok());
  ExpectSameFrames(s, *seq);
}

TEST(Mdd, IsBigEndianOnDisk) {
  TempDir dir;
  Sequence s = test::MakeWaveSequence(2, 1);
  s.positions[0] = 1.0f;  // 0x3f800000
  auto reader = MakeMemoryReader(s);
  ASSERT_TRUE(WriteSequence(*reader, dir / "a.mdd").ok());
  std::string b = test::ReadBytes(dir / "a.mdd");
  ASSERT_EQ(b.size(), 8u + 4u + 4u * 12u);
  EXPECT_EQ(b.substr(0, 8), std::string("\0\0\0\1\0\0\0\4", 8));
  EXPECT_EQ(b.substr(12, 4), std::string("\x3f\x80\0\0", 4));
}

TEST(Mdd, OldBlenderExportWithExtraRestFrameIsAcceptedWithWarning) {
  TempDir dir;
  Sequence s = test::MakeWaveSequence(3, 4);
  auto reader = MakeMemoryReader(s);
  ASSERT_TRUE(WriteSequence(*reader, dir / "a.mdd").ok());
  // Insert a rest-pose frame after the times, header unchanged.
  std::string b = test::ReadBytes(dir / "a.mdd");
  const size_t data = 8 + 4 * 4;
  std::string rest(9 * 12, '\0');
  b.insert(data, rest);
  test::WriteBytes(dir / "old.mdd", b);
  auto back = OpenMdd(dir / "old.mdd", {});
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ASSERT_EQ((*back)->warnings().size(), 1u);
  EXPECT_NE((*back)->warnings()[0].find("old Blender"), std::string::npos);
  auto seq = ReadAll(**back);
  ASSERT_TRUE(seq.ok());
  ExpectSameFrames(s, *seq);
}

TEST(RealData, CowPc2ToMddToPc2IsBitExact) {
  MCW_REQUIRE_DATA();
  TempDir dir;
  auto in = OpenSequence(test::DataPath("cow.pc2"));
  ASSERT_TRUE(in.ok()) << in.status().ToString();
  EXPECT_EQ((*in)->vertex_count(), 2904u);
  EXPECT_EQ((*in)->frame_count(), 204u);
  ASSERT_TRUE((*in)->has_mesh());  // cow.obj beside it
  ASSERT_TRUE(WriteSequence(**in, dir / "cow.mdd").ok());
  auto mdd = OpenSequence(dir / "cow.mdd");
  ASSERT_TRUE(mdd.ok());
  ASSERT_TRUE(WriteSequence(**mdd, dir / "cow.pc2").ok());
  EXPECT_EQ(test::ReadBytes(dir / "cow.pc2"), test::ReadBytes(test::DataPath("cow.pc2")));
}

TEST(RealData, EveryPc2ReadsWithItsMesh) {
  MCW_REQUIRE_DATA();
  for (const char* name : {"cow", "horse-gallop", "samba", "soldier-walk", "robot-dance", "fox"}) {
    auto in = OpenSequence(test::DataPath(std::string(name) + ".pc2"));
    ASSERT_TRUE(in.ok()) << name << ": " << in.status().ToString();
    ASSERT_TRUE((*in)->has_mesh()) << name;
    EXPECT_TRUE(ValidateMesh((*in)->mesh(), name).ok());
    std::vector<float> last(size_t((*in)->vertex_count()) * 3);
    EXPECT_TRUE((*in)->ReadFrames((*in)->frame_count() - 1, 1, last.data()).ok()) << name;
  }
}

}  // namespace
}  // namespace mcw
