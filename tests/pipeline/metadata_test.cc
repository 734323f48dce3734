// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The metadata chunk: every file records the encoder's version, and a reader
// skips chunks of types it does not know (checked, not trusted) between the
// connectivity and the first GOF, so a later version can add some.
#include <gtest/gtest.h>

#include <cstring>

#include "pipeline/format/bytes.h"
#include "pipeline/format/container.h"
#include "pipeline/format/crc32c.h"
#include "pipeline/mcw.h"
#include "tests/test_util.h"

namespace mcw {
namespace {

std::vector<uint8_t> WaveFile() {
  Sequence s = test::MakeWaveSequence(40, 12);
  auto r = MakeMemoryReader(s);
  EncodeOptions o;
  o.gof = 4;
  o.threads = 1;
  auto bytes = EncodeToMemory(*r, o);
  EXPECT_TRUE(bytes.ok()) << bytes.status().ToString();
  return bytes.ok() ? *bytes : std::vector<uint8_t>();
}

struct ChunkAt {
  size_t offset = 0, length = 0;  // of the payload's chunk: type field to CRC end
  uint32_t type = 0;
};

// The chunks after the signature, walked by their framing.
std::vector<ChunkAt> Chunks(const std::vector<uint8_t>& f) {
  std::vector<ChunkAt> out;
  size_t at = 8;
  while (at + kChunkFraming <= f.size() - kFooterSize) {
    ChunkAt c;
    c.offset = at;
    std::memcpy(&c.type, f.data() + at, 4);
    uint64_t len = 0;
    std::memcpy(&len, f.data() + at + 4, 8);
    c.length = kChunkFraming + len;
    out.push_back(c);
    at += c.length;
  }
  return out;
}

void SetCrc(std::vector<uint8_t>* f, const ChunkAt& c) {
  const uint32_t crc = Crc32c(f->data() + c.offset, c.length - 4);
  for (int i = 0; i < 4; ++i) (*f)[c.offset + c.length - 4 + i] = uint8_t(crc >> (8 * i));
}

TEST(Metadata, VersionIsTheProjectVersionAndEveryFileRecordsIt) {
  EXPECT_STREQ(Version(), MCW_PROJECT_VERSION);
  const auto f = WaveFile();
  const auto chunks = Chunks(f);
  ASSERT_GE(chunks.size(), 4u);
  EXPECT_EQ(chunks[0].type, kChunkHeader);
  EXPECT_EQ(chunks[1].type, kChunkConnectivity);
  EXPECT_EQ(chunks[2].type, kChunkMetadata) << "the metadata chunk follows the connectivity";
  auto info = ReadInfoBytes(f);
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_EQ(info->encoder, std::string("mcw ") + MCW_PROJECT_VERSION);
  ASSERT_EQ(info->metadata.size(), 1u);
  EXPECT_EQ(info->metadata[0].first, "encoder");
  // The header's share of the sizes includes the metadata chunk.
  EXPECT_EQ(info->sizes.header, chunks[0].offset + chunks[0].length + chunks[2].length);
}

TEST(Metadata, RoundTripsAnyPairs) {
  const Metadata m = {
      {"encoder", "mcw 9.9.9"}, {"shot", "sq010_sh0200"}, {"", ""}, {"utf8", "\xc3\xa9t\xc3\xa9"}};
  const auto bytes = SerializeMetadata(m);
  Metadata back;
  ASSERT_TRUE(ParseMetadata(bytes.data(), bytes.size(), &back).ok());
  EXPECT_EQ(back, m);
  // Cut anywhere, or with bytes after the last pair: an error.
  for (size_t n = 0; n < bytes.size(); ++n)
    EXPECT_FALSE(ParseMetadata(bytes.data(), n, &back).ok()) << n;
  auto longer = bytes;
  longer.push_back(0);
  EXPECT_FALSE(ParseMetadata(longer.data(), longer.size(), &back).ok());
}

TEST(Metadata, UnknownChunkTypesAreSkippedAndTheirCrcChecked) {
  const auto f = WaveFile();
  auto want = OpenMcwBytes(f);
  ASSERT_TRUE(want.ok());
  auto frames = ReadAll(**want);
  ASSERT_TRUE(frames.ok());
  // The metadata chunk becomes a chunk of a type no reader knows.
  const ChunkAt meta = Chunks(f)[2];
  auto g = f;
  const uint32_t future = FourCC('Z', 'Z', 'Z', 'Z');
  std::memcpy(g.data() + meta.offset, &future, 4);
  SetCrc(&g, meta);
  auto r = OpenMcwBytes(g);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  auto got = ReadAll(**r);
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(got->positions, frames->positions);
  auto info = ReadInfoBytes(g);
  ASSERT_TRUE(info.ok());
  EXPECT_TRUE(info->encoder.empty());
  EXPECT_TRUE(info->metadata.empty());
  // Skipped, but not trusted: a flipped byte in it is still corruption.
  g[meta.offset + kChunkFraming - 4 + 1] ^= 0x10;
  auto bad = OpenMcwBytes(g);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), StatusCode::kCorrupt) << bad.status().ToString();
}

