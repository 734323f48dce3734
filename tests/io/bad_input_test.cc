// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Every kind of bad input gets a clear error naming the file, with the
// bad-input codes (exit 65 at the CLI).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>

#include "io/io.h"
#include "tests/test_util.h"

namespace mcw {
namespace {

using test::TempDir;

bool IsBadInput(const Status& s) {
  return s.code() == StatusCode::kBadInput || s.code() == StatusCode::kTruncated;
}

// Writes a valid little cache of the wave sequence and returns its bytes.
std::string ValidCache(const TempDir& dir, const std::string& name) {
  Sequence s = test::MakeWaveSequence(3, 4);
  auto r = MakeMemoryReader(s);
  WriteOptions w;
  w.overwrite = true;
  EXPECT_TRUE(WriteSequence(*r, dir / name, w).ok());
  return test::ReadBytes(dir / name);
}

// Opens and reads everything; returns the first failure.
Status OpenAndRead(const std::string& path, OpenOptions o = {}) {
  auto r = OpenSequence(path, o);
  if (!r.ok()) return r.status();
  auto s = ReadAll(**r);
  return s.ok() ? Status::Ok() : s.status();
}

TEST(BadInput, TruncatedPc2AndMdd) {
  TempDir dir;
  for (const char* name : {"a.pc2", "a.mdd"}) {
    std::string b = ValidCache(dir, name);
    test::WriteBytes(dir / name, b.substr(0, b.size() - 5));
    Status s = OpenAndRead(dir / name);
    EXPECT_EQ(s.code(), StatusCode::kTruncated) << name;
    EXPECT_NE(s.message().find(dir / name), std::string::npos) << s.message();
    EXPECT_NE(s.message().find("truncated"), std::string::npos) << s.message();
    test::WriteBytes(dir / name, b.substr(0, 6));
    EXPECT_EQ(OpenAndRead(dir / name).code(), StatusCode::kTruncated) << name;
  }
}

TEST(BadInput, HeaderDisagreesWithFileSize) {
  TempDir dir;
  std::string b = ValidCache(dir, "a.pc2");
  test::WriteBytes(dir / "a.pc2", b + std::string(12, '\0'));
  Status s = OpenAndRead(dir / "a.pc2");
  EXPECT_TRUE(IsBadInput(s));
  EXPECT_NE(s.message().find("header says"), std::string::npos) << s.message();
  std::string m = ValidCache(dir, "a.mdd");
  test::WriteBytes(dir / "a.mdd", m + std::string(7, '\0'));
  EXPECT_TRUE(IsBadInput(OpenAndRead(dir / "a.mdd")));
}

TEST(BadInput, NanAndInfCoordinates) {
  TempDir dir;
  std::string b = ValidCache(dir, "a.pc2");
  float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&b[32 + 12 * 9 + 4], &nan, 4);  // frame 1, vertex 0, y
  test::WriteBytes(dir / "a.pc2", b);
  Status s = OpenAndRead(dir / "a.pc2");
  EXPECT_EQ(s.code(), StatusCode::kBadInput);
  EXPECT_NE(s.message().find("frame 1, vertex 0: NaN"), std::string::npos) << s.message();

  test::WriteBytes(dir / "inf.obj", "v 0 0 inf\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  auto o = ReadObj(dir / "inf.obj");
  ASSERT_FALSE(o.ok());
  EXPECT_NE(o.status().message().find("inf.obj:1"), std::string::npos) << o.status().message();
}

TEST(BadInput, MeshVertexCountUnlikeTheCache) {
  TempDir dir;
  ValidCache(dir, "a.pc2");
  test::WriteBytes(dir / "other.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  OpenOptions o;
  o.mesh_path = dir / "other.obj";
  Status s = OpenAndRead(dir / "a.pc2", o);
  EXPECT_EQ(s.code(), StatusCode::kBadInput);
  EXPECT_NE(s.message().find("3 vertices"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("other.obj"), std::string::npos);
}

TEST(BadInput, FaceIndexOutOfRange) {
  TempDir dir;
  test::WriteBytes(dir / "m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n");
  auto o = ReadObj(dir / "m.obj");
  ASSERT_FALSE(o.ok());
  EXPECT_EQ(o.status().code(), StatusCode::kBadInput);
  EXPECT_NE(o.status().message().find("uses vertex 4"), std::string::npos) << o.status().message();
  test::WriteBytes(dir / "n.obj", "v 0 0 0\nv 1 0 0\nf 1 2 -5\n");
  EXPECT_FALSE(ReadObj(dir / "n.obj").ok());
}

TEST(BadInput, NoFrames) {
  TempDir dir;
  std::string b = ValidCache(dir, "a.pc2");
  std::string head = b.substr(0, 32);
  std::memset(&head[28], 0, 4);
  test::WriteBytes(dir / "a.pc2", head);
  Status s = OpenAndRead(dir / "a.pc2");
  EXPECT_EQ(s.code(), StatusCode::kBadInput);
  EXPECT_NE(s.message().find("no frames"), std::string::npos) << s.message();
  std::filesystem::create_directory(dir / "empty");
  s = OpenAndRead(dir / "empty");
  EXPECT_EQ(s.code(), StatusCode::kBadInput);
  EXPECT_NE(s.message().find("no frames"), std::string::npos) << s.message();
  test::WriteBytes(dir / "z.mdd", std::string(8, '\0'));
  EXPECT_EQ(OpenAndRead(dir / "z.mdd").code(), StatusCode::kBadInput);
}

TEST(BadInput, UnreadableGltf) {
  TempDir dir;
  test::WriteBytes(dir / "x.glb", "glTF\x02\0\0\0garbage that is not a glb at all");
  Status s = OpenAndRead(dir / "x.glb");
  EXPECT_EQ(s.code(), StatusCode::kBadInput);
  EXPECT_NE(s.message().find("x.glb: unreadable glTF"), std::string::npos) << s.message();
  test::WriteBytes(dir / "y.gltf", "{ not json");
  EXPECT_EQ(OpenAndRead(dir / "y.gltf").code(), StatusCode::kBadInput);
  test::WriteBytes(dir / "z.gltf",
                   R"({"asset":{"version":"2.0"},"nodes":[{"mesh":3}],"scenes":[{"nodes":[0]}]})");
  EXPECT_EQ(OpenAndRead(dir / "z.gltf").code(), StatusCode::kBadInput);
}

TEST(BadInput, MissingFilesAndUnknownKinds) {
  TempDir dir;
  EXPECT_EQ(OpenAndRead(dir / "nope.pc2").code(), StatusCode::kBadInput);
  test::WriteBytes(dir / "a.xyz", "x");
  EXPECT_EQ(OpenAndRead(dir / "a.xyz").code(), StatusCode::kInvalidArgument);
  OpenOptions o;
  o.require_mesh = true;
  ValidCache(dir, "b.pc2");
  std::filesystem::remove(dir / "b.obj");
  EXPECT_EQ(OpenAndRead(dir / "b.pc2", o).code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace mcw
