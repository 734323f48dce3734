// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// OBJ meshes and OBJ frame folders.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <sstream>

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
    std::filesystem::copy_file(dir / ("frames/" + std::string(src)),
                               dir / ("nat/mesh_" + std::to_string(f + 1) + ".obj"));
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

namespace mcw {
namespace {

using test::TempDir;

// An OBJ as exporters write it: a material library, an object, the tables,
// groups, materials and smoothing groups between faces, every corner form.
constexpr const char* kAttributedObj =
    "mtllib things.mtl\n"
    "o Thing\n"
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 1\n"
    "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.25\n"
    "vn 0 0 1\nvn 0 -0.6 0.8\nvn 0.8 0 0.6\n"
    "g base\n"
    "usemtl stone\n"
    "s off\n"
    "f 1/1/1 2/2/1 3/3/1 4/4/1\n"
    "g roof\n"
    "usemtl slate\n"
    "s 1\n"
    "f 1/1/2 2/2/2 5/5/2\n"
    "f 2//3 3//3 5//3\n"
    "f 3/3 4/4 5/5\n"
    "f 4 1 5\n";

// The lines of `text` that are not comments, `v` or blank.
std::vector<std::string> AttributeLines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("v ", 0) == 0) continue;
    out.push_back(line);
  }
  return out;
}

TEST(ObjAttributes, ReadKeepsTablesCornersAndStatementsInOrder) {
  TempDir dir;
  test::WriteBytes(dir / "m.obj", kAttributedObj);
  auto m = ReadObj(dir / "m.obj");
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  const MeshAttributes& a = m->attributes;
  EXPECT_TRUE(m->warnings.empty());
  ASSERT_EQ(a.uvs.size(), 10u);
  EXPECT_EQ(a.uvs[9], 0.25f);
  ASSERT_EQ(a.normals.size(), 9u);
  EXPECT_EQ(a.normals[4], -0.6f);
  ASSERT_EQ(a.uv_corners.size(), m->mesh.face_vertices.size());
  ASSERT_EQ(a.normal_corners.size(), m->mesh.face_vertices.size());
  // Face 2 (corners 7..9) is v//vn, face 4 (13..15) has neither.
  EXPECT_EQ(a.uv_corners[7], MeshAttributes::kNone);
  EXPECT_EQ(a.normal_corners[7], 2u);
  EXPECT_EQ(a.uv_corners[12], 4u);
  EXPECT_EQ(a.normal_corners[12], MeshAttributes::kNone);
  EXPECT_EQ(a.uv_corners[15], MeshAttributes::kNone);
  using K = MeshAttributes::Kind;
  const std::vector<MeshAttributes::Statement> want = {{0, K::kMaterialLibrary, "things.mtl"},
                                                       {0, K::kObject, "Thing"},
                                                       {0, K::kGroup, "base"},
                                                       {0, K::kMaterial, "stone"},
                                                       {0, K::kSmoothing, "off"},
                                                       {1, K::kGroup, "roof"},
                                                       {1, K::kMaterial, "slate"},
                                                       {1, K::kSmoothing, "1"}};
  EXPECT_EQ(a.statements, want);
}

TEST(ObjAttributes, WriteReadRoundTripGivesTheSameStatementsAndCorners) {
  TempDir dir;
  test::WriteBytes(dir / "m.obj", kAttributedObj);
  auto m = ReadObj(dir / "m.obj");
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  ASSERT_TRUE(WriteObj(dir / "out.obj", m->mesh, m->positions.data(), false, &m->attributes).ok());
  auto back = ReadObj(dir / "out.obj");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->mesh, m->mesh);
  EXPECT_EQ(back->attributes, m->attributes);
  // Line for line the same (numbers in shortest form, as here, are written
  // as they were; `mtllib` and `o` lead the file as they do in the source).
  EXPECT_EQ(AttributeLines(test::ReadBytes(dir / "out.obj")), AttributeLines(kAttributedObj));
}

TEST(ObjAttributes, AStatementValueIsWrittenOnOneLine) {
  TempDir dir;
  Sequence s = test::MakeWaveSequence(3, 1);
  s.attributes.statements = {{0, MeshAttributes::Kind::kMaterial, "two\nlines\r"}};
  ASSERT_TRUE(WriteObj(dir / "m.obj", s.mesh, s.frame(0), false, &s.attributes).ok());
  auto m = ReadObj(dir / "m.obj");
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  ASSERT_EQ(m->attributes.statements.size(), 1u);
  EXPECT_EQ(m->attributes.statements[0].value, "two lines");
  EXPECT_TRUE(m->warnings.empty());
}