// Version rules: a newer major is refused with a message that says so; any
// minor of this major is read (the minor lives in the metadata chunk).
TEST(Metadata, NewerMajorIsRefusedNewerMinorIsRead) {
  Sequence s = test::MakeWaveSequence(40, 12);
  auto r = MakeMemoryReader(s);
  EncodeOptions o;
  o.gof = 4;
  o.threads = 1;
  o.metadata = {{"format.minor", "7"}, {"future.key", "kept, not understood"}};
  auto f = EncodeToMemory(*r, o);
  ASSERT_TRUE(f.ok());
  auto info = ReadInfoBytes(*f);
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_EQ(info->format_version, 1u);
  EXPECT_EQ(info->format_minor, 7u);
  EXPECT_TRUE(OpenMcwBytes(*f).ok());
  // Major 3 (this reader reads 1 and 2): HEAD's first two bytes, the CRC
  // made right again.
  auto g = *f;
  const ChunkAt head = Chunks(g)[0];
  ASSERT_EQ(head.type, kChunkHeader);
  g[head.offset + kChunkFraming - 4] = 3;
  g[head.offset + kChunkFraming - 4 + 1] = 0;
  SetCrc(&g, head);
  auto bad = OpenMcwBytes(g);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), StatusCode::kBadInput);
  EXPECT_NE(bad.status().message().find("format version 3 is newer"), std::string::npos)
      << bad.status().ToString();
  // A file without the key is minor 0.
  auto plain = ReadInfoBytes(WaveFile());
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(plain->format_minor, 0u);
}

// The source's timing is repeated in the metadata, readable without the
// spec: frame rate where the source gives one, the PC2 start frame.
TEST(Metadata, FrameRateAndStartFrameAreRecorded) {
  Sequence s = test::MakeWaveSequence(40, 12);
  s.info.format = SourceFormat::kPc2;
  s.info.frame_rate = 24;
  s.info.pc2_start_frame = 101;
  auto r = MakeMemoryReader(s);
  EncodeOptions o;
  o.gof = 4;
  o.threads = 1;
  auto f = EncodeToMemory(*r, o);
  ASSERT_TRUE(f.ok());
  auto info = ReadInfoBytes(*f);
  ASSERT_TRUE(info.ok());
  const Metadata want = {{"encoder", std::string("mcw ") + Version()},
                         {"source.frame_rate", "24"},
                         {"source.start_frame", "101"}};
  EXPECT_EQ(info->metadata, want);
}

// A key has one value: the encoder refuses metadata that repeats one, or
// that sets a key it writes itself.
TEST(Metadata, RepeatedOrReservedKeysAreRefused) {
  Sequence s = test::MakeWaveSequence(40, 12);
  for (const Metadata& m :
       {Metadata{{"shot", "a"}, {"shot", "b"}}, Metadata{{"encoder", "other 1.0"}},
        Metadata{{"source.frame_rate", "25"}}}) {
    auto r = MakeMemoryReader(s);
    EncodeOptions o;
    o.gof = 4;
    o.threads = 1;
    o.metadata = m;
    auto f = EncodeToMemory(*r, o);
    ASSERT_FALSE(f.ok()) << m[0].first;
    EXPECT_EQ(f.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(f.status().message().find(m[0].first), std::string::npos) << f.status().ToString();
  }
}

// Spec section 15, items 2 and 4: only other chunk types may sit between
// CONN and the first GOF, and the GOFs and the index follow one another
// with nothing between them, so that every byte is under some CRC.
TEST(Metadata, EveryByteBelongsToAChunkInItsPlace) {
  const auto f = WaveFile();
  const auto chunks = Chunks(f);
  ASSERT_TRUE(OpenMcwBytes(f).ok());
  // The metadata chunk retyped as a GOF (CRC made right): refused.
  {
    auto g = f;
    const uint32_t gof = kChunkGof;
    std::memcpy(g.data() + chunks[2].offset, &gof, 4);
    SetCrc(&g, chunks[2]);
    auto r = OpenMcwBytes(g);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), StatusCode::kCorrupt) << r.status().ToString();
  }
  // A byte slipped in after GOF `at` (index and footer rewritten to match):
  // refused, between two GOFs and between the last GOF and the index.
  size_t first_gof = 0, index = 0;
  for (size_t i = 0; i < chunks.size(); ++i) {
    if (chunks[i].type == kChunkGof && !first_gof) first_gof = i;
    if (chunks[i].type == kChunkIndex) index = i;
  }
  ASSERT_GT(index, first_gof + 1) << "the wave file has several GOFs";
  for (size_t after : {first_gof, index - 1}) {
    const size_t cut = chunks[after].offset + chunks[after].length;
    std::vector<uint8_t> g(f.begin(), f.begin() + long(cut));
    g.push_back(0);
    std::vector<IndexEntry> entries;
    const ChunkAt& ix = chunks[index];
    ASSERT_TRUE(ParseIndex(f.data() + ix.offset + 12, ix.length - kChunkFraming, &entries).ok());
    for (IndexEntry& e : entries)
      if (e.offset >= cut) e.offset += 1;
    // The GOFs after the cut, then a new index and footer.
    g.insert(g.end(), f.begin() + long(cut), f.begin() + long(ix.offset));
    const uint64_t index_at = g.size();
    AppendChunk(&g, kChunkIndex, SerializeIndex(entries));
    const auto foot = MakeFooter(index_at);
    g.insert(g.end(), foot.begin(), foot.end());
    auto r = OpenMcwBytes(g);
    ASSERT_FALSE(r.ok()) << "a byte after chunk " << after;
    EXPECT_EQ(r.status().code(), StatusCode::kCorrupt) << r.status().ToString();
  }
}

}  // namespace
}  // namespace mcw
