// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Lossless side information: labels, displacements, connectivity.
#include <gtest/gtest.h>

#include <array>
#include <random>

#include "pipeline/entropy/connectivity.h"
#include "pipeline/entropy/side_info.h"
#include "pipeline/model/topology.h"
#include "tests/test_util.h"

namespace mcw {
namespace {

TEST(SideInfo, LabelsRoundTrip) {
  Sequence s = test::MakeWaveSequence(10, 1);
  Topology topo = BuildTopology(s.mesh);
  // Canonical labels: stripes in traversal order, plus a scattered one.
  std::vector<uint32_t> label(topo.V);
  uint32_t next = 0;
  std::vector<uint32_t> remap(8, UINT32_MAX);
  for (uint32_t v : topo.order) {
    uint32_t raw = (v % 10) / 3 + (v == 55 ? 4 : 0);
    if (remap[raw] == UINT32_MAX) remap[raw] = next++;
    label[v] = remap[raw];
  }
  auto bytes = EncodeLabels(topo, label, next);
  std::vector<uint32_t> back;
  ASSERT_TRUE(DecodeLabels(topo, bytes.data(), bytes.size(), next, &back).ok());
  EXPECT_EQ(back, label);
  // A wrong cluster count is detected.
  EXPECT_FALSE(DecodeLabels(topo, bytes.data(), bytes.size(), next + 1, &back).ok());
}

TEST(SideInfo, DisplacementsRoundTrip) {
  std::mt19937 rng(2);
  std::uniform_int_distribution<int32_t> d(-100000, 100000);
  const uint32_t frames = 17, clusters = 5;
  std::vector<int32_t> disp(frames * clusters * 3);
  for (auto& x : disp) x = d(rng);
  auto encoded = EncodeDisplacements(disp, frames, clusters);
  ASSERT_TRUE(encoded.ok()) << encoded.status().ToString();
  const std::vector<uint8_t>& bytes = *encoded;
  std::vector<int32_t> back;
  ASSERT_TRUE(DecodeDisplacements(bytes.data(), bytes.size(), frames, clusters, &back).ok());
  EXPECT_EQ(back, disp);
}

// Two triangles sharing edge 1-2, then a quad 2-1-4-5 on the far side.
TEST(Topology, RingsTraversalAndParallelograms) {
  Mesh m;
  m.vertex_count = 6;
  // (Set directly: GCC 12 warns falsely on AddFace into an empty mesh.)
  m.face_vertices = {0, 1, 2, 2, 1, 3, 3, 1, 4, 5};
  m.face_offsets = {0, 3, 6, 10};
  const Topology t = BuildTopology(m);
  // Rings: sorted, without duplicates; the quad adds its sides, not its diagonal.
  auto ring_is = [&](uint32_t v, std::initializer_list<uint32_t> want) {
    return t.ring_size(v) == want.size() &&
           std::equal(want.begin(), want.end(), t.ring.begin() + t.ring_offsets[v]);
  };
  EXPECT_TRUE(ring_is(1, {0, 2, 3, 4}));
  EXPECT_TRUE(ring_is(3, {1, 2, 5}));
  for (uint32_t v = 0; v < 6; ++v) EXPECT_EQ(t.order[v], v);
  // Vertex 3: triangle (3, 2, 1) faces (2, 1, 0) across edge 1-2: 2 + 1 - 0.
  ASSERT_GE(t.para_offsets[4] - t.para_offsets[3], 1u);
  const uint32_t* p = &t.para[3 * size_t(t.para_offsets[3])];
  EXPECT_EQ((std::array<uint32_t, 3>{p[0], p[1], p[2]}), (std::array<uint32_t, 3>{2, 1, 0}));
  // Vertex 5: fan triangle (3, 4, 5) faces (3, 1, 4) across the diagonal 3-4.
  bool across_diagonal = false;
  for (uint32_t i = t.para_offsets[5]; i < t.para_offsets[6]; ++i) {
    const uint32_t* q = &t.para[3 * size_t(i)];
    across_diagonal |= std::min(q[0], q[1]) == 3 && std::max(q[0], q[1]) == 4 && q[2] == 1;
  }
  EXPECT_TRUE(across_diagonal);
}

TEST(Topology, ALoneTriangleHasNoParallelograms) {
  Mesh m;
  m.vertex_count = 4;  // vertex 3 in no face
  m.face_vertices = {0, 1, 2};
  m.face_offsets = {0, 3};
  const Topology t = BuildTopology(m);
  EXPECT_TRUE(t.para.empty());
  for (uint32_t o : t.para_offsets) EXPECT_EQ(o, 0u);
  EXPECT_EQ(t.components, 2u);
}

TEST(Connectivity, PolygonsAndOrderKept) {
  Sequence s = test::MakeWaveSequence(9, 1);  // has a quad
  auto bytes = EncodeConnectivity(s.mesh);
  Mesh back;
  ASSERT_TRUE(DecodeConnectivity(bytes.data(), bytes.size(), s.mesh.vertex_count,
                                 s.mesh.face_count(), s.mesh.face_vertices.size(), &back)
                  .ok());
  EXPECT_EQ(back, s.mesh);
  // Header counts that disagree with the stream are errors, not crashes.
  EXPECT_FALSE(DecodeConnectivity(bytes.data(), bytes.size(), s.mesh.vertex_count,
                                  s.mesh.face_count() + 1, s.mesh.face_vertices.size() + 3, &back)
                   .ok());
  EXPECT_FALSE(DecodeConnectivity(bytes.data(), bytes.size() / 2, s.mesh.vertex_count,
                                  s.mesh.face_count(), s.mesh.face_vertices.size(), &back)
                   .ok());
}

TEST(Connectivity, RealMeshesRoundTrip) {
  MCW_REQUIRE_DATA();
  for (const char* name : {"cow.obj", "horse-gallop.obj", "samba.obj", "soldier-walk.obj",
                           "robot-dance.obj", "fox.obj"}) {
    auto m = ReadObj(test::DataPath(name));
    ASSERT_TRUE(m.ok());
    auto bytes = EncodeConnectivity(m->mesh);
    Mesh back;
    ASSERT_TRUE(DecodeConnectivity(bytes.data(), bytes.size(), m->mesh.vertex_count,
                                   m->mesh.face_count(), m->mesh.face_vertices.size(), &back)
                    .ok())
        << name;
    EXPECT_EQ(back, m->mesh) << name;
  }
}

}  // namespace
}  // namespace mcw