TEST(ObjAttributes, StatementsItCannotKeepAreNamedInWarnings) {
  TempDir dir;
  test::WriteBytes(dir / "m.obj",
                   "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0 0.5\nvt 1 0 0\nvp 0.5\n"
                   "l 1 2\nl 2 3\np 1\nf 1 2 3\ncstype bspline\n# a comment is not data\n");
  auto m = ReadObj(dir / "m.obj");
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  std::string all;
  for (const std::string& w : m->warnings) all += w + "\n";
  EXPECT_EQ(m->warnings.size(), 5u) << all;
  EXPECT_NE(all.find("m.obj: 1 `vt` with a third coordinate w other than 0 (first at line 4)"),
            std::string::npos)
      << all;
  EXPECT_NE(all.find("2 `l` statements (first at line 7) not kept"), std::string::npos) << all;
  EXPECT_NE(all.find("1 `p` statement (first at line 9)"), std::string::npos) << all;
  EXPECT_NE(all.find("`vp`"), std::string::npos) << all;
  EXPECT_NE(all.find("`cstype`"), std::string::npos) << all;
  EXPECT_EQ(all.find("comment"), std::string::npos) << all;
  // A PC2's mesh passes its warnings on to the reader.
  Sequence s = test::MakeWaveSequence(3, 3);  // 9 vertices
  test::WriteBytes(
      dir / "c.obj",
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 2 0 0\nv 2 1 0\nv 0 2 0\nv 1 2 0\nv 2 2 0\n"
      "f 1 2 3\nl 1 4\n");
  auto r = MakeMemoryReader(s);
  ASSERT_TRUE(WriteSequence(*r, dir / "c.pc2", {.overwrite = false, .write_mesh = false}).ok());
  auto pc2 = OpenSequence(dir / "c.pc2");
  ASSERT_TRUE(pc2.ok()) << pc2.status().ToString();
  ASSERT_EQ((*pc2)->warnings().size(), 1u);
  EXPECT_NE((*pc2)->warnings()[0].find("c.obj: 1 `l` statement"), std::string::npos);
}

TEST(ObjAttributes, CornerIndexBeyondItsTableIsAnErrorNamingTheFile) {
  TempDir dir;
  test::WriteBytes(dir / "m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n");
  auto m = ReadObj(dir / "m.obj");
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.status().code(), StatusCode::kBadInput);
  EXPECT_NE(m.status().message().find("m.obj: a face corner uses `vt` 2, the file has 1"),
            std::string::npos)
      << m.status().message();
  test::WriteBytes(dir / "n.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//-2 3//1\n");
  auto n = ReadObj(dir / "n.obj");
  ASSERT_FALSE(n.ok());
  EXPECT_NE(n.status().message().find("n.obj:5: `vn` index"), std::string::npos)
      << n.status().message();
}

TEST(ObjAttributes, CacheMeshAndFrameFoldersCarryTheAttributes) {
  TempDir dir;
  test::WriteBytes(dir / "m.obj", kAttributedObj);
  auto m = ReadObj(dir / "m.obj");
  ASSERT_TRUE(m.ok());
  // A PC2 beside its OBJ: the OBJ's attributes; written out, the mesh beside keeps them.
  Sequence s;
  s.mesh = m->mesh;
  s.has_mesh = true;
  s.attributes = m->attributes;
  s.vertex_count = m->mesh.vertex_count;
  s.frame_count = 3;
  for (int f = 0; f < 3; ++f)
    s.positions.insert(s.positions.end(), m->positions.begin(), m->positions.end());
  auto r = MakeMemoryReader(s);
  ASSERT_TRUE(WriteSequence(*r, dir / "a.pc2").ok());
  auto pc2 = OpenSequence(dir / "a.pc2");
  ASSERT_TRUE(pc2.ok()) << pc2.status().ToString();
  EXPECT_EQ((*pc2)->attributes(), m->attributes);
  // OBJ frames: every frame written with them; read back, the first frame's.
  ASSERT_TRUE(WriteSequence(*r, dir / "frames/").ok());
  EXPECT_EQ(AttributeLines(test::ReadBytes(dir / "frames/0002.obj")),
            AttributeLines(kAttributedObj));
  auto frames = OpenSequence(dir / "frames");
  ASSERT_TRUE(frames.ok()) << frames.status().ToString();
  EXPECT_EQ((*frames)->attributes(), m->attributes);
  // A later frame with other counts: one warning once it is read.
  std::string third = kAttributedObj;
  third += "vt 0.5 0.5\n";
  test::WriteBytes(dir / "frames/0003.obj", third);
  auto again = OpenSequence(dir / "frames");
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE((*again)->warnings().empty());
  auto all = ReadAll(**again);
  ASSERT_TRUE(all.ok()) << all.status().ToString();
  ASSERT_EQ((*again)->warnings().size(), 1u);
  EXPECT_NE((*again)->warnings()[0].find(
                "0003.obj: its vt/vn/statement counts (6/3/8) differ from 0001.obj's (5/3/8)"),
            std::string::npos)
      << (*again)->warnings()[0];
}

}  // namespace
}  // namespace mcw
