// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Each bitstream syntax of pipeline/entropy/ (one definition for both
// directions): round trips on small hand-made and random inputs, and fixed
// streams, produced once and checked in, that must decode to the values
// they were made from and that the encoder must still produce byte for
// byte, so that the format cannot drift unnoticed.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "kernels/kernels.h"
#include "pipeline/entropy/coefficients.h"
#include "pipeline/entropy/connectivity.h"
#include "pipeline/entropy/corrections.h"
#include "pipeline/entropy/range_coder.h"
#include "pipeline/entropy/side_info.h"
#include "pipeline/model/topology.h"
#include "tests/test_util.h"

namespace mcw {
namespace {

// The bytes as a C++ initializer, for a fixed stream that has to be renewed
// (a deliberate format change) or written for the first time.
std::string AsLiteral(const std::vector<uint8_t>& bytes) {
  std::string s = "{";
  char buf[8];
  for (size_t i = 0; i < bytes.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%s0x%02x", i ? ", " : "", bytes[i]);
    s += buf;
  }
  return s + "}";
}

// Two triangles sharing edge 1-2, a quad 2-1-4-5 on the far side, a
// triangle (6, 7, 8) of its own and vertex 9 in no face.
Mesh SmallMesh() {
  Mesh m;
  m.vertex_count = 10;
  // (Set directly: GCC 12 warns falsely on AddFace into an empty mesh.)
  m.face_vertices = {0, 1, 2, 2, 1, 3, 3, 1, 4, 5, 8, 6, 7};
  m.face_offsets = {0, 3, 6, 10, 13};
  return m;
}

// An nx x ny grid of triangles and quads with its vertices renumbered at
// random, the faces shuffled and their corners rotated, a few faces across
// the mesh (far references), a few degenerate ones (a corner repeated) and
// some vertices in no face: every kind of corner the connectivity coder has.
Mesh RandomMesh(uint32_t nx, uint32_t ny, uint32_t seed) {
  std::mt19937 rng(seed);
  const uint32_t grid = nx * ny, V = grid + 7;
  std::vector<uint32_t> id(V);
  std::iota(id.begin(), id.end(), 0u);
  std::shuffle(id.begin(), id.end(), rng);
  std::vector<std::vector<uint32_t>> faces;
  for (uint32_t y = 0; y + 1 < ny; ++y) {
    for (uint32_t x = 0; x + 1 < nx; ++x) {
      const uint32_t a = id[y * nx + x], b = id[y * nx + x + 1], c = id[(y + 1) * nx + x],
                     d = id[(y + 1) * nx + x + 1];
      if (rng() % 5 == 0) {
        faces.push_back({a, b, d, c});
      } else {
        faces.push_back({a, b, d});
        faces.push_back({a, d, c});
      }
    }
  }
  std::uniform_int_distribution<uint32_t> any(0, grid - 1);
  for (int i = 0; i < 6; ++i) faces.push_back({id[any(rng)], id[any(rng)], id[any(rng)]});
  for (int i = 0; i < 3; ++i) {
    const uint32_t a = id[any(rng)], b = id[any(rng)];
    faces.push_back({a, a, b});
  }
  std::shuffle(faces.begin(), faces.end(), rng);
  Mesh m;
  m.vertex_count = V;
  m.face_offsets = {0};
  for (std::vector<uint32_t>& f : faces) {
    std::rotate(f.begin(), f.begin() + rng() % f.size(), f.end());
    m.face_vertices.insert(m.face_vertices.end(), f.begin(), f.end());
    m.face_offsets.push_back(uint32_t(m.face_vertices.size()));
  }
  return m;
}

// Labels numbered by first appearance in the traversal, as the codec needs
// them, from any raw labels.
uint32_t Canonical(const Topology& topo, std::vector<uint32_t>* label) {
  std::vector<uint32_t> remap(*std::max_element(label->begin(), label->end()) + 1, UINT32_MAX);
  uint32_t next = 0;
  for (uint32_t v : topo.order) {
    uint32_t& r = remap[(*label)[v]];
    if (r == UINT32_MAX) r = next++;
    (*label)[v] = r;
  }
  return next;
}

// ---------------------------------------------------------------- labels

TEST(LabelSyntax, RoundTripsOnRandomMeshes) {
  for (uint32_t seed = 1; seed <= 6; ++seed) {
    const Topology topo = BuildTopology(RandomMesh(9 + seed, 7, seed));
    std::mt19937 rng(seed);
    // Regions (the usual clustering) with scattered exceptions, and, on odd
    // seeds, labels at random (every explicit label).
    std::vector<uint32_t> label(topo.V);
    for (uint32_t v = 0; v < topo.V; ++v)
      label[v] = seed % 2 ? rng() % 9 : (v % 11 < 5 ? 0 : 1 + v / 20) + (rng() % 13 == 0 ? 7 : 0);
    const uint32_t clusters = Canonical(topo, &label);
    const std::vector<uint8_t> bytes = EncodeLabels(topo, label, clusters);
    std::vector<uint32_t> back;
    ASSERT_TRUE(DecodeLabels(topo, bytes.data(), bytes.size(), clusters, &back).ok()) << seed;
    EXPECT_EQ(back, label) << seed;
    EXPECT_FALSE(DecodeLabels(topo, bytes.data(), bytes.size(), clusters - 1, &back).ok());
  }
}

TEST(LabelSyntax, OneClusterIsNoBytes) {
  const Topology topo = BuildTopology(SmallMesh());
  const std::vector<uint32_t> label(topo.V, 0);
  EXPECT_TRUE(EncodeLabels(topo, label, 1).empty());
  std::vector<uint32_t> back(3, 5);
  ASSERT_TRUE(DecodeLabels(topo, nullptr, 0, 1, &back).ok());
  EXPECT_EQ(back, label);
}

// Every branch of the syntax: predicted, a new cluster, an explicit label
// (vertex 5 goes back to cluster 0, vertex 9 has no neighbour).
TEST(LabelSyntax, FixedStreamDecodes) {
  const Topology topo = BuildTopology(SmallMesh());
  const std::vector<uint32_t> label = {0, 0, 1, 1, 2, 0, 3, 3, 2, 1};
  ASSERT_EQ(topo.order, (std::vector<uint32_t>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));
  const std::vector<uint8_t> fixed = {0x00, 0x37, 0x2d, 0xe3, 0x63, 0x45, 0x30, 0x00};
  const std::vector<uint8_t> bytes = EncodeLabels(topo, label, 4);
  EXPECT_EQ(bytes, fixed) << AsLiteral(bytes);
  std::vector<uint32_t> back;
  ASSERT_TRUE(DecodeLabels(topo, fixed.data(), fixed.size(), 4, &back).ok());
  for (uint32_t v = 0; v < topo.V; ++v) EXPECT_EQ(back[v], label[v]) << "vertex " << v;
}

// ---------------------------------------------------------- displacements

TEST(DisplacementSyntax, RoundTripsSmoothAndExtreme) {
  std::mt19937 rng(3);
  const uint32_t frames = 23, clusters = 4;
  std::vector<int32_t> disp(size_t(frames) * clusters * 3);
  // The extremes (cluster 2) stay where the residuals fit an int32: the
  // encoder refuses larger ones (DisplacementSyntax.BeyondTheRangeIsRefused).
  std::uniform_int_distribution<int32_t> noise(-50, 50), wide(INT32_MIN / 4, INT32_MAX / 4);
  for (uint32_t t = 0; t < frames; ++t) {
    for (uint32_t c = 0; c < clusters; ++c) {
      for (int a = 0; a < 3; ++a) {
        int32_t& d = disp[(size_t(t) * clusters + c) * 3 + a];
        if (c == 0) d = int32_t(1000 * std::sin(0.2 * t + a)) + noise(rng);  // smooth motion
        if (c == 1) d = wide(rng);                                           // far from it
        if (c == 2)
          d = a == 0 ? INT32_MAX / 2 : INT32_MIN / 2 + 1 + (a == 2 ? int32_t(t) << 25 : 0);
        if (c == 3) d = 0;
      }
    }
  }
  auto encoded = EncodeDisplacements(disp, frames, clusters);
  ASSERT_TRUE(encoded.ok()) << encoded.status().ToString();
  const std::vector<uint8_t>& bytes = *encoded;
  std::vector<int32_t> back;
  ASSERT_TRUE(DecodeDisplacements(bytes.data(), bytes.size(), frames, clusters, &back).ok());
  EXPECT_EQ(back, disp);
  EXPECT_FALSE(DecodeDisplacements(bytes.data(), bytes.size() / 2, frames, clusters, &back).ok());
}

// A displacement the decoder would refuse, or a residual beyond an int32
// (which the encoder once clamped, so that the stream decoded to other
// values), is an error of the encoder, not a stream.
TEST(DisplacementSyntax, BeyondTheRangeIsRefused) {
  const uint32_t clusters = 1;
  // [t][a]: each case one axis; the others 0.
  const std::vector<std::vector<int32_t>> bad = {
      {INT32_MAX / 2 + 1, 0, 0},                                // beyond the decoder's bound
      {0, 0, INT32_MIN / 2 - 1},                                // below it
      {INT32_MAX / 2, 0, 0, INT32_MIN / 2, 0, 0},               // residual -3/2 2^31
      {0, 0, 0, INT32_MAX / 2, 0, 0, -(INT32_MAX / 2), 0, 0}};  // pred 2^31, residual -3/2 2^31
  for (const std::vector<int32_t>& disp : bad) {
    auto encoded = EncodeDisplacements(disp, uint32_t(disp.size() / 3), clusters);
    ASSERT_FALSE(encoded.ok()) << "frames " << disp.size() / 3;
    EXPECT_EQ(encoded.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(encoded.status().message().find("beyond the format's range"), std::string::npos)
        << encoded.status().message();
  }
  // The bounds themselves are coded, and decode to the input.
  const std::vector<int32_t> edge = {INT32_MAX / 2, INT32_MIN / 2, 0,
                                     INT32_MAX / 2, INT32_MIN / 2, 0};
  auto encoded = EncodeDisplacements(edge, 2, clusters);
  ASSERT_TRUE(encoded.ok()) << encoded.status().ToString();
  std::vector<int32_t> back;
  ASSERT_TRUE(DecodeDisplacements(encoded->data(), encoded->size(), 2, clusters, &back).ok());
  EXPECT_EQ(back, edge);
}

TEST(DisplacementSyntax, FixedStreamDecodes) {
  const uint32_t frames = 4, clusters = 2;
  // [t][c][a]: cluster 0 moves steadily (zero residuals after t = 1), cluster 1 jumps.
  const std::vector<int32_t> disp = {3,  -1, 0, 100, 0, -7,  //
                                     6,  -2, 0, -90, 1, -7,  //
                                     9,  -3, 0, 5,   2, 40,  //
                                     12, -4, 0, 0,   3, -1000};
  const std::vector<uint8_t> fixed = {0x00, 0xa9, 0xd6, 0xac, 0x88, 0x17, 0x10, 0x79,
                                      0x82, 0x69, 0xaf, 0xce, 0x98, 0x77, 0xf8, 0x77,
                                      0xfd, 0x16, 0x27, 0xe0, 0x00, 0x00};
  auto encoded = EncodeDisplacements(disp, frames, clusters);
  ASSERT_TRUE(encoded.ok()) << encoded.status().ToString();
  const std::vector<uint8_t>& bytes = *encoded;
  EXPECT_EQ(bytes, fixed) << AsLiteral(bytes);
  std::vector<int32_t> back;
  ASSERT_TRUE(DecodeDisplacements(fixed.data(), fixed.size(), frames, clusters, &back).ok());
  for (size_t i = 0; i < disp.size(); ++i) EXPECT_EQ(back[i], disp[i]) << "value " << i;
}

// ------------------------------------------------------------ connectivity

TEST(ConnectivitySyntax, RoundTripsOnRandomMeshes) {
  for (uint32_t seed = 1; seed <= 8; ++seed) {
    const Mesh mesh = RandomMesh(5 + 3 * seed, 4 + seed, seed);
    const std::vector<uint8_t> bytes = EncodeConnectivity(mesh);
    Mesh back;
    ASSERT_TRUE(DecodeConnectivity(bytes.data(), bytes.size(), mesh.vertex_count, mesh.face_count(),
                                   mesh.face_vertices.size(), &back)
                    .ok())
        << seed;
    EXPECT_EQ(back, mesh) << seed;
  }
}

TEST(ConnectivitySyntax, FixedStreamDecodes) {
  const Mesh mesh = SmallMesh();
  const std::vector<uint8_t> fixed = {0x00, 0x15, 0x0c, 0xa4, 0x88, 0x2f, 0xf7,
                                      0x17, 0x2d, 0x81, 0x3c, 0xe5, 0xd4, 0x40};
  const std::vector<uint8_t> bytes = EncodeConnectivity(mesh);
  EXPECT_EQ(bytes, fixed) << AsLiteral(bytes);
  Mesh back;
  ASSERT_TRUE(DecodeConnectivity(fixed.data(), fixed.size(), mesh.vertex_count, mesh.face_count(),
                                 mesh.face_vertices.size(), &back)
                  .ok());
  ASSERT_EQ(back.face_count(), mesh.face_count());
  for (size_t f = 0; f < mesh.face_count(); ++f) {
    ASSERT_EQ(back.face_size(f), mesh.face_size(f)) << "face " << f;
    for (uint32_t k = 0; k < mesh.face_size(f); ++k)
      EXPECT_EQ(back.face(f)[k], mesh.face(f)[k]) << "face " << f << " corner " << k;
  }
}

// ------------------------------------------------------------- corrections

// The grid ints of x, frames of 3V lanes.
std::vector<int32_t> ToGrid(const Grid& grid, const std::vector<float>& x) {
  std::vector<int32_t> q(x.size());
  grid.ToInts(x.data(), q.data(), x.size());
  return q;
}

TEST(CorrectionSyntax, MaxErrorRoundTrips) {
  const Topology topo = BuildTopology(RandomMesh(12, 9, 4));
  const uint32_t n = 5;
  const size_t lanes = size_t(topo.V) * 3;
  Grid grid;
  grid.origin[0] = -1.5;
  grid.step = 0.01;
  std::mt19937 rng(9);
  std::uniform_int_distribution<int32_t> q_of(-5000, 5000), small(-3, 3), big(-(1 << 20), 1 << 20);
  std::vector<int32_t> q(n * lanes), corr(n * lanes, 0);
  for (int32_t& v : q) v = q_of(rng);
  // Runs of corrected vertices (the flag contexts) and lone ones, with a
  // zero coordinate among the values now and then.
  for (size_t i = 0; i < corr.size(); i += 3) {
    if (rng() % 4 != 0) continue;
    for (int a = 0; a < 3; ++a) corr[i + a] = rng() % 9 == 0 ? big(rng) : small(rng);
    if (corr[i] == 0 && corr[i + 1] == 0 && corr[i + 2] == 0) corr[i] = 1;
  }
  const int32_t unit = 3;
  const std::vector<uint8_t> bytes = EncodeMaxErrorCorrections(topo, n, corr.data(), unit);
  std::vector<float> out(n * lanes);
  ASSERT_TRUE(
      ApplyCorrections(topo, grid, n, bytes.data(), bytes.size(), q.data(), out.data()).ok());
  for (size_t i = 0; i < out.size(); ++i)
    ASSERT_EQ(out[i], grid.ToFloat(int64_t(q[i]) + int64_t(corr[i]) * unit, int(i % 3))) << i;
  EXPECT_FALSE(
      ApplyCorrections(topo, grid, n, bytes.data(), bytes.size() / 2, q.data(), out.data()).ok());
}

TEST(CorrectionSyntax, FloatResidualsRebuildEveryBit) {
  const Topology topo = BuildTopology(RandomMesh(10, 8, 5));
  const uint32_t n = 4;
  const size_t lanes = size_t(topo.V) * 3;
  Grid grid;  // a lossless grid: a power of two step
  grid.origin[1] = 2.0;
  grid.step = std::ldexp(1.0, -12);
  std::mt19937 rng(12);
  std::uniform_real_distribution<float> pos(-3000.f, 3000.f), near(-1.f, 1.f);
  std::vector<float> x(n * lanes);
  for (size_t i = 0; i < x.size(); ++i) {
    switch (i % 7) {
      case 0:
        x[i] = pos(rng);  // coarser than the grid: residual 0
        break;
      case 1:
        x[i] = near(rng) * 1e-3f;  // finer than the grid: large residuals
        break;
      default:
        x[i] = near(rng);
    }
  }
  x[3] = 0.f;
  x[4] = -0.f;
  x[5] = std::numeric_limits<float>::denorm_min();
  x[6] = -std::numeric_limits<float>::infinity();
  x[7] = std::numeric_limits<float>::max();
  const std::vector<int32_t> q = ToGrid(grid, x);
  const std::vector<uint8_t> bytes = EncodeFloatResiduals(topo, grid, n, q.data(), x.data());
  std::vector<float> out(x.size());
  ASSERT_TRUE(
      ApplyCorrections(topo, grid, n, bytes.data(), bytes.size(), q.data(), out.data()).ok());
  for (size_t i = 0; i < x.size(); ++i)
    ASSERT_EQ(std::bit_cast<uint32_t>(out[i]), std::bit_cast<uint32_t>(x[i])) << i;
}

TEST(CorrectionSyntax, BadHeadersAreErrors) {
  const Topology topo = BuildTopology(SmallMesh());
  const Grid grid;
  const std::vector<int32_t> q(size_t(topo.V) * 3, 0);
  std::vector<float> out(q.size());
  for (const std::vector<uint8_t>& bad :
       {std::vector<uint8_t>{}, std::vector<uint8_t>{1}, std::vector<uint8_t>{1, 0, 0, 0, 0, 0, 0},
        std::vector<uint8_t>{3, 0, 0, 0, 0, 0, 0}})
    EXPECT_FALSE(
        ApplyCorrections(topo, grid, 1, bad.data(), bad.size(), q.data(), out.data()).ok());
}

// Two frames of the small mesh: in frame 0 vertex 2 and its neighbour 3
// are corrected (the flag's neighbour context), in frame 1 vertex 2 again
// (the previous-frame context) and the lone vertex 9, by larger values.
TEST(CorrectionSyntax, FixedMaxErrorStreamDecodes) {
  const Topology topo = BuildTopology(SmallMesh());
  const size_t lanes = size_t(topo.V) * 3;
  std::vector<int32_t> corr(2 * lanes, 0), q(2 * lanes, 0);
  const auto set = [&](uint32_t t, uint32_t v, int32_t a, int32_t b, int32_t c) {
    int32_t* p = &corr[t * lanes + 3 * v];
    p[0] = a, p[1] = b, p[2] = c;
  };
  set(0, 2, 1, 0, -2);
  set(0, 3, 0, 0, 5);
  set(1, 2, -1, 1, 0);
  set(1, 9, 300, -300, 7);
  for (size_t i = 0; i < q.size(); ++i) q[i] = int32_t(i) - 20;
  Grid grid;
  grid.step = 0.5;
  const std::vector<uint8_t> fixed = {0x01, 0x04, 0x00, 0x58, 0x00, 0x6f, 0xe4, 0x3e, 0xbf,
                                      0x83, 0xe5, 0xa3, 0xfb, 0x3f, 0xee, 0x2a, 0x70, 0x00};
  const std::vector<uint8_t> bytes = EncodeMaxErrorCorrections(topo, 2, corr.data(), 4);
  EXPECT_EQ(bytes, fixed) << AsLiteral(bytes);
  std::vector<float> out(q.size());
  ASSERT_TRUE(
      ApplyCorrections(topo, grid, 2, fixed.data(), fixed.size(), q.data(), out.data()).ok());
  for (size_t i = 0; i < out.size(); ++i)
    EXPECT_EQ(out[i], float(0.5 * (q[i] + 4 * corr[i]))) << "lane " << i;
}

TEST(CorrectionSyntax, FixedFloatResidualStreamDecodes) {
  const Topology topo = BuildTopology(SmallMesh());
  const size_t lanes = size_t(topo.V) * 3;
  Grid grid;
  grid.step = 0.25;
  std::vector<float> x(lanes);
  for (size_t i = 0; i < lanes; ++i) x[i] = 0.25f * float(i) - 3.f;  // on the grid: r = 0
  x[0] = 0.1f;
  x[7] = -2.3f;
  x[11] = std::nextafter(0.5f, 1.f);
  x[29] = 1e-30f;
  const std::vector<int32_t> q = ToGrid(grid, x);
  const std::vector<uint8_t> fixed = {0x02, 0x00, 0x00, 0xbf, 0xff, 0xbf, 0xfe, 0xee, 0x66,
                                      0x66, 0x68, 0xc3, 0x5f, 0xfa, 0xe8, 0x99, 0xaf, 0xb1,
                                      0xc8, 0x17, 0x04, 0xfd, 0x52, 0x54, 0x00, 0x00};
  const std::vector<uint8_t> bytes = EncodeFloatResiduals(topo, grid, 1, q.data(), x.data());
  EXPECT_EQ(bytes, fixed) << AsLiteral(bytes);
  std::vector<float> out(lanes);
  ASSERT_TRUE(
      ApplyCorrections(topo, grid, 1, fixed.data(), fixed.size(), q.data(), out.data()).ok());
  for (size_t i = 0; i < lanes; ++i)
    EXPECT_EQ(std::bit_cast<uint32_t>(out[i]), std::bit_cast<uint32_t>(x[i])) << "lane " << i;
}

// ------------------------------------------------------- coefficient coder

// The predictor the first sample of a one-subband stream chose: its models
// are fresh, so the sample flag and the mode bits decode alone.
int FirstSampleMode(const std::vector<uint8_t>& bytes) {
  entropy::RangeDecoder rd(bytes.data(), bytes.size());
  entropy::BitModel sample, mode0, mode1;
  if (!rd.Decode(sample)) return -1;
  if (!rd.Decode(mode0)) return 0;
  return rd.Decode(mode1) ? 2 : 1;
}

// One sample per predictor mode, each made for that mode to win: sparse
// spikes (none: the neighbours' means would spread them), a constant with
// noise (mean), a linear ramp (parallelogram: exact on a regular grid).
TEST(CoefficientSyntax, EveryPredictorModeRoundTrips) {
  const uint32_t side = 14;
  const Topology topo = BuildTopology(test::MakeWaveSequence(side, 1).mesh);
  const size_t lanes = size_t(topo.V) * 3, pitch = kernels::FramePitch(lanes);
  std::mt19937 rng(30);
  std::vector<int32_t> q(2 * pitch, 0);
  int32_t* f = q.data() + pitch;
  for (int mode = 0; mode < 3; ++mode) {
    for (uint32_t v = 0; v < topo.V; ++v) {
      const int32_t x = int32_t(v % side), y = int32_t(v / side);
      for (int c = 0; c < 3; ++c) {
        int32_t& value = f[3 * size_t(v) + c];
        if (mode == 0) value = rng() % 17 == 0 ? int32_t(rng() % 20001) - 10000 : 0;
        if (mode == 1) value = 700 + int32_t(rng() % 7) - 3;
        if (mode == 2) value = (37 + 5 * c) * x - (23 - 3 * c) * y + 11;
      }
    }
    std::vector<Subband> subbands(1);
    subbands[0].positions = {1};
    for (const kernels::Kernels* k : {&kernels::ScalarKernels(), &kernels::HighwayKernels()}) {
      CoefficientCoder enc(topo, Predictor::kSpatial, *k);
      const std::vector<uint8_t> bytes = enc.Encode(subbands, q.data());
      EXPECT_EQ(FirstSampleMode(bytes), mode);
      std::vector<int32_t> back(2 * pitch, 77);
      CoefficientCoder dec(topo, Predictor::kSpatial, *k);
      ASSERT_TRUE(dec.Decode(subbands, bytes.data(), bytes.size(), back.data()).ok());
      for (size_t i = 0; i < lanes; ++i) ASSERT_EQ(back[pitch + i], f[i]) << "mode " << mode;
    }
  }
}

// Three frames of the small mesh as one subband (frames 1 and 2): a sample
// with few non-zero values, then one with a neighbour's, both with the
// spatial predictor and without.
TEST(CoefficientSyntax, FixedStreamsDecode) {
  const Topology topo = BuildTopology(SmallMesh());
  const size_t lanes = size_t(topo.V) * 3, pitch = kernels::FramePitch(lanes);
  std::vector<int32_t> q(3 * pitch, 0);
  const int32_t sample1[30] = {5, 5, 5, 6, 5, 4, 0, 0, 0, 9, -9, 1, 0, 0, 0,
                               0, 0, 0, 0, 0, 0, 0, 2, 0, 0, 0,  0, 0, 0, -4};
  const int32_t sample2[30] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1000, -1000, 1,
                               0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,    0,     0};
  std::copy(sample1, sample1 + lanes, q.begin() + pitch);
  std::copy(sample2, sample2 + lanes, q.begin() + 2 * pitch);
  std::vector<Subband> subbands(1);
  subbands[0].positions = {1, 2};
  const std::vector<uint8_t> fixed[2] = {
      {0x00, 0xb6, 0x6c, 0x99, 0xe6, 0x18, 0x39, 0x56, 0xe9, 0x79, 0x6f,
       0xcc, 0xd3, 0x16, 0x95, 0xb5, 0xfe, 0x32, 0xc2, 0x40, 0x00, 0x00},
      {0x00, 0xec, 0xd9, 0x73, 0x89, 0xc3, 0xbf, 0xbb, 0x73, 0xf8, 0x05,
       0x65, 0x85, 0x7c, 0x7b, 0xca, 0x7b, 0xbd, 0x90, 0xc0, 0x00, 0x00}};
  const Predictor predictors[2] = {Predictor::kSpatial, Predictor::kNone};
  for (int p = 0; p < 2; ++p) {
    CoefficientCoder enc(topo, predictors[p], kernels::ScalarKernels());
    const std::vector<uint8_t> bytes = enc.Encode(subbands, q.data());
    EXPECT_EQ(bytes, fixed[p]) << "predictor " << p << ": " << AsLiteral(bytes);
    CoefficientCoder dec(topo, predictors[p], kernels::ScalarKernels());
    std::vector<int32_t> back(3 * pitch, 77);
    ASSERT_TRUE(dec.Decode(subbands, fixed[p].data(), fixed[p].size(), back.data()).ok()) << p;
    for (size_t i = 0; i < lanes; ++i) {
      EXPECT_EQ(back[pitch + i], sample1[i]) << "predictor " << p << " sample 1 lane " << i;
      EXPECT_EQ(back[2 * pitch + i], sample2[i]) << "predictor " << p << " sample 2 lane " << i;
    }
  }
}

}  // namespace
}  // namespace mcw
