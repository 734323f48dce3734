// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The static attributes (issue #21): stored in the ATTR chunk, returned by
// the decoder, written back to OBJ; files without them keep their bytes.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <random>
#include <sstream>

#include "pipeline/entropy/attributes.h"
#include "pipeline/format/container.h"
#include "pipeline/format/crc32c.h"
#include "pipeline/mcw.h"
#include "tests/test_util.h"

namespace mcw {
namespace {

// The first 12 frames of the bundled fox with test attributes.
Sequence FoxWithAttributes() {
  auto in = OpenSequence(test::SamplePath("fox.pc2"));
  EXPECT_TRUE(in.ok());
  Sequence s = *ReadAll(**in);
  s.frame_count = 12;
  s.positions.resize(size_t(s.frame_count) * s.vertex_count * 3);
  test::AddTestAttributes(&s);
  return s;
}

std::vector<uint8_t> Encode(const Sequence& s, uint32_t attributes_bits = 0) {
  EncodeOptions o;
  o.threads = 1;
  o.attributes_bits = attributes_bits;
  auto r = MakeMemoryReader(s);
  auto bytes = EncodeToMemory(*r, o);
  EXPECT_TRUE(bytes.ok()) << bytes.status().ToString();
  return bytes.ok() ? *bytes : std::vector<uint8_t>();
}

struct Chunk {
  uint32_t type = 0;
  size_t offset = 0, length = 0;  // of the chunk, and its payload
};

std::vector<Chunk> Chunks(const std::vector<uint8_t>& f) {
  std::vector<Chunk> out;
  size_t at = 8;
  while (at + kChunkFraming <= f.size()) {
    Chunk c;
    std::memcpy(&c.type, f.data() + at, 4);
    uint64_t len;
    std::memcpy(&len, f.data() + at + 4, 8);
    if (len > f.size() - at - kChunkFraming) break;
    c.offset = at;
    c.length = size_t(len);
    out.push_back(c);
    if (c.type == kChunkIndex) break;
    at += kChunkFraming + len;
  }
  return out;
}

// Every chunk's bytes but META, ATTR, INDX (and so the offsets they move).
std::vector<uint8_t> CodecChunks(const std::vector<uint8_t>& f) {
  std::vector<uint8_t> out;
  for (const Chunk& c : Chunks(f)) {
    if (c.type == kChunkMetadata || c.type == kChunkAttributes || c.type == kChunkIndex) continue;
    out.insert(out.end(), f.begin() + c.offset, f.begin() + c.offset + kChunkFraming + c.length);
  }
  return out;
}

TEST(Attributes, LosslessRoundTripThroughTheArchiveIsBitExact) {
  const Sequence s = FoxWithAttributes();
  const auto bytes = Encode(s);
  auto r = OpenMcwBytes(bytes);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const MeshAttributes& a = (*r)->attributes();
  EXPECT_EQ(a.uv_corners, s.attributes.uv_corners);
  EXPECT_EQ(a.normal_corners, s.attributes.normal_corners);
  EXPECT_EQ(a.statements, s.attributes.statements);
  ASSERT_EQ(a.uvs.size(), s.attributes.uvs.size());
  ASSERT_EQ(a.normals.size(), s.attributes.normals.size());
  EXPECT_EQ(0, std::memcmp(a.uvs.data(), s.attributes.uvs.data(), a.uvs.size() * 4));
  EXPECT_EQ(0, std::memcmp(a.normals.data(), s.attributes.normals.data(), a.normals.size() * 4));
  // What info says about it.
  auto info = ReadInfoBytes(bytes);
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_EQ(info->format_minor, kAttributesFormatMinor);
  EXPECT_TRUE(info->has_attributes);
  EXPECT_EQ(info->uvs.values, s.vertex_count);
  EXPECT_EQ(info->uvs.corners, s.mesh.face_vertices.size());
  EXPECT_EQ(info->uvs.bits, 0u);
  EXPECT_EQ(info->normals.values, s.mesh.face_count());
  EXPECT_EQ(info->statements, 8u);
  EXPECT_EQ(info->statement_counts[size_t(MeshAttributes::Kind::kGroup)], 2u);
  EXPECT_GT(info->sizes.attributes, 0u);
  std::vector<Chunk> chunks = Chunks(bytes);
  uint64_t attr = 0;
  for (const Chunk& c : chunks)
    if (c.type == kChunkAttributes) attr = kChunkFraming + c.length;
  EXPECT_EQ(info->sizes.attributes, attr);
}

TEST(Attributes, QuantizedTablesStayWithinHalfTheirStatedStep) {
  const Sequence s = FoxWithAttributes();
  for (uint32_t bits : {8u, 12u, 16u}) {
    const auto bytes = Encode(s, bits);
    auto r = OpenMcwBytes(bytes);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    auto info = ReadInfoBytes(bytes);
    ASSERT_TRUE(info.ok());
    ASSERT_EQ(info->uvs.bits, bits);
    ASSERT_EQ(info->normals.bits, bits);
    const MeshAttributes& a = (*r)->attributes();
    EXPECT_EQ(a.uv_corners, s.attributes.uv_corners);
    EXPECT_EQ(a.normal_corners, s.attributes.normal_corners);
    EXPECT_EQ(a.statements, s.attributes.statements);
    auto check = [&](const std::vector<float>& got, const std::vector<float>& want, size_t dims,
                     const double* step) {
      ASSERT_EQ(got.size(), want.size());
      for (size_t i = 0; i < got.size(); ++i) {
        // Half a step, and the rounding of the result to float32.
        const double bound = step[i % dims] / 2 + std::abs(double(want[i])) * 0x1p-24 + 1e-30;
        ASSERT_LE(std::abs(double(got[i]) - double(want[i])), bound)
            << bits << " bits, value " << i;
      }
    };
    check(a.uvs, s.attributes.uvs, 2, info->uvs.step);
    check(a.normals, s.attributes.normals, 3, info->normals.step);
    // Fewer bits, fewer bytes than lossless.
    EXPECT_LT(info->sizes.attributes, ReadInfoBytes(Encode(s))->sizes.attributes) << bits;
  }
}

TEST(Attributes, AFileWithoutAttributesKeepsItsBytesAndOneWithThemOnlyAddsTheChunk) {
  Sequence s = FoxWithAttributes();
  const auto with = Encode(s);
  s.attributes = MeshAttributes();
  const auto without = Encode(s);
  // No ATTR chunk, no format.minor: format 1.0 as before.
  for (const Chunk& c : Chunks(without)) EXPECT_NE(c.type, kChunkAttributes);
  auto info = ReadInfoBytes(without);
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info->format_minor, 0u);
  EXPECT_FALSE(info->has_attributes);
  EXPECT_EQ(info->sizes.attributes, 0u);
  // The codec's chunks are the same bytes with and without.
  EXPECT_TRUE(CodecChunks(with) == CodecChunks(without));
  auto r = OpenMcwBytes(without);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE((*r)->attributes().empty());
}

TEST(Attributes, ObjFramesRoundTripThroughEncodeAndDecodeGiveTheSameFiles) {
  test::TempDir dir;
  const Sequence s = FoxWithAttributes();
  auto mem = MakeMemoryReader(s);
  ASSERT_TRUE(WriteSequence(*mem, dir / "src/").ok());
  auto src = OpenSequence(dir / "src");
  ASSERT_TRUE(src.ok()) << src.status().ToString();
  ASSERT_EQ((*src)->attributes(), s.attributes);
  EncodeOptions o;
  o.target = TargetKind::kLossless;
  ASSERT_TRUE(EncodeToFile(**src, dir / "a.mcw", o).ok());
  auto dec = OpenMcw(dir / "a.mcw");
  ASSERT_TRUE(dec.ok()) << dec.status().ToString();
  ASSERT_TRUE(WriteSequence(**dec, dir / "out/").ok());
  // Lossless positions and attributes: the decoded files are the source's, byte for byte.
  for (const std::string& name : s.info.frame_names.empty()
                                     ? std::vector<std::string>{"0001.obj", "0012.obj"}
                                     : s.info.frame_names) {
    EXPECT_EQ(test::ReadBytes(dir / ("out/" + name)), test::ReadBytes(dir / ("src/" + name)))
        << name;
  }
  // The mesh beside a decoded PC2 has them too.
  ASSERT_TRUE(WriteSequence(**dec, dir / "out.pc2").ok());
  auto mesh = ReadObj(dir / "out.obj");
  ASSERT_TRUE(mesh.ok()) << mesh.status().ToString();
  EXPECT_EQ(mesh->attributes, s.attributes);
}

// The ATTR payload of an encode of s.
std::vector<uint8_t> AttrPayload(const std::vector<uint8_t>& f) {
  for (const Chunk& c : Chunks(f)) {
    if (c.type == kChunkAttributes) {
      return std::vector<uint8_t>(f.begin() + c.offset + 12, f.begin() + c.offset + 12 + c.length);
    }
  }
  return {};
}

constexpr AttributeCoding kCodings[] = {AttributeCoding::kDelta, AttributeCoding::kPredicted};

TEST(Attributes, EveryCutOffOrDamagedPayloadIsRefused) {
  const Sequence s = FoxWithAttributes();
  for (AttributeCoding coding : kCodings) {
    SCOPED_TRACE(int(coding));
    const std::vector<uint8_t> payload =
        SerializeAttributes(s.mesh, s.attributes, 0, nullptr, coding);
    MeshAttributes a;
    AttributesLayout layout;
    ASSERT_TRUE(ParseAttributes(payload.data(), payload.size(), s.mesh, &a, &layout, coding).ok());
    EXPECT_EQ(a, s.attributes);
    // Cut off anywhere: refused as corrupt, never read past its end.
    for (size_t n = 0; n < payload.size(); ++n) {
      std::vector<uint8_t> cut(payload.begin(), payload.begin() + n);
      Status st = ParseAttributes(cut.data(), cut.size(), s.mesh, &a, &layout, coding);
      ASSERT_FALSE(st.ok()) << "cut at " << n;
      ASSERT_EQ(st.code(), StatusCode::kCorrupt) << st.ToString();
    }
    // A byte after the last table; unknown flags.
    std::vector<uint8_t> longer = payload;
    longer.push_back(0);
    EXPECT_NE(ParseAttributes(longer.data(), longer.size(), s.mesh, &a, &layout, coding)
                  .message()
                  .find("bytes after"),
              std::string::npos);
    std::vector<uint8_t> flags = payload;
    flags[0] |= 0x80;
    EXPECT_NE(ParseAttributes(flags.data(), flags.size(), s.mesh, &a, &layout, coding)
                  .message()
                  .find("unknown flags"),
              std::string::npos);
    // A damaged byte (every 7th): refused or decoded, never a crash or an
    // index past a table (what ParseAttributes returns is checked).
    for (size_t at = 0; at < payload.size(); at += 7) {
      std::vector<uint8_t> bad = payload;
      bad[at] ^= uint8_t(0x5A);
      if (ParseAttributes(bad.data(), bad.size(), s.mesh, &a, &layout, coding).ok()) {
        EXPECT_TRUE(ValidateAttributes(s.mesh, a, "decoded").ok()) << "byte " << at;
      }
    }
  }
}

TEST(Attributes, ACornerIndexOutOfRangeIsRefused) {
  Sequence s = FoxWithAttributes();
  MeshAttributes bad = s.attributes;
  bad.uv_corners[7] =
      uint32_t(bad.uvs.size() / 2);  // one past the table (SerializeAttributes does not check)
  // Only the delta coding can be made to carry it: SerializeAttributes needs
  // attributes that fit the mesh (its contract), and the predicted coding
  // looks values up by index while it writes (AddressSanitizer caught the
  // read past the table). Cut and corrupt ATR2 payloads have their own tests.
  for (AttributeCoding coding : {AttributeCoding::kDelta}) {
    const std::vector<uint8_t> payload = SerializeAttributes(s.mesh, bad, 0, nullptr, coding);
    MeshAttributes a;
    AttributesLayout layout;
    Status st = ParseAttributes(payload.data(), payload.size(), s.mesh, &a, &layout, coding);
    EXPECT_EQ(st.code(), StatusCode::kCorrupt);
    EXPECT_NE(st.message().find("UV: corner 7 uses value 290 of 290 (index out of range)"),
              std::string::npos)
        << st.message();
  }
  // The encoder refuses such attributes before writing anything.
  s.attributes = bad;
  auto r = MakeMemoryReader(s, "bad-source");
  auto bytes = EncodeToMemory(*r, EncodeOptions());
  ASSERT_FALSE(bytes.ok());
  EXPECT_NE(bytes.status().message().find("bad-source: a corner uses UV 290 of 290"),
            std::string::npos)
      << bytes.status().message();
}

// Random float bit patterns, NaNs (quiet, signalling, with payloads, of
// either sign), -0.0, infinities, subnormals and repeats among them.
float RandomFloat(std::mt19937& rng, const std::vector<float>& earlier) {
  const uint32_t special[] = {0x00000000u, 0x80000000u, 0x7F800000u, 0xFF800000u,
                              0x7FC00000u, 0xFFC00000u, 0x7F800001u, 0x7FC12345u,
                              0xFFBFFFFFu, 0x00000001u, 0x807FFFFFu, 0x3F800000u};
  switch (rng() % 8) {
    case 0:
      return std::bit_cast<float>(special[rng() % std::size(special)]);
    case 1:
      if (!earlier.empty()) return earlier[rng() % earlier.size()];
      [[fallthrough]];
    case 2:
      return std::bit_cast<float>(static_cast<uint32_t>(rng()));
    default:
      return std::uniform_real_distribution<float>(-1.0f, 1.0f)(rng);
  }
}

// A random mesh of triangles and polygons, and random tables over it: some
// values repeated whole, some unused, some corners without a value.
Sequence RandomAttributes(uint32_t seed) {
  std::mt19937 rng(seed);
  Sequence s = test::MakeWaveSequence(4 + seed % 5, 2);
  MeshAttributes& a = s.attributes;
  a = MeshAttributes();
  const size_t C = s.mesh.face_vertices.size();
  auto table = [&](size_t dims, std::vector<float>* values, std::vector<uint32_t>* corners) {
    const uint32_t n = 1 + rng() % (C + 8);
    for (uint32_t i = 0; i < n; ++i) {
      if (i > 0 && rng() % 4 == 0) {  // a whole earlier value again
        const size_t j = rng() % i;
        for (size_t d = 0; d < dims; ++d) values->push_back((*values)[j * dims + d]);
      } else {
        for (size_t d = 0; d < dims; ++d) values->push_back(RandomFloat(rng, *values));
      }
    }
    if (rng() % 6 == 0) return;  // values no corner uses
    for (size_t k = 0; k < C; ++k) {
      const uint32_t v = s.mesh.face_vertices[k];
      const uint32_t r = rng() % 10;
      corners->push_back(r == 0  ? MeshAttributes::kNone
                         : r < 4 ? (v < n ? v : 0)
                         : r < 6 && k > 0
                             ? (*corners)[k - 1] == MeshAttributes::kNone ? 0 : (*corners)[k - 1]
                             : uint32_t(rng() % n));
    }
  };
  if (seed % 7 != 1) table(2, &a.uvs, &a.uv_corners);
  if (seed % 7 != 2) table(3, &a.normals, &a.normal_corners);
  // Often one index per corner for both (a glTF source).
  if (seed % 3 == 0 && !a.uv_corners.empty() && !a.normals.empty()) {
    a.normal_corners = a.uv_corners;
    a.normals.resize(a.uvs.size() / 2 * 3, -0.0f);
  }
  if (seed % 5 == 0) a.statements = {{0, MeshAttributes::Kind::kGroup, "g"}};
  return s;
}

bool BitsEqual(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

TEST(Attributes, RandomTablesRoundTripBitForBitInBothCodings) {
  for (uint32_t seed = 0; seed < 60; ++seed) {
    const Sequence s = RandomAttributes(seed);
    ASSERT_TRUE(ValidateAttributes(s.mesh, s.attributes, "random").ok()) << seed;
    for (AttributeCoding coding : kCodings) {
      const auto payload = SerializeAttributes(s.mesh, s.attributes, 0, nullptr, coding);
      MeshAttributes a;
      AttributesLayout layout;
      Status st = ParseAttributes(payload.data(), payload.size(), s.mesh, &a, &layout, coding);
      ASSERT_TRUE(st.ok()) << seed << ": " << st.ToString();
      EXPECT_TRUE(BitsEqual(a.uvs, s.attributes.uvs)) << seed << " coding " << int(coding);
      EXPECT_TRUE(BitsEqual(a.normals, s.attributes.normals)) << seed << " coding " << int(coding);
      EXPECT_EQ(a.uv_corners, s.attributes.uv_corners) << seed;
      EXPECT_EQ(a.normal_corners, s.attributes.normal_corners) << seed;
      EXPECT_EQ(a.statements, s.attributes.statements) << seed;
    }
  }
}

TEST(Attributes, QuantizedTablesDecodeToTheSameFloatsInBothCodings) {
  for (uint32_t seed = 0; seed < 30; ++seed) {
    Sequence s = RandomAttributes(seed);
    // Finite values only: a quantized table's grid spans its box.
    for (std::vector<float>* t : {&s.attributes.uvs, &s.attributes.normals})
      for (float& x : *t)
        if (!std::isfinite(x) || std::abs(x) > 1e6f) x = 0.25f;
    for (uint32_t bits : {1u, 7u, 16u, 24u}) {
      MeshAttributes got[2];
      for (AttributeCoding coding : kCodings) {
        const auto payload = SerializeAttributes(s.mesh, s.attributes, bits, nullptr, coding);
        AttributesLayout layout;
        ASSERT_TRUE(ParseAttributes(payload.data(), payload.size(), s.mesh, &got[int(coding)],
                                    &layout, coding)
                        .ok())
            << seed;
      }
      EXPECT_TRUE(BitsEqual(got[0].uvs, got[1].uvs)) << seed << " " << bits;
      EXPECT_TRUE(BitsEqual(got[0].normals, got[1].normals)) << seed << " " << bits;
      EXPECT_EQ(got[1].uv_corners, s.attributes.uv_corners);
      EXPECT_EQ(got[1].normal_corners, s.attributes.normal_corners);
    }
  }
}

// The glTF assets' own tables: bit for bit back, and in fewer bytes than
// coding 0 wrote.
TEST(Attributes, RealGltfTablesRoundTripBitForBitInFewerBytes) {
  MCW_REQUIRE_DATA();
  for (const char* name : {"Soldier.glb", "RobotExpressive.glb", "Fox.glb"}) {
    auto in = OpenSequence(test::DataPath(std::string("gltf/") + name));
    ASSERT_TRUE(in.ok()) << name << ": " << in.status().ToString();
    const Mesh& mesh = (*in)->mesh();
    const MeshAttributes& want = (*in)->attributes();
    ASSERT_FALSE(want.normals.empty()) << name;
    size_t size[2] = {0, 0};
    for (AttributeCoding coding : kCodings) {
      const auto payload = SerializeAttributes(mesh, want, 0, nullptr, coding);
      size[int(coding)] = payload.size();
      MeshAttributes a;
      AttributesLayout layout;
      ASSERT_TRUE(ParseAttributes(payload.data(), payload.size(), mesh, &a, &layout, coding).ok());
      EXPECT_TRUE(BitsEqual(a.uvs, want.uvs)) << name;
      EXPECT_TRUE(BitsEqual(a.normals, want.normals)) << name;
      EXPECT_EQ(a.uv_corners, want.uv_corners) << name;
      EXPECT_EQ(a.normal_corners, want.normal_corners) << name;
      EXPECT_EQ(a.statements, want.statements) << name;
    }
    EXPECT_LT(size[1], size[0] * 3 / 4) << name << ": coding 1 saves less than a quarter";
  }
}

// The worked example of docs/format.md, section 5.5: a quad after `g side`
// and `usemtl red`, four UVs, one normal.
TEST(Attributes, TheSpecificationsExamplePayloadDecodes) {
  const std::vector<uint8_t> payload = {
      0x03, 0x02, 0x00, 0x02, 0x04, 0x73, 0x69, 0x64, 0x65, 0x00, 0x03, 0x03, 0x72, 0x65, 0x64,
      0x04, 0x00, 0x00, 0x05, 0x00, 0x54, 0xbe, 0x17, 0x00, 0x1f, 0x00, 0x14, 0xff, 0x9f, 0xff,
      0xf3, 0xd0, 0x00, 0x00, 0x34, 0x19, 0xad, 0x17, 0x00, 0x0e, 0x56, 0x1f, 0xff, 0xf9, 0xfa,
      0x48, 0x00, 0x12, 0x1b, 0x25, 0xb6, 0x7c, 0x00, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x06,
      0x00, 0x66, 0xb7, 0x48, 0x00, 0x00, 0x05, 0x00, 0x5f, 0xff, 0xc0, 0x00};
  Mesh quad;
  quad.vertex_count = 4;
  quad.face_vertices = {0, 1, 2, 3};
  quad.face_offsets = {0, 4};
  MeshAttributes want;
  want.uvs = {0, 0, 1, 0, 1, 1, 0, 1};
  want.uv_corners = {0, 1, 2, 3};
  want.normals = {0, 0, 1};
  want.normal_corners = {0, 0, 0, 0};
  want.statements = {{0, MeshAttributes::Kind::kGroup, "side"},
                     {0, MeshAttributes::Kind::kMaterial, "red"}};
  MeshAttributes a;
  AttributesLayout layout;
  Status st = ParseAttributes(payload.data(), payload.size(), quad, &a, &layout,
                              AttributeCoding::kPredicted);
  ASSERT_TRUE(st.ok()) << st.ToString();
  EXPECT_EQ(a, want);
  EXPECT_EQ(layout.uvs.values, 4u);
  EXPECT_EQ(layout.normals.corners, 4u);
  // And the encoder writes exactly these bytes.
  EXPECT_EQ(SerializeAttributes(quad, want, 0), payload);
  // corner_source 2 (unknown), or 1 in the UV table: refused.
  for (size_t at : {size_t(17), size_t(58)}) {
    std::vector<uint8_t> bad = payload;
    bad[at] = at == 17 ? 1 : 2;
    st = ParseAttributes(bad.data(), bad.size(), quad, &a, &layout, AttributeCoding::kPredicted);
    EXPECT_EQ(st.code(), StatusCode::kCorrupt) << at;
    EXPECT_NE(st.message().find("corner source"), std::string::npos) << st.message();
  }
}

// The file with its ATTR payload's byte `at` replaced (the CRC made again,
// so that the reader's own checks of the payload are what refuse it).
std::vector<uint8_t> DamageAttr(std::vector<uint8_t> f, size_t at, uint8_t value) {
  for (const Chunk& c : Chunks(f)) {
    if (c.type != kChunkAttributes) continue;
    f[c.offset + 12 + at] = value;
    const uint32_t crc = Crc32c(f.data() + c.offset, 12 + c.length);
    std::memcpy(f.data() + c.offset + 12 + c.length, &crc, 4);
  }
  return f;
}

TEST(Attributes, TheReaderNamesTheFileAndTheChunkOfADamagedPayload) {
  const auto bytes = Encode(FoxWithAttributes());
  const auto payload = AttrPayload(bytes);
  ASSERT_FALSE(payload.empty());
  // Flags with an unknown bit; the first statement of kind 9.
  for (auto [at, value, what] :
       {std::tuple<size_t, uint8_t, const char*>{0, 0x83, "unknown flags"},
        std::tuple<size_t, uint8_t, const char*>{3, 9, "of unknown kind"}}) {
    auto r = OpenMcwBytes(DamageAttr(bytes, at, value), {}, "shot.mcw");
    ASSERT_FALSE(r.ok()) << what;
    EXPECT_EQ(r.status().code(), StatusCode::kCorrupt);
    EXPECT_NE(r.status().message().find("shot.mcw: ATR2 chunk at byte "), std::string::npos)
        << r.status().message();
    EXPECT_NE(r.status().message().find(what), std::string::npos) << r.status().message();
  }
  // A damaged byte without a new CRC: the CRC check refuses it first.
  std::vector<uint8_t> crc = bytes;
  for (const Chunk& c : Chunks(crc))
    if (c.type == kChunkAttributes) crc[c.offset + 12 + c.length / 2] ^= 0x40;
  auto r = OpenMcwBytes(crc, {}, "shot.mcw");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kCorrupt);
}

// What a format 1.1 reader sees in a 1.2 file: a chunk type it does not
// know where ATR2 stands. It skips the chunk and decodes the same frames.
TEST(Attributes, AReaderThatDoesNotKnowTheAtr2TypeSkipsItAndDecodesTheSameFrames) {
  const auto bytes = Encode(FoxWithAttributes());
  std::vector<uint8_t> retyped = bytes;
  bool found = false;
  for (const Chunk& c : Chunks(retyped)) {
    if (c.type != kChunkAttributes) continue;
    found = true;
    const uint32_t unknown = FourCC('A', 'T', 'R', '9');
    std::memcpy(retyped.data() + c.offset, &unknown, 4);
    const uint32_t crc = Crc32c(retyped.data() + c.offset, 12 + c.length);
    std::memcpy(retyped.data() + c.offset + 12 + c.length, &crc, 4);
  }
  ASSERT_TRUE(found);
  auto with = OpenMcwBytes(bytes);
  auto without = OpenMcwBytes(retyped);
  ASSERT_TRUE(with.ok() && without.ok()) << without.status().ToString();
  EXPECT_FALSE((*with)->attributes().empty());
  EXPECT_TRUE((*without)->attributes().empty());
  auto a = ReadAll(**with), b = ReadAll(**without);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_TRUE(BitsEqual(a->positions, b->positions));
}

TEST(Attributes, AttributeBitsAreRangeCheckedAndNamedInTheSettings) {
  const Sequence s = FoxWithAttributes();
  EncodeOptions o;
  o.attributes_bits = 25;
  auto r = MakeMemoryReader(s);
  auto bytes = EncodeToMemory(*r, o);
  ASSERT_FALSE(bytes.ok());
  EXPECT_NE(bytes.status().message().find("attributes_bits must be in 0..24"), std::string::npos);
  EncodeOptions d;
  EXPECT_EQ(SettingsText(d, OpenOptions()).find("attributes_bits"), std::string::npos);
  d.attributes_bits = 12;
  EXPECT_NE(SettingsText(d, OpenOptions()).find(" attributes_bits=12 "), std::string::npos);
}

// The 1.1 coding (ATTR) is no longer written by the encoder, so its encoding
// side is pinned by the frozen golden file: the attributes read back from it,
// serialized again, are its ATTR payload byte for byte.
TEST(Attributes, TheDeltaCodingStillWritesTheGoldenPayload) {
  const std::string path =
      std::string(MCW_TEST_SOURCE_DIR) + "/tests/golden/objframes-attributes12.mcw";
  auto src = OpenFileSource(path);
  ASSERT_TRUE(src.ok()) << src.status().ToString();
  Container c;
  ASSERT_TRUE(OpenContainer(**src, &c).ok());
  ASSERT_TRUE(c.has_attributes);
  ASSERT_FALSE(c.attributes.uvs.empty());
  ASSERT_FALSE(c.attributes.normals.empty());
  const std::vector<uint8_t> payload = SerializeAttributes(
      c.mesh, c.attributes, c.attributes_layout.uvs.bits, nullptr, AttributeCoding::kDelta);
  std::vector<uint8_t> file((*src)->size());
  ASSERT_TRUE((*src)->Read(0, file.size(), file.data()).ok());
  ASSERT_GT(payload.size(), 100u);
  EXPECT_NE(std::search(file.begin(), file.end(), payload.begin(), payload.end()), file.end())
      << "the ATTR payload written today is not the one in " << path;
}

}  // namespace
}  // namespace mcw
