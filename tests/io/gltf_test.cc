// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// glTF bakes of the three real files: frame counts, finiteness, welding, and
// agreement with the caches baked independently for ../shared/data.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "io/io.h"
#include "tests/test_util.h"

namespace mcw {
namespace {

struct Bake {
  const char* glb;
  const char* clip;
  uint32_t frames;  // floor(duration * 30) + 1 of the clip (the duration within a float32 step)
  uint32_t raw_vertices;  // the GLB's vertices
  const char* reference;  // the welded bake in ../shared/data
  uint32_t
      reference_frames;  // its frames: RobotExpressive's was baked without its last key's frame
};

const Bake kBakes[] = {
    {"gltf/Fox.glb", "", 479, 1728, "fox.pc2", 479},
    {"gltf/Soldier.glb", "Walk", 31, 7434, "soldier-walk.pc2", 31},
    // Dance's last key is at 3.33333325 s (100 / 30 as a float32): frame 100.
    {"gltf/RobotExpressive.glb", "Dance", 101, 7214, "robot-dance.pc2", 100},
};

TEST(RealData, GltfBakesHaveThirtyFpsFrameCountsAndFinitePositions) {
  MCW_REQUIRE_DATA();
  for (const Bake& b : kBakes) {
    OpenOptions o;
    o.clip = b.clip;
    auto r = OpenSequence(test::DataPath(b.glb), o);
    ASSERT_TRUE(r.ok()) << b.glb << ": " << r.status().ToString();
    EXPECT_EQ((*r)->frame_count(), b.frames) << b.glb;
    EXPECT_EQ((*r)->vertex_count(), b.raw_vertices) << b.glb;
    auto seq = ReadAll(**r);  // fails on any NaN/Inf
    ASSERT_TRUE(seq.ok()) << seq.status().ToString();
    for (float x : seq->positions) ASSERT_TRUE(std::isfinite(x));
  }
}

TEST(RealData, WeldedGltfBakesMatchTheReferenceCaches) {
  MCW_REQUIRE_DATA();
  for (const Bake& b : kBakes) {
    OpenOptions o;
    o.clip = b.clip;
    o.weld = true;
    auto r = OpenSequence(test::DataPath(b.glb), o);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    auto ref = OpenSequence(test::DataPath(b.reference));
    ASSERT_TRUE(ref.ok());
    auto got = ReadAll(**r);
    auto want = ReadAll(**ref);
    ASSERT_TRUE(got.ok() && want.ok());
    ASSERT_EQ(got->vertex_count, want->vertex_count) << b.glb;
    ASSERT_EQ(want->frame_count, b.reference_frames) << b.glb;
    ASSERT_EQ(got->frame_count, b.frames) << b.glb;
    EXPECT_EQ(got->mesh, want->mesh) << b.glb;
    // Same poses up to float rounding of a different evaluation order, over
    // the frames the reference has.
    float scale = 0, maxdiff = 0;
    for (size_t i = 0; i < want->positions.size(); ++i) {
      scale = std::max(scale, std::abs(want->positions[i]));
      maxdiff = std::max(maxdiff, std::abs(got->positions[i] - want->positions[i]));
    }
    EXPECT_LT(maxdiff, 1e-5f * scale) << b.glb;
  }
}

TEST(RealData, FoxWithoutWeldKeepsTheGlbVertices) {
  MCW_REQUIRE_DATA();
  auto r = OpenSequence(test::DataPath("gltf/Fox.glb"));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ((*r)->vertex_count(), 1728u);
  EXPECT_EQ((*r)->mesh().face_count(), 576u);
}

TEST(RealData, UnknownClipListsTheClips) {
  MCW_REQUIRE_DATA();
  OpenOptions o;
  o.clip = "Moonwalk";
  auto r = OpenSequence(test::DataPath("gltf/RobotExpressive.glb"), o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kBadInput);
  EXPECT_NE(r.status().message().find("Dance"), std::string::npos);
}

TEST(RealData, OtherFrameRatesScaleTheFrameCount) {
  MCW_REQUIRE_DATA();
  OpenOptions o;
  o.clip = "Walk";
  o.fps = 60;
  auto r = OpenSequence(test::DataPath("gltf/Soldier.glb"), o);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ((*r)->frame_count(), 61u);
}

}  // namespace
}  // namespace mcw

