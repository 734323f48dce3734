// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The codec end to end: targets met (measured with the library's own
// evaluation), exact lifting round trips, random access, determinism, and
// hostile containers.
#include <gtest/gtest.h>

#include <cmath>

#include <cstring>

#include "pipeline/format/container.h"
#include "pipeline/mcw.h"
#include "pipeline/model/transform.h"
#include "tests/test_util.h"

namespace mcw {
namespace {

std::unique_ptr<FrameReader> Sample() {
  auto r = OpenSequence(test::SamplePath("fox.pc2"));
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  return std::move(*r);
}

std::vector<uint8_t> MustEncode(FrameReader& in, const EncodeOptions& o,
                                EncodeStats* st = nullptr) {
  auto bytes = EncodeToMemory(in, o, st);
  EXPECT_TRUE(bytes.ok()) << bytes.status().ToString();
  return bytes.ok() ? std::move(*bytes) : std::vector<uint8_t>{};
}

Metrics MustEvaluate(FrameReader& orig, const std::vector<uint8_t>& bytes) {
  auto dec = OpenMcwBytes(bytes);
  EXPECT_TRUE(dec.ok()) << dec.status().ToString();
  auto m = Evaluate(orig, **dec);
  EXPECT_TRUE(m.ok()) << m.status().ToString();
  return *m;
}

TEST(Transform, ForwardInverseIsExactForEveryLayout) {
  const kernels::Kernels& k = kernels::ScalarKernels();
  for (kernels::Scheme s : {kernels::Scheme::k20, kernels::Scheme::k22, kernels::Scheme::k42}) {
    for (uint32_t n : {1u, 2u, 5u, 16u, 33u, 64u}) {
      for (uint32_t levels : {0u, 1u, 3u}) {
        for (bool boundary : {false, true}) {
          GofLayout L = MakeLayout(n, boundary, levels, s);
          // Frames 8 apart, 6 values each: the 2 padding values must not be touched.
          const size_t lanes = 6, pitch = 8;
          std::vector<int32_t> x(n * pitch), b(lanes, 77);
          for (size_t i = 0; i < x.size(); ++i) x[i] = int32_t((i * 7919) % 1000) - 500;
          const auto orig = x;
          ASSERT_TRUE(ForwardTransform(k, L, x.data(), lanes, pitch, b.data()).ok());
          for (size_t i = 0; i < lanes; ++i) ASSERT_EQ(x[i], orig[i]) << "key frame must stay";
          for (size_t i = 0; i < x.size(); ++i)
            ASSERT_TRUE(i % pitch < lanes || x[i] == orig[i]) << "padding at " << i;
          ASSERT_TRUE(n < 2 || L.levels == 0 || x != orig) << "the transform changed nothing";
          ASSERT_TRUE(InverseTransform(k, L, x.data(), lanes, pitch, b.data()).ok());
          ASSERT_EQ(x, orig) << kernels::SchemeName(s) << " n=" << n << " L=" << levels;
          // Every frame belongs to exactly one subband.
          std::vector<int> seen(n, 0);
          seen[0]++;
          for (const Subband& sb : L.subbands)
            for (uint32_t p : sb.positions) seen[p]++;
          for (uint32_t t = 0; t < n; ++t) ASSERT_EQ(seen[t], 1);
        }
      }
    }
  }
}

TEST(Codec, SampleRoundTripsMeetTheKgTargetForEveryScheme) {
  auto in = Sample();
  for (Scheme s : {Scheme::k20, Scheme::k22, Scheme::k42}) {
    for (double kg : {1.0, 0.2}) {
      EncodeOptions o;
      o.scheme = s;
      o.target_value = kg;
      o.gof = 16;
      EncodeStats st;
      auto bytes = MustEncode(*in, o, &st);
      const Metrics m = MustEvaluate(*in, bytes);
      EXPECT_LE(m.kg_percent, kg) << SchemeName(s);
      EXPECT_GE(m.kg_percent, 0.85 * kg) << SchemeName(s) << ": far under the target wastes bits";
      EXPECT_NEAR(st.kg_percent, m.kg_percent, 1e-6 * kg) << "the encoder's own figure is exact";
    }
  }
}

TEST(Codec, PaperModeAndCompensationRoundTrip) {
  auto in = Sample();
  for (Compensation c : {Compensation::kOn, Compensation::kOff}) {
    EncodeOptions o;
    o.predictor = Predictor::kNone;
    o.compensation = c;
    o.target_value = 0.5;
    auto bytes = MustEncode(*in, o);
    EXPECT_LE(MustEvaluate(*in, bytes).kg_percent, 0.5);
    auto info = ReadInfoBytes(bytes);
    ASSERT_TRUE(info.ok());
    EXPECT_EQ(info->predictor, Predictor::kNone);
    if (c == Compensation::kOn) {
      EXPECT_GT(info->sizes.labels + info->sizes.displacements, 100u);
    }
  }
}

TEST(Codec, BpvfTargetIsHitWithinFivePercent) {
  auto in = Sample();
  for (double bpvf : {2.0, 6.0}) {
    EncodeOptions o;
    o.target = TargetKind::kBpvf;
    o.target_value = bpvf;
    EncodeStats st;
    auto bytes = MustEncode(*in, o, &st);
    const double actual = 8.0 * bytes.size() / (double(in->vertex_count()) * in->frame_count());
    EXPECT_NEAR(actual, bpvf, 0.05 * bpvf);
    EXPECT_DOUBLE_EQ(actual, st.bpvf_total);
  }
}

// The first `frames` frames of a sequence.
Sequence FirstFrames(const Sequence& s, uint32_t frames) {
  Sequence cut = s;
  cut.frame_count = frames;
  cut.positions.resize(size_t(frames) * cut.vertex_count * 3);
  return cut;
}

// A last GOF of a single frame has no subbands at all, only its key frame
// (found by the round-trip fuzzer): every target must round-trip it.
TEST(Codec, OneFrameLastGofRoundTripsForEveryTarget) {
  auto in = Sample();
  auto all = ReadAll(*in);
  ASSERT_TRUE(all.ok());
  for (uint32_t frames : {17u, 33u, 65u}) {
    Sequence cut = FirstFrames(*all, frames);
    auto reader = MakeMemoryReader(cut);
    for (TargetKind t :
         {TargetKind::kKg, TargetKind::kBpvf, TargetKind::kMaxError, TargetKind::kLossless}) {
      EncodeOptions o;
      o.gof = frames == 65 ? 0 : 16;  // 65: the default GOF of 64
      o.target = t;
      o.target_value = t == TargetKind::kKg         ? 0.5
                       : t == TargetKind::kBpvf     ? 4.0
                       : t == TargetKind::kMaxError ? 0.02
                                                    : 0;
      auto bytes = MustEncode(*reader, o);
      ASSERT_FALSE(bytes.empty()) << frames << " frames, " << TargetKindName(t);
      auto dec = OpenMcwBytes(bytes);
      ASSERT_TRUE(dec.ok()) << dec.status().ToString();
      auto out = ReadAll(**dec);
      ASSERT_TRUE(out.ok()) << frames << " frames, " << TargetKindName(t) << ": "
                            << out.status().ToString();
      ASSERT_EQ(out->frame_count, frames);
      if (t == TargetKind::kLossless) {
        EXPECT_EQ(std::memcmp(out->positions.data(), cut.positions.data(),
                              cut.positions.size() * sizeof(float)),
                  0);
      }
      if (t == TargetKind::kKg) {
        EXPECT_LE(MustEvaluate(*reader, bytes).kg_percent, 0.5);
      }
    }
  }
}

// When the key frames are most of what is coded (a one- or few-frame
// sequence, --gof 4), their own error must leave room in the KG budget
// (the round-trip fuzzer found a one-frame grid at KG 1.21 for 0.97).
TEST(Codec, KgTargetHoldsWhenKeyFramesAreMostOfTheSequence) {
  // The fuzzer's case: a flat 6 x 6 grid of integer positions, one frame.
  Sequence grid;
  grid.vertex_count = 36;
  grid.frame_count = 1;
  grid.has_mesh = true;
  grid.mesh.vertex_count = 36;
  for (uint32_t y = 0; y + 1 < 6; ++y)
    for (uint32_t x = 0; x + 1 < 6; ++x) {
      const uint32_t a = y * 6 + x, t1[3] = {a, a + 1, a + 7}, t2[3] = {a, a + 7, a + 6};
      grid.mesh.AddFace(t1, 3);
      grid.mesh.AddFace(t2, 3);
    }
  for (uint32_t v = 0; v < 36; ++v)
    grid.positions.insert(grid.positions.end(), {float(v % 6), float(v / 6), float(v / 6)});
  auto grid_reader = MakeMemoryReader(grid);
  EncodeOptions g;
  g.gof = 4;
  g.scheme = Scheme::k20;
  g.compensation = Compensation::kOff;
  g.target_value = 0.97;
  EXPECT_LE(MustEvaluate(*grid_reader, MustEncode(*grid_reader, g)).kg_percent, 0.97);

  auto all = ReadAll(*Sample());
  ASSERT_TRUE(all.ok());
  for (uint32_t frames : {1u, 2u, 5u}) {
    Sequence cut = FirstFrames(*all, frames);
    auto reader = MakeMemoryReader(cut);
    for (uint32_t gof : {4u, 0u})
      for (Scheme scheme : {Scheme::k20, Scheme::k42})
        for (double kg : {0.2, 1.0, 3.0}) {
          EncodeOptions o;
          o.gof = gof;
          o.scheme = scheme;
          o.target_value = kg;
          EXPECT_LE(MustEvaluate(*reader, MustEncode(*reader, o)).kg_percent, kg)
              << frames << " frames, GOF " << gof << ", scheme " << int(scheme) << ", KG " << kg;
        }
  }
}

// Validation errors are in the library's words: the EncodeOptions field.
TEST(Codec, OptionsOutOfRangeNameTheirField) {
  EXPECT_TRUE(ValidateEncodeOptions(EncodeOptions()).ok());
  EncodeOptions o;
  o.gof = 3;
  EXPECT_EQ(ValidateEncodeOptions(o).message().rfind("gof must be in 4..256", 0), 0u);
  o = EncodeOptions();
  o.target = TargetKind::kBpvf;
  o.target_value = 0;
  const Status s = ValidateEncodeOptions(o);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message().rfind("target_value must be in (0, 1000]", 0), 0u) << s.message();
  o = EncodeOptions();
  o.format_version = 1;
  o.compensation = Compensation::kAffine;
  EXPECT_EQ(ValidateEncodeOptions(o).message(), "compensation kAffine needs format_version 2");
  // The same check is what an encode makes first.
  auto in = Sample();
  o = EncodeOptions();
  o.levels = 9;
  auto bytes = EncodeToMemory(*in, o);
  ASSERT_FALSE(bytes.ok());
  EXPECT_EQ(bytes.status().message(), "levels must be in 0..8");
}

TEST(Codec, EncodingTwiceGivesTheSameBytes) {
  auto in = Sample();
  EncodeOptions o;
  o.gof = 32;
  auto a = MustEncode(*in, o);
  auto b = MustEncode(*in, o);
  EXPECT_EQ(a, b);
}

TEST(Codec, FrameRangeEqualsTheSameFramesOfAFullDecode) {
  auto in = Sample();
  EncodeOptions o;
  o.gof = 16;
  auto bytes = MustEncode(*in, o);
  auto full = OpenMcwBytes(bytes);
  ASSERT_TRUE(full.ok());
  auto all = ReadAll(**full);  // whole GOFs: decoded straight into the output
  ASSERT_TRUE(all.ok());
  const size_t lanes = size_t(in->vertex_count()) * 3;
  // Frame by frame (through the decoder's cache of GOFs) gives the same.
  auto by_frame = OpenMcwBytes(bytes);
  ASSERT_TRUE(by_frame.ok());
  std::vector<float> frame(lanes);
  for (uint32_t f = 0; f < in->frame_count(); ++f) {
    ASSERT_TRUE((*by_frame)->ReadFrames(f, 1, frame.data()).ok());
    ASSERT_EQ(0, std::memcmp(frame.data(), all->frame(f), lanes * 4)) << f;
  }
  // Ranges: within a GOF, across two, part + whole GOFs + part, whole GOFs only.
  for (int threads : {1, 2}) {
    DecodeOptions d;
    d.threads = threads;
    for (auto [a, b] :
         {std::pair{0u, 1u}, {15u, 17u}, {100u, 163u}, {5u, 90u}, {32u, 96u}, {470u, 479u}}) {
      auto fresh = OpenMcwBytes(bytes, d);  // nothing cached
      ASSERT_TRUE(fresh.ok());
      std::vector<float> part((b - a) * lanes);
      ASSERT_TRUE((*fresh)->ReadFrames(a, b - a, part.data()).ok());
      EXPECT_EQ(0, std::memcmp(part.data(), all->frame(a), part.size() * 4))
          << a << ":" << b << " threads " << threads;
    }
  }
}

TEST(Codec, DecodingRestoresTheSourceMetadata) {
  auto in = Sample();
  auto bytes = MustEncode(*in, EncodeOptions{});
  auto dec = OpenMcwBytes(bytes);
  ASSERT_TRUE(dec.ok());
  EXPECT_EQ((*dec)->info(), in->info());
  EXPECT_EQ((*dec)->mesh(), in->mesh());
  test::TempDir dir;
  ASSERT_TRUE(WriteSequence(**dec, dir / "out.pc2").ok());
  // Same PC2 header as the source.
  EXPECT_EQ(test::ReadBytes(dir / "out.pc2").substr(0, 32),
            test::ReadBytes(test::SamplePath("fox.pc2")).substr(0, 32));
}

TEST(Container, FlippedByteIsCaughtByTheCrc) {
  auto in = Sample();
  auto bytes = MustEncode(*in, EncodeOptions{});
  auto info = ReadInfoBytes(bytes);
  ASSERT_TRUE(info.ok());
  ASSERT_GE(info->gofs.size(), 2u);
  std::vector<uint8_t> bad = bytes;
  const uint64_t at = info->gofs[1].offset + 40;  // inside GOF 1's payload
  bad[at] ^= 0x10;
  auto dec = OpenMcwBytes(bad);
  ASSERT_TRUE(dec.ok());  // header and index are intact
  std::vector<float> f(size_t(in->vertex_count()) * 3 * 64);
  Status s = (*dec)->ReadFrames(64, 64, f.data());
  EXPECT_EQ(s.code(), StatusCode::kCorrupt);
  EXPECT_NE(s.message().find("GOF 1"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("byte " + std::to_string(info->gofs[1].offset)), std::string::npos)
      << s.message();
  EXPECT_NE(s.message().find("CRC"), std::string::npos) << s.message();
}

TEST(Container, TruncatedFilesAreErrorsNotCrashes) {
  auto in = Sample();
  auto bytes = MustEncode(*in, EncodeOptions{});
  for (size_t len : {size_t(0), size_t(5), size_t(8), size_t(30), bytes.size() / 3,
                     bytes.size() - 17, bytes.size() - 1}) {
    std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + len);
    auto dec = OpenMcwBytes(cut);
    ASSERT_FALSE(dec.ok()) << len;
    EXPECT_TRUE(dec.status().code() == StatusCode::kTruncated ||
                dec.status().code() == StatusCode::kCorrupt ||
                dec.status().code() == StatusCode::kBadInput)
        << dec.status().ToString();
  }
}

TEST(Container, NewerFormatVersionIsRejected) {
  auto in = Sample();
  auto bytes = MustEncode(*in, EncodeOptions{});
  // The version is the first field of the header chunk payload (after 8 + 12 bytes).
  bytes[20] = 9;
  auto dec = OpenMcwBytes(bytes);
  ASSERT_FALSE(dec.ok());
  // The CRC fails first unless it is fixed: rebuild the chunk with a valid CRC.
  std::vector<uint8_t> payload(bytes.begin() + 20,
                               bytes.begin() + 20 + (bytes[12] | bytes[13] << 8));
  std::vector<uint8_t> rebuilt(bytes.begin(), bytes.begin() + 8);
  AppendChunk(&rebuilt, kChunkHeader, payload);
  rebuilt.insert(rebuilt.end(), bytes.begin() + 8 + rebuilt.size() - 8, bytes.end());
  auto dec2 = OpenMcwBytes(rebuilt);
  ASSERT_FALSE(dec2.ok());
  EXPECT_NE(dec2.status().message().find("newer"), std::string::npos) << dec2.status().ToString();
}

class RealSequences : public ::testing::TestWithParam<std::pair<const char*, double>> {};

TEST_P(RealSequences, KgTargetMetOnRealData) {
  MCW_REQUIRE_DATA();
  auto [name, kg] = GetParam();
  auto in = OpenSequence(test::DataPath(std::string(name) + ".pc2"));
  ASSERT_TRUE(in.ok());
  EncodeOptions o;
  o.target_value = kg;
  EncodeStats st;
  auto bytes = MustEncode(**in, o, &st);
  const Metrics m = MustEvaluate(**in, bytes);
  EXPECT_LE(m.kg_percent, kg);
  EXPECT_GE(m.kg_percent, 0.9 * kg);
  EXPECT_LT(st.bpvf_total, 12.0) << "worse than per-frame coding";
}

INSTANTIATE_TEST_SUITE_P(Codec, RealSequences,
                         ::testing::Values(std::pair{"cow", 0.5}, std::pair{"horse-gallop", 0.1},
                                           std::pair{"samba", 0.5}, std::pair{"soldier-walk", 0.5},
                                           std::pair{"robot-dance", 0.1}),
                         [](const auto& info) {
                           std::string n = std::string(info.param.first) + "_" +
                                           std::to_string(int(info.param.second * 100));
                           for (char& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

// The encoder's figures of a file's parts (EncodeStats::sizes) are what
// ReadInfo reads back from it, part for part, and they add up to the file.
TEST(Codec, EncoderAndReadInfoCountThePartsAlike) {
  MCW_REQUIRE_DATA();
  auto in = OpenSequence(test::DataPath("cow.pc2"));
  ASSERT_TRUE(in.ok()) << in.status().ToString();
  EncodeOptions kg;
  kg.target_value = 0.5;
  kg.format_version = 2;  // kAuto may pick affine GOFs
  EncodeOptions lossless;
  lossless.target = TargetKind::kLossless;  // the float residuals are corrections
  for (const EncodeOptions& o : {kg, lossless}) {
    SCOPED_TRACE(TargetKindName(o.target));
    EncodeStats st;
    auto bytes = MustEncode(**in, o, &st);
    auto info = ReadInfoBytes(bytes);
    ASSERT_TRUE(info.ok()) << info.status().ToString();
    const PartSizes &e = st.sizes, &r = info->sizes;
    EXPECT_EQ(e.header, r.header);
    EXPECT_EQ(e.connectivity, r.connectivity);
    EXPECT_EQ(e.index, r.index);
    EXPECT_EQ(e.attributes, r.attributes);
    EXPECT_EQ(e.key_frames, r.key_frames);
    EXPECT_EQ(e.labels, r.labels);
    EXPECT_EQ(e.displacements, r.displacements);
    EXPECT_EQ(e.coefficients, r.coefficients);
    EXPECT_EQ(e.corrections, r.corrections);
    EXPECT_EQ(e.gof_overhead, r.gof_overhead);
    EXPECT_EQ(e.total, bytes.size());
    EXPECT_EQ(r.total, bytes.size());
    EXPECT_EQ(r.header + r.connectivity + r.attributes + r.geometry() + r.gof_overhead + r.index,
              r.total);
    EXPECT_GT(o.target == TargetKind::kLossless ? r.corrections : r.labels, 0u);
  }
}

// Both PSNR definitions against the bounding-box diagonal (issue #19): an
// error of d along x on every vertex is an RMSE of d per vertex distance and
// d / sqrt(3) per coordinate.
TEST(Metrics, PsnrPerCoordinateAndPerVertex) {
  Sequence a = test::MakeWaveSequence(20, 6);
  Sequence b = a;
  const float d = 0.001f;
  for (size_t i = 0; i < b.positions.size(); i += 3) b.positions[i] += d;
  auto ra = MakeMemoryReader(a);
  auto rb = MakeMemoryReader(b);
  auto m = Evaluate(*ra, *rb);
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  double err2 = 0;  // the float error actually made, per vertex
  for (size_t i = 0; i < b.positions.size(); i += 3) {
    const double e = double(b.positions[i]) - a.positions[i];
    err2 += e * e;
  }
  const double rv = std::sqrt(err2 / (double(a.vertex_count) * a.frame_count));
  EXPECT_NEAR(m->rmse_vertex, rv, 1e-12);
  EXPECT_NEAR(m->rmse, rv / std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(m->psnr_vertex_db, 20 * std::log10(m->bbox_diagonal / rv), 1e-9);
  EXPECT_NEAR(m->psnr_db - m->psnr_vertex_db, 10 * std::log10(3.0), 1e-9);
}

}  // namespace
}  // namespace mcw
