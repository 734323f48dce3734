// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Outputs appear whole or not at all, and nothing is overwritten unasked.
#include <gtest/gtest.h>

#include "io/file.h"
#include "io/io.h"
#include "tests/test_util.h"

namespace mcw {
namespace {

using test::TempDir;

// A reader that fails after a few frames, like a cache cut off mid-read.
class FailingReader : public test::WrappedMemoryReader {
 public:
  using WrappedMemoryReader::WrappedMemoryReader;
  Status ReadFrames(uint32_t first, uint32_t count, float* out) override {
    if (first + count > 3) return BadInputError("input broke at frame 3");
    return WrappedMemoryReader::ReadFrames(first, count, out);
  }
};

TEST(AtomicOutput, FailureLeavesNothingBehind) {
  TempDir dir;
  Sequence s = test::MakeWaveSequence(3, 10);
  for (const char* out : {"a.pc2", "a.mdd", "frames/"}) {
    FailingReader r(s);
    WriteOptions w;
    w.frames_per_read = 1;
    Status st = WriteSequence(r, dir / out, w);
    EXPECT_FALSE(st.ok()) << out;
    EXPECT_TRUE(dir.List().empty()) << out << ": left " << dir.List().front();
  }
}

TEST(AtomicOutput, RefusesToOverwriteUnlessAsked) {
  TempDir dir;
  Sequence s = test::MakeWaveSequence(3, 2);
  auto r = MakeMemoryReader(s);
  ASSERT_TRUE(WriteSequence(*r, dir / "a.pc2").ok());
  std::string before = test::ReadBytes(dir / "a.pc2");
  Sequence t = test::MakeWaveSequence(4, 5);  // another mesh, so a.obj must not be replaced either
  auto r2 = MakeMemoryReader(t);
  Status st = WriteSequence(*r2, dir / "a.pc2");
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("exists"), std::string::npos);
  EXPECT_EQ(test::ReadBytes(dir / "a.pc2"), before);
  // The mesh beside it is also protected: a.mdd would write a.obj, which exists.
  st = WriteSequence(*r2, dir / "a.mdd");
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_FALSE(PathExists(dir / "a.mdd"));
  WriteOptions w;
  w.overwrite = true;
  ASSERT_TRUE(WriteSequence(*r2, dir / "a.pc2", w).ok());
  EXPECT_NE(test::ReadBytes(dir / "a.pc2"), before);
  EXPECT_EQ(dir.List(), (std::vector<std::string>{"a.obj", "a.pc2"}));
}

TEST(AtomicOutput, FolderIsReplacedWholeWhenAsked) {
  TempDir dir;
  Sequence s = test::MakeWaveSequence(3, 4);
  auto r = MakeMemoryReader(s);
  ASSERT_TRUE(WriteSequence(*r, dir / "f/").ok());
  EXPECT_FALSE(WriteSequence(*r, dir / "f/").ok());
  Sequence t = test::MakeWaveSequence(3, 2);
  auto r2 = MakeMemoryReader(t);
  WriteOptions w;
  w.overwrite = true;
  ASSERT_TRUE(WriteSequence(*r2, dir / "f", w).ok());
  auto back = OpenSequence(dir / "f");
  ASSERT_TRUE(back.ok());
  EXPECT_EQ((*back)->frame_count(), 2u);
  EXPECT_EQ(dir.List(), (std::vector<std::string>{"f"}));
}

TEST(Paths, ExtensionsAndNames) {
  EXPECT_EQ(Extension("/a/b.PC2"), ".pc2");
  EXPECT_EQ(Extension("/a.b/c"), "");
  EXPECT_EQ(StripExtension("x/y.mdd"), "x/y");
  EXPECT_EQ(BaseName("/a/b/"), "b");
  EXPECT_EQ(DirName("b"), ".");
  EXPECT_EQ(*OutputKindForPath("out/"), OutputKind::kObjFrames);
  EXPECT_EQ(*OutputKindForPath("out.mdd"), OutputKind::kMdd);
  EXPECT_FALSE(OutputKindForPath("out.txt").ok());
}

// Fox.PC2's mesh is Fox.OBJ: the extension's case does not matter, the
// lower-case spelling wins, two spellings are ambiguous, and the stem's own
// case does (fox.obj is not Fox's mesh).
TEST(Paths, SiblingsAreFoundWhateverTheExtensionsCase) {
  TempDir dir;
  const std::string stem = dir / "Fox";
  EXPECT_EQ(FindSibling(stem, ".obj"), "");
  test::WriteBytes(dir / "fox.obj", "v 0 0 0\n");
  EXPECT_EQ(FindSibling(stem, ".obj"), "") << "the stem is matched exactly";
  test::WriteBytes(dir / "Fox.OBJ", "v 0 0 0\n");
  EXPECT_EQ(FindSibling(stem, ".obj"), dir / "Fox.OBJ");
  test::WriteBytes(dir / "Fox.Obj", "v 0 0 0\n");
  EXPECT_EQ(FindSibling(stem, ".obj"), "") << "two spellings: ambiguous";
  test::WriteBytes(dir / "Fox.obj", "v 0 0 0\n");
  EXPECT_EQ(FindSibling(stem, ".obj"), dir / "Fox.obj");
  std::filesystem::create_directory(dir / "Cow.OBJ");
  EXPECT_EQ(FindSibling(dir / "Cow", ".obj"), "") << "a folder is not a mesh";
}

}  // namespace
}  // namespace mcw