namespace mcw {
namespace {

// A hand-made .gltf (external .bin) exercising what the real files do not:
// STEP and CUBICSPLINE samplers and animated morph-target weights.
class SyntheticGltf : public ::testing::Test {
 protected:
  void SetUp() override {
    std::vector<float> f = {
        0, 0, 0, 1,  0, 0, 0, 1, 0,  // 0: positions (3 x VEC3)
        0, 0, 1, 0,  0, 1, 0, 0, 1,  // 36: morph target POSITION deltas
        0, 1,                        // 72: key times
        0, 0, 0, 10, 0, 0,           // 80: STEP translations
        0, 1,                        // 104: weights (1 target, 2 keys)
        0, 0, 0, 0,  0, 0, 2, 0, 0,  // 112: cubic key 0: in, value, out
        0, 0, 0, 1,  0, 0, 0, 0, 0,  // 148: cubic key 1: in, value, out
    };
    std::string bin(reinterpret_cast<const char*>(f.data()), f.size() * 4);
    test::WriteBytes(dir_ / "buf.bin", bin);
    const std::string json = R"({
 "asset": {"version": "2.0"},
 "buffers": [{"uri": "buf.bin", "byteLength": 184}],
 "bufferViews": [
  {"buffer": 0, "byteOffset": 0, "byteLength": 36},
  {"buffer": 0, "byteOffset": 36, "byteLength": 36},
  {"buffer": 0, "byteOffset": 72, "byteLength": 8},
  {"buffer": 0, "byteOffset": 80, "byteLength": 24},
  {"buffer": 0, "byteOffset": 104, "byteLength": 8},
  {"buffer": 0, "byteOffset": 112, "byteLength": 72}],
 "accessors": [
  {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
  {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,1], "max": [0,0,1]},
  {"bufferView": 2, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0], "max": [1]},
  {"bufferView": 3, "componentType": 5126, "count": 2, "type": "VEC3"},
  {"bufferView": 4, "componentType": 5126, "count": 2, "type": "SCALAR"},
  {"bufferView": 5, "componentType": 5126, "count": 6, "type": "VEC3"}],
 "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "targets": [{"POSITION": 1}]}], "weights": [0]}],
 "nodes": [{"mesh": 0}],
 "scenes": [{"nodes": [0]}],
 "scene": 0,
 "animations": [
  {"name": "step", "samplers": [
     {"input": 2, "output": 3, "interpolation": "STEP"},
     {"input": 2, "output": 4, "interpolation": "LINEAR"}],
   "channels": [
     {"sampler": 0, "target": {"node": 0, "path": "translation"}},
     {"sampler": 1, "target": {"node": 0, "path": "weights"}}]},
  {"name": "cubic", "samplers": [{"input": 2, "output": 5, "interpolation": "CUBICSPLINE"}],
   "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}]}]
})";
    test::WriteBytes(dir_ / "t.gltf", json);
  }

  Sequence Bake(const std::string& clip) {
    OpenOptions o;
    o.clip = clip;
    o.fps = 4;
    auto r = OpenSequence(dir_ / "t.gltf", o);
    EXPECT_TRUE(r.ok()) << r.status().ToString();
    if (!r.ok()) return {};
    auto s = ReadAll(**r);
    EXPECT_TRUE(s.ok()) << s.status().ToString();
    return s.ok() ? std::move(*s) : Sequence{};
  }

