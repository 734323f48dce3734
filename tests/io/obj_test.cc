// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// OBJ meshes and OBJ frame folders.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>

#include "io/io.h"
#include "tests/test_util.h"

namespace mcw {
namespace {

using test::TempDir;

TEST(Obj, ParsesEveryFaceFormAndKeepsPolygons) {
  TempDir dir;
  test::WriteBytes(dir / "m.obj",
                   "# comment\r\n"
                   "o thing\n"
                   "v 0 0 0\n"
                   "v 1 0 0\n"
                   "v +1 1 0\n"
                   "v 0 1 0.5e1\n"
                   "vt 0 0\nvn 0 0 1\n"
                   "f 1 2 3\n"
                   "f 1/1 3/1 4/1\n"
                   "f 1//1 2//1 4//1\n"
                   "f 1/1/1 2/1/1 3/1/1 4/1/1\n"
                   "f -4 -3 -1\n");
  auto m = ReadObj(dir / "m.obj");
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(m->mesh.vertex_count, 4u);
  ASSERT_EQ(m->mesh.face_count(), 5u);
  EXPECT_EQ(m->mesh.face_size(3), 4u);
  EXPECT_EQ(m->mesh.face(1)[2], 3u);
  EXPECT_EQ(m->mesh.face(4)[0], 0u);
  EXPECT_EQ(m->mesh.face(4)[2], 3u);
  EXPECT_EQ(m->positions[11], 5.0f);
  EXPECT_EQ(m->positions[6], 1.0f);
}

TEST(ObjFrames, NaturalSortAndRoundTrip) {
  TempDir dir;
  Sequence s = test::MakeWaveSequence(4, 12);
  auto reader = MakeMemoryReader(s);
  ASSERT_TRUE(WriteSequence(*reader, dir / "frames/").ok());
  // Rename to names whose plain sort is wrong: f1, f2, ... f12 (f10 < f2 as text).
  std::filesystem::create_directory(dir / "nat");
  for (uint32_t f = 0; f < 12; ++f) {
    char src[32];
    std::snprintf(src, sizeof src, "%04u.obj", f + 1);
    std::filesystem::copy_file(dir / ("frames/" + std::string(src)), dir / ("nat/mesh_" + std::to_string(f + 1) + ".obj"));
  }
  test::WriteBytes(dir / "nat/.hidden.obj", "garbage");
  test::WriteBytes(dir / "nat/notes.txt", "not a frame");
  auto back = OpenSequence(dir / "nat");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ((*back)->frame_count(), 12u);
  EXPECT_EQ((*back)->info().frame_names[1], "mesh_2.obj");
  EXPECT_EQ((*back)->info().frame_names[9], "mesh_10.obj");
  EXPECT_EQ((*back)->mesh(), s.mesh);
  auto seq = ReadAll(**back);
  ASSERT_TRUE(seq.ok()) << seq.status().ToString();
  EXPECT_EQ(0, std::memcmp(seq->positions.data(), s.positions.data(), s.positions.size() * 4));
  // Writing it out again keeps the source's names.
  ASSERT_TRUE(WriteSequence(**back, dir / "again").ok());
  EXPECT_TRUE(std::filesystem::exists(dir / "again/mesh_10.obj"));
}

TEST(ObjFrames, DifferentFacesNameTheFileAndLine) {
  TempDir dir;
  std::filesystem::create_directory(dir / "seq");
  const std::string head = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n";
  test::WriteBytes(dir / "seq/1.obj", head + "f 1 2 3\nf 2 4 3\n");
  test::WriteBytes(dir / "seq/2.obj", head + "f 1 2 3\nf 2 4 3\n");
  test::WriteBytes(dir / "seq/3.obj", head + "f 1 2 3\nf 2 3 4\n");
  auto r = OpenSequence(dir / "seq");
  ASSERT_TRUE(r.ok());
  auto seq = ReadAll(**r);
  ASSERT_FALSE(seq.ok());
  EXPECT_EQ(seq.status().code(), StatusCode::kBadInput);
  EXPECT_NE(seq.status().message().find("3.obj:6"), std::string::npos) << seq.status().message();
}

TEST(RealData, HorseGallopObjFramesEqualThePc2) {
  MCW_REQUIRE_DATA();
  auto objs = OpenSequence(test::DataPath("objseq/horse-gallop"));
  ASSERT_TRUE(objs.ok()) << objs.status().ToString();
  auto pc2 = OpenSequence(test::DataPath("horse-gallop.pc2"));
  ASSERT_TRUE(pc2.ok());
  auto a = ReadAll(**objs);
  auto b = ReadAll(**pc2);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->frame_count, 48u);
  ASSERT_EQ(a->vertex_count, b->vertex_count);
  ASSERT_EQ(a->frame_count, b->frame_count);
  EXPECT_EQ(0, std::memcmp(a->positions.data(), b->positions.data(), a->positions.size() * 4));
  EXPECT_EQ(a->mesh, b->mesh);
}

}  // namespace
}  // namespace mcw
