// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Blended affine compensation (--compensation affine, format version 2):
// the blend weights, the parameter coder, the fit, the round trip through
// every backend, and the reader's refusals of malformed affine GOFs.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "pipeline/model/affine.h"
#include "pipeline/format/bytes.h"
#include "pipeline/format/container.h"
#include "pipeline/gof.h"
#include "pipeline/kernel_enums.h"
#include "pipeline/mcw.h"
#include "tests/test_util.h"

namespace mcw {
namespace {

// A strip of 2 x W vertices (triangles), vertex (i, j) = 2 * i + j, labelled
// by x: columns < W / 2 are cluster 0, the rest cluster 1.
struct Strip {
  Mesh mesh;
  Topology topo;
  std::vector<uint32_t> label;
  std::vector<int32_t> key;
};
Strip MakeStrip(uint32_t W) {
  Strip s;
  s.mesh.vertex_count = 2 * W;
  for (uint32_t i = 0; i + 1 < W; ++i) {
    const uint32_t a[3] = {2 * i, 2 * i + 1, 2 * i + 2}, b[3] = {2 * i + 1, 2 * i + 3, 2 * i + 2};
    s.mesh.AddFace(a, 3);
    s.mesh.AddFace(b, 3);
  }
  s.topo = BuildTopology(s.mesh);
  for (uint32_t v = 0; v < 2 * W; ++v) {
    s.label.push_back(v / 2 < W / 2 ? 0 : 1);
    s.key.insert(s.key.end(), {int32_t(1000 * (v / 2)), int32_t(1000 * (v % 2)), int32_t(37 * v)});
  }
  return s;
}

TEST(Affine, BlendWeightsFollowTheHopsToTheOtherCluster) {
  const uint32_t W = 20;
  Strip s = MakeStrip(W);
  const BlendSetup b = MakeBlendSetup(s.topo, s.label, 2, 3, s.key.data());
  for (uint32_t v = 0; v < 2 * W; ++v) {
    const uint32_t col = v / 2;
    ASSERT_EQ(b.cluster[b.offsets[v]], s.label[v]) << "own cluster first";
    ASSERT_EQ(b.weight[b.offsets[v]], 4) << "own cluster at 0 hops: radius + 1";
    // Columns W/2 - 1 and W/2 touch; a vertex some columns from the border
    // sees the other cluster within 3 hops or not at all.
    const uint32_t dist = col < W / 2 ? W / 2 - col : col - (W / 2 - 1);
    const uint32_t entries = b.offsets[v + 1] - b.offsets[v];
    if (dist > 3) {
      EXPECT_EQ(entries, 1u) << "vertex " << v;
      EXPECT_EQ(b.total[v], 4);
    } else {
      ASSERT_EQ(entries, 2u) << "vertex " << v;
      EXPECT_EQ(b.cluster[b.offsets[v] + 1], 1 - s.label[v]);
      EXPECT_GE(b.weight[b.offsets[v] + 1], 1);
      EXPECT_LE(b.weight[b.offsets[v] + 1], 3);
      EXPECT_EQ(b.total[v], 4 + b.weight[b.offsets[v] + 1]);
    }
  }
  // Centres: the rounded means of the clusters' key positions.
  EXPECT_EQ(b.center[0], 4500);
  EXPECT_EQ(b.center[3], 14500);
  // Radius 0: hard clusters.
  const BlendSetup hard = MakeBlendSetup(s.topo, s.label, 2, 0, s.key.data());
  for (uint32_t v = 0; v < 2 * W; ++v) EXPECT_EQ(hard.offsets[v + 1] - hard.offsets[v], 1u);
}

TEST(Affine, DisplacementIsTheWeightedMeanOfTheClustersMotions) {
  Strip s = MakeStrip(12);
  const BlendSetup b = MakeBlendSetup(s.topo, s.label, 2, 2, s.key.data());
  // Cluster 0 moves by b = (10, 0, 0) steps of 3, cluster 1 by (0, -4, 0)
  // and a shear x += y / 2 (L[0][1] = 2^(shift - 1)).
  std::vector<int32_t> p(2 * kAffineParams, 0);
  p[9] = 10;
  p[kAffineParams + 10] = -4;
  p[kAffineParams + 1] = 1 << 3;
  std::vector<int32_t> d(s.key.size());
  ASSERT_TRUE(BlendedDisplacement(b, p.data(), 3, 4, d.data()));
  for (uint32_t v = 0; v < s.topo.V; ++v) {
    int64_t acc[3] = {0, 0, 0};
    for (uint32_t e = b.offsets[v]; e < b.offsets[v + 1]; ++e) {
      const int64_t w = b.weight[e];
      if (b.cluster[e] == 0) {
        acc[0] += w * 30;
      } else {
        const int64_t u1 = s.key[3 * v + 1] - b.center[4];
        acc[0] += w * ((8 * u1 + 8) >> 4);
        acc[1] += w * -12;
      }
    }
    for (int c = 0; c < 3; ++c) {
      const int64_t num = 2 * acc[c] + b.total[v], den = 2 * b.total[v];
      const int64_t want = num >= 0 ? num / den : -((-num + den - 1) / den);
      ASSERT_EQ(d[3 * v + c], want) << "vertex " << v << " axis " << c;
    }
  }
  // Out of range: refused.
  p[9] = 1 << 29;
  EXPECT_FALSE(BlendedDisplacement(b, p.data(), 8, 4, d.data()));
}

TEST(Affine, ParametersRoundTripAndTruncationIsRefused) {
  std::mt19937 rng(5);
  std::uniform_int_distribution<int32_t> small(-300, 300);
  const uint32_t frames = 9, clusters = 5;
  std::vector<int32_t> p(size_t(frames) * clusters * kAffineParams);
  for (int32_t& x : p) x = small(rng);
  const std::vector<uint8_t> bytes = EncodeAffineParams(p, frames, clusters);
  std::vector<int32_t> back;
  ASSERT_TRUE(DecodeAffineParams(bytes.data(), bytes.size(), frames, clusters, &back).ok());
  EXPECT_EQ(back, p);
  // Truncated: every prefix shorter than half is an error.
  for (size_t n = 0; n < bytes.size() / 2; ++n)
    EXPECT_FALSE(DecodeAffineParams(bytes.data(), n, frames, clusters, &back).ok())
        << n << " bytes";
  // A linear part beyond the limit.
  std::vector<int32_t> big(kAffineParams, 0);
  big[0] = kMaxAffineLinear + 1;
  const std::vector<uint8_t> bad = EncodeAffineParams(big, 1, 1);
  EXPECT_EQ(DecodeAffineParams(bad.data(), bad.size(), 1, 1, &back).code(), StatusCode::kCorrupt);
}

TEST(Affine, TheFitRecoversExactAffineMotions) {
  // Two clusters, each moved by its own affine map, with hard borders
  // (radius 0): the joint fit finds both maps, up to the quantization of
  // the parameters (a few displacement steps).
  Strip s = MakeStrip(40);
  const BlendSetup b = MakeBlendSetup(s.topo, s.label, 2, 0, s.key.data());
  std::vector<int32_t> target(s.key.size());
  for (uint32_t v = 0; v < s.topo.V; ++v) {
    const double x = s.key[3 * v], y = s.key[3 * v + 1], z = s.key[3 * v + 2];
    if (s.label[v] == 0) {
      target[3 * v] = int32_t(std::lround(x + 500));
      target[3 * v + 1] = int32_t(std::lround(y + 0.1 * x));
      target[3 * v + 2] = int32_t(std::lround(z));
    } else {
      target[3 * v] = int32_t(std::lround(x - 300 + 0.05 * y));
      target[3 * v + 1] = int32_t(std::lround(1.2 * y));
      target[3 * v + 2] = int32_t(std::lround(z + 0.02 * x));
    }
  }
  const int32_t step = 2;
  AffineFit fit = FitBlendedAffine(b, s.key.data(), {target.data()}, step);
  std::vector<int32_t> d(s.key.size());
  ASSERT_TRUE(BlendedDisplacement(b, fit.params.data(), step, fit.shift, d.data()));
  double worst = 0, moved = 0;
  for (uint32_t v = 0; v < s.topo.V; ++v) {
    for (int c = 0; c < 3; ++c) {
      worst =
          std::max(worst, std::fabs(double(s.key[3 * v + c] + d[3 * v + c] - target[3 * v + c])));
      moved = std::max(moved, std::fabs(double(target[3 * v + c] - s.key[3 * v + c])));
    }
  }
  EXPECT_GT(moved, 1000.0);
  EXPECT_LE(worst, 4.0 * step) << "the motion is affine per cluster";
}

std::unique_ptr<FrameReader> Fox(uint32_t frames, Sequence* keep) {
  auto in = OpenSequence(test::SamplePath("fox.pc2"));
  EXPECT_TRUE(in.ok());
  *keep = *ReadAll(**in);
  keep->frame_count = frames;
  keep->positions.resize(size_t(frames) * keep->vertex_count * 3);
  return MakeMemoryReader(*keep);
}

TEST(Affine, RoundTripIsExactOnEveryBackendAndMeetsTheTarget) {
  Sequence seq;
  auto in = Fox(40, &seq);
  for (double kg : {0.5, 0.1}) {
    EncodeOptions o;
    o.compensation = Compensation::kAffine;
    o.target_value = kg;
    o.gof = 16;
    EncodeStats st;
    auto bytes = EncodeToMemory(*in, o, &st);
    ASSERT_TRUE(bytes.ok()) << bytes.status().ToString();
    auto info = ReadInfoBytes(*bytes);
    ASSERT_TRUE(info.ok()) << info.status().ToString();
    EXPECT_EQ(info->format_version, 2u);
    EXPECT_EQ(info->compensation, Compensation::kAffine);
    EXPECT_GT(info->sizes.displacements, 0u);
    std::vector<float> first;
    for (Backend be : {Backend::kScalar, Backend::kHighway, Backend::kOpenCL}) {
      std::string why;
      if (!kernels::GetKernels(ToKernels(be), &why)) continue;
      DecodeOptions d;
      d.backend = be;
      auto dec = OpenMcwBytes(*bytes, d);
      ASSERT_TRUE(dec.ok()) << dec.status().ToString();
      auto m = Evaluate(*in, **dec);
      ASSERT_TRUE(m.ok());
      EXPECT_LE(m->kg_percent, kg) << BackendName(be);
      // The encoder measured the decoder's own reconstruction.
      EXPECT_NEAR(st.kg_percent, m->kg_percent, 1e-6 * kg) << BackendName(be);
      auto dec2 = OpenMcwBytes(*bytes, d);
      auto frames = ReadAll(**dec2);
      ASSERT_TRUE(frames.ok());
      if (first.empty())
        first = frames->positions;
      else
        EXPECT_TRUE(frames->positions == first) << BackendName(be) << " differs from scalar";
    }
  }
}

// A small mesh's GOFs are coded with every candidate (off, translation,
// affine) and the smallest kept, so the file is no larger than forcing
// off or affine everywhere, and it still meets the target.
TEST(Affine, AutoOnASmallMeshIsNoLargerThanOffOrAffine) {
  Sequence seq;
  auto in = Fox(40, &seq);
  for (double kg : {0.5, 0.1}) {
    auto encode = [&](Compensation c, EncodeStats* st) {
      EncodeOptions o;
      o.compensation = c;
      o.format_version = 2;
      o.target_value = kg;
      o.gof = 16;
      auto bytes = EncodeToMemory(*in, o, st);
      EXPECT_TRUE(bytes.ok()) << bytes.status().ToString();
      return bytes.ok() ? bytes->size() : size_t(0);
    };
    EncodeStats st_auto, st_off, st_affine;
    const size_t a = encode(Compensation::kAuto, &st_auto);
    const size_t off = encode(Compensation::kOff, &st_off);
    const size_t affine = encode(Compensation::kAffine, &st_affine);
    ASSERT_GT(a, 0u);
    EXPECT_LE(a, off) << "KG " << kg;
    EXPECT_LE(a, affine) << "KG " << kg;
    EXPECT_LE(st_auto.kg_percent, kg);
  }
}

TEST(Affine, FilesWithoutAffineGofsStayVersionOne) {
  Sequence seq;
  auto in = Fox(20, &seq);
  for (Compensation c : {Compensation::kOff, Compensation::kOn, Compensation::kAuto}) {
    EncodeOptions o;
    o.compensation = c;
    auto bytes = EncodeToMemory(*in, o);
    ASSERT_TRUE(bytes.ok());
    auto info = ReadInfoBytes(*bytes);
    ASSERT_TRUE(info.ok());
    EXPECT_EQ(info->format_version, 1u) << CompensationName(c);
  }
}

// The first GOF of an affine file, re-serialized with changed header
// fields, decoded alone.
struct AffineGof {
  Container c;
  Topology topo;
  std::vector<uint8_t> payload;
  uint32_t n = 0;
};
AffineGof FirstAffineGof() {
  Sequence seq;
  auto in = Fox(20, &seq);
  EncodeOptions o;
  o.compensation = Compensation::kAffine;
  o.gof = 8;
  auto bytes = EncodeToMemory(*in, o);
  EXPECT_TRUE(bytes.ok());
  AffineGof a;
  auto src = MakeMemorySource(*bytes, "affine.mcw");
  EXPECT_TRUE(OpenContainer(*src, &a.c).ok());
  EXPECT_TRUE(ReadChunk(*src, a.c.index[0].offset, kChunkGof, &a.payload).ok());
  a.topo = BuildTopology(a.c.mesh);
  a.n = a.c.index[0].frames;
  return a;
}

struct GofFields {
  uint64_t flags, n, levels, clusters, disp_step, key_step, radius, shift;
  std::vector<uint8_t> rest;
};
GofFields Split(const std::vector<uint8_t>& p) {
  ByteReader r(p.data(), p.size());
  GofFields f;
  f.flags = r.U8();
  f.n = r.Var();
  f.levels = r.Var();
  f.clusters = r.Var();
  f.disp_step = r.Var();
  f.key_step = r.Var();
  f.radius = r.Var();
  f.shift = r.Var();
  f.rest.assign(r.position(), p.data() + p.size());
  return f;
}
std::vector<uint8_t> Join(const GofFields& f) {
  ByteWriter w;
  w.U8(uint8_t(f.flags));
  for (uint64_t v : {f.n, f.levels, f.clusters, f.disp_step, f.key_step, f.radius, f.shift})
    w.Var(v);
  std::vector<uint8_t> out = std::move(w.data());
  out.insert(out.end(), f.rest.begin(), f.rest.end());
  return out;
}

Status DecodeFirst(const AffineGof& a, const std::vector<uint8_t>& payload, uint16_t version = 2) {
  CodecConfig cfg = a.c.header.config;
  cfg.format_version = version;
  const CodecContext ctx{cfg, a.topo, kernels::ScalarKernels(), nullptr};
  ParsedGof out;
  return DecodeGof(ctx, a.n, true, payload.data(), payload.size(), nullptr, &out);
}

TEST(Affine, ReaderRefusesMalformedAffineGofs) {
  const AffineGof a = FirstAffineGof();
  ASSERT_FALSE(a.payload.empty());
  const GofFields f = Split(a.payload);
  ASSERT_TRUE(f.flags & 4) << "the first GOF is affine";
  ASSERT_TRUE(DecodeFirst(a, Join(f)).ok()) << "re-serialized unchanged, it decodes";
  // An affine GOF in a version-1 file.
  EXPECT_EQ(DecodeFirst(a, a.payload, 1).code(), StatusCode::kCorrupt);
  // Blend radius and shift beyond their limits.
  GofFields g = f;
  g.radius = kMaxBlendRadius + 1;
  EXPECT_EQ(DecodeFirst(a, Join(g)).code(), StatusCode::kCorrupt);
  g = f;
  g.shift = kMaxAffineShift + 1;
  EXPECT_EQ(DecodeFirst(a, Join(g)).code(), StatusCode::kCorrupt);
  // A wrong cluster count: the labels disagree.
  g = f;
  g.clusters = f.clusters + 1;
  EXPECT_EQ(DecodeFirst(a, Join(g)).code(), StatusCode::kCorrupt);
  // Without the affine flag the radius and shift are read as the step count
  // and steps: the layout disagrees.
  g = f;
  g.flags &= ~uint64_t(4);
  EXPECT_FALSE(DecodeFirst(a, Join(g)).ok());
  // Truncated parameters: the displacements section (the third blob after
  // the steps) cut to a few bytes, the sections after it kept.
  {
    ByteReader r(f.rest.data(), f.rest.size());
    const uint64_t S = r.Var();
    for (uint64_t s = 0; s < S; ++s) r.Var();
    const uint8_t *key, *labels, *disp, *coef;
    size_t ks, ls, ds, cs;
    ASSERT_TRUE(r.Blob(&key, &ks) && r.Blob(&labels, &ls) && r.Blob(&disp, &ds) &&
                r.Blob(&coef, &cs));
    ASSERT_GT(ds, 8u);
    ByteWriter w;
    w.Var(S);
    ByteReader r2(f.rest.data(), f.rest.size());
    r2.Var();
    for (uint64_t s = 0; s < S; ++s) w.Var(r2.Var());
    w.Blob(std::vector<uint8_t>(key, key + ks));
    w.Blob(std::vector<uint8_t>(labels, labels + ls));
    w.Blob(std::vector<uint8_t>(disp, disp + 2));
    w.Blob(std::vector<uint8_t>(coef, coef + cs));
    g = f;
    g.rest = std::move(w.data());
    EXPECT_EQ(DecodeFirst(a, Join(g)).code(), StatusCode::kCorrupt);
  }
}

}  // namespace
}  // namespace mcw