  test::TempDir dir_;
};

TEST_F(SyntheticGltf, StepTranslationAndLinearMorphWeights) {
  Sequence s = Bake("step");
  ASSERT_EQ(s.frame_count, 5u);          // t = 0, .25, .5, .75, 1
  EXPECT_FLOAT_EQ(s.frame(2)[0], 0.f);   // STEP holds the first key before t = 1
  EXPECT_FLOAT_EQ(s.frame(2)[2], 0.5f);  // weight 0.5 of the +z target
  EXPECT_FLOAT_EQ(s.frame(4)[0], 10.f);
  EXPECT_FLOAT_EQ(s.frame(4)[2], 1.f);
  EXPECT_FLOAT_EQ(s.frame(4)[3], 11.f);  // vertex 1 moved with the node
}

TEST_F(SyntheticGltf, CubicSplineUsesTangentsScaledByTheKeyInterval) {
  Sequence s = Bake("cubic");
  ASSERT_EQ(s.frame_count, 5u);
  // Hermite at s = 0.5: h10 * 1 * 2 + h01 * 1 = 0.125 * 2 + 0.5.
  EXPECT_FLOAT_EQ(s.frame(2)[0], 0.75f);
  EXPECT_FLOAT_EQ(s.frame(4)[0], 1.f);
  EXPECT_FLOAT_EQ(s.frame(0)[0], 0.f);
}

// Key times are seconds from the clip's start; all-negative ones once gave a
// negative frame count cast to unsigned (found by the glTF fuzzer).
TEST_F(SyntheticGltf, NegativeKeyTimesAreRejected) {
  std::string bin = test::ReadBytes(dir_ / "buf.bin");
  const float times[2] = {-11.f, -1.f};
  std::memcpy(bin.data() + 72, times, sizeof times);
  test::WriteBytes(dir_ / "buf.bin", bin);
  OpenOptions o;
  o.clip = "step";
  auto r = OpenSequence(dir_ / "t.gltf", o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kBadInput);
  EXPECT_NE(r.status().message().find("negative"), std::string::npos) << r.status().ToString();
  EXPECT_NE(r.status().message().find("t.gltf"), std::string::npos) << r.status().ToString();
}

// A clip's length comes from its key times: one absurdly late key must not
// ask for days of baking.
TEST_F(SyntheticGltf, ClipsLongerThanTheBakeLimitAreRejected) {
  std::string bin = test::ReadBytes(dir_ / "buf.bin");
  const float times[2] = {0.f, 1e7f};  // 4e7 frames at 4 fps
  std::memcpy(bin.data() + 72, times, sizeof times);
  test::WriteBytes(dir_ / "buf.bin", bin);
  OpenOptions o;
  o.clip = "step";
  o.fps = 4;
  auto r = OpenSequence(dir_ / "t.gltf", o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kBadInput);
  EXPECT_NE(r.status().message().find("too long"), std::string::npos) << r.status().ToString();
  // The limit is an option: the fixture's own 5-frame clip passes at 5, not at 4.
  bin = test::ReadBytes(dir_ / "buf.bin");
  const float ok_times[2] = {0.f, 1.f};
  std::memcpy(bin.data() + 72, ok_times, sizeof ok_times);
  test::WriteBytes(dir_ / "buf.bin", bin);
  o.max_bake_frames = 5;
  EXPECT_TRUE(OpenSequence(dir_ / "t.gltf", o).ok());
  o.max_bake_frames = 4;
  EXPECT_FALSE(OpenSequence(dir_ / "t.gltf", o).ok());
}

// A clip whose last key is 284 / 30 s, stored as the float32 9.4666662:
// its end pose is frame 284 at 30 fps (285 frames), not lost to rounding
// (9.4666662 * 30 = 283.99999).
TEST_F(SyntheticGltf, TheLastKeyIsBakedDespiteFloat32Rounding) {
  std::string bin = test::ReadBytes(dir_ / "buf.bin");
  const float times[2] = {0.f, 9.4666662f};
  ASSERT_LT(double(times[1]) * 30, 284.0);  // the rounding the bake must see through
  std::memcpy(bin.data() + 72, times, sizeof times);
  test::WriteBytes(dir_ / "buf.bin", bin);
  OpenOptions o;
  o.clip = "step";
  o.fps = 30;
  auto r = OpenSequence(dir_ / "t.gltf", o);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ((*r)->frame_count(), 285u);
  auto s = ReadAll(**r);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_FLOAT_EQ(s->frame(284)[0], 10.f);  // the last STEP key's translation
  EXPECT_FLOAT_EQ(s->frame(283)[0], 0.f);
  // A key just short of a frame time by more than float32 rounding does not
  // gain a frame: 9.46 s -> floor(283.8) + 1 = 284 frames.
  const float early[2] = {0.f, 9.46f};
  std::memcpy(bin.data() + 72, early, sizeof early);
  test::WriteBytes(dir_ / "buf.bin", bin);
  auto r2 = OpenSequence(dir_ / "t.gltf", o);
  ASSERT_TRUE(r2.ok()) << r2.status().ToString();
  EXPECT_EQ((*r2)->frame_count(), 284u);
}

// An animation output with no values (found by the glTF fuzzer: sampling it
// indexed an empty array).
TEST_F(SyntheticGltf, EmptyAnimationOutputIsRejected) {
  std::string json = test::ReadBytes(dir_ / "t.gltf");
  const std::string weights = R"("bufferView": 4, "componentType": 5126, "count": 2)";
  const size_t at = json.find(weights);
  ASSERT_NE(at, std::string::npos);
  json.replace(at, weights.size(), R"("bufferView": 4, "componentType": 5126, "count": 0)");
  test::WriteBytes(dir_ / "t.gltf", json);
  OpenOptions o;
  o.clip = "step";
  auto r = OpenSequence(dir_ / "t.gltf", o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kBadInput) << r.status().ToString();
}

}  // namespace
}  // namespace mcw

