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
  // encoder clamps larger ones, which then do not decode to the input.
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
  const std::vector<uint8_t> bytes = EncodeDisplacements(disp, frames, clusters);
  std::vector<int32_t> back;
  ASSERT_TRUE(DecodeDisplacements(bytes.data(), bytes.size(), frames, clusters, &back).ok());
  EXPECT_EQ(back, disp);
  EXPECT_FALSE(DecodeDisplacements(bytes.data(), bytes.size() / 2, frames, clusters, &back).ok());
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
  const std::vector<uint8_t> bytes = EncodeDisplacements(disp, frames, clusters);
  EXPECT_EQ(bytes, fixed) << AsLiteral(bytes);
  std::vector<int32_t> back;
  ASSERT_TRUE(DecodeDisplacements(fixed.data(), fixed.size(), frames, clusters, &back).ok());
  for (size_t i = 0; i < disp.size(); ++i) EXPECT_EQ(back[i], disp[i]) << "value " << i;
}

}  // namespace
}  // namespace mcw