namespace mcw {
namespace {

// UVs (TEXCOORD_0), bind-pose normals and material names are kept as the
// mesh's static attributes, per corner of the faces the reader produces
// (welded or not); what is not kept is named in a warning.
TEST(RealData, GltfStaticAttributesFollowTheFacesWeldedOrNot) {
  MCW_REQUIRE_DATA();
  for (bool weld : {false, true}) {
    OpenOptions o;
    o.clip = "Walk";
    o.weld = weld;
    auto r = OpenSequence(test::DataPath("gltf/Soldier.glb"), o);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    const Mesh& m = (*r)->mesh();
    const MeshAttributes& a = (*r)->attributes();
    ASSERT_EQ(a.uv_corners.size(), m.face_vertices.size()) << weld;
    ASSERT_EQ(a.normal_corners.size(), m.face_vertices.size()) << weld;
    EXPECT_EQ(a.uvs.size(), size_t(7434) * 2);  // one per vertex of the file
    EXPECT_EQ(a.normals.size(), size_t(7434) * 3);
    for (size_t c = 0; c < a.uv_corners.size(); ++c) {
      ASSERT_LT(a.uv_corners[c], a.uvs.size() / 2);
      ASSERT_LT(a.normal_corners[c], a.normals.size() / 3);
    }
    // Two primitives, two materials; the second starts where the first mesh's faces end.
    ASSERT_EQ(a.statements.size(), 2u);
    EXPECT_EQ(a.statements[0].value, "VanguardBodyMat");
    EXPECT_EQ(a.statements[0].before_face, 0u);
    EXPECT_EQ(a.statements[1].value, "Vanguard_VisorMat");
    EXPECT_EQ(a.statements[1].kind, MeshAttributes::Kind::kMaterial);
    EXPECT_GT(a.statements[1].before_face, 0u);
    EXPECT_LT(a.statements[1].before_face, m.face_count());
    // A normal is unit length, and a corner's normal is that of its vertex
    // in the unwelded file (the weld keeps the corner's own).
    const float* n = &a.normals[3 * size_t(a.normal_corners[0])];
    EXPECT_NEAR(n[0] * n[0] + n[1] * n[1] + n[2] * n[2], 1.0, 1e-3);
    if (!weld) {
      for (size_t c = 0; c < m.face_vertices.size(); ++c)
        ASSERT_EQ(a.uv_corners[c], m.face_vertices[c]);
    }
    std::string warnings;
    for (const std::string& w : (*r)->warnings()) warnings += w + "\n";
    EXPECT_NE(warnings.find("TEXCOORD_1"), std::string::npos) << warnings;
    EXPECT_NE(warnings.find("skins"), std::string::npos) << warnings;
  }
}

}  // namespace
}  // namespace mcw
