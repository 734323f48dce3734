// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Streaming writes: a reader's preferred read size shapes the writer's
// reads, large writes go straight to the file, and none of it changes a
// byte of the output.
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "io/file.h"
#include "io/io.h"
#include "tests/test_util.h"

namespace mcw {
namespace {

using test::TempDir;

// A memory reader that records its reads and states a preferred read.
class RecordingReader : public test::WrappedMemoryReader {
 public:
  RecordingReader(const Sequence& s, uint32_t preferred)
      : WrappedMemoryReader(s), preferred_(preferred) {}
  uint32_t preferred_frames_per_read() const override { return preferred_; }
  Status ReadFrames(uint32_t first, uint32_t count, float* out) override {
    reads.emplace_back(first, count);
    return WrappedMemoryReader::ReadFrames(first, count, out);
  }
  std::vector<std::pair<uint32_t, uint32_t>> reads;

 private:
  uint32_t preferred_;
};

TEST(Streaming, WriterReadsInTheReadersPreferredChunksAndWritesTheSameBytes) {
  TempDir dir;
  const Sequence s = test::MakeWaveSequence(5, 23);
  for (const char* ext : {".pc2", ".mdd"}) {
    RecordingReader plain(s, 0), chunked(s, 7);
    WriteOptions w;
    w.frames_per_read = 4;
    ASSERT_TRUE(WriteSequence(plain, dir / (std::string("plain") + ext), w).ok());
    ASSERT_TRUE(WriteSequence(chunked, dir / (std::string("chunked") + ext), w).ok());
    EXPECT_EQ(test::ReadBytes(dir / (std::string("plain") + ext)),
              test::ReadBytes(dir / (std::string("chunked") + ext)));
    EXPECT_EQ(test::ReadBytes(dir / "plain.obj"), test::ReadBytes(dir / "chunked.obj"));
    // 7, 7, 7, then the 2 left; frame 0 (the mesh's positions) is not read again.
    const std::vector<std::pair<uint32_t, uint32_t>> want = {{0, 7}, {7, 7}, {14, 7}, {21, 2}};
    EXPECT_EQ(chunked.reads, want) << ext;
    ASSERT_FALSE(plain.reads.empty());
    EXPECT_EQ(plain.reads.front(), std::make_pair(0u, 4u)) << ext;
    std::filesystem::remove(dir / "plain.obj");
    std::filesystem::remove(dir / "chunked.obj");
  }
}

TEST(Streaming, LargeAndSmallWritesInterleavedKeepTheirOrder) {
  TempDir dir;
  std::string want;
  auto out = AtomicFile::Create(dir / "x.bin", false);
  ASSERT_TRUE(out.ok());
  // Small pieces (buffered), pieces larger than the 1 MiB buffer (written
  // straight from the caller's memory), and a piece that overflows the buffer.
  for (size_t n : {size_t(10), size_t(3) << 20, size_t(5), size_t(1) << 20, (size_t(1) << 20) - 3,
                   size_t(7)}) {
    std::string piece(n, '\0');
    for (size_t i = 0; i < n; ++i) piece[i] = char('a' + (want.size() + i) % 23);
    ASSERT_TRUE(out->Write(piece.data(), piece.size()).ok());
    want += piece;
  }
  ASSERT_TRUE(out->Commit().ok());
  EXPECT_EQ(test::ReadBytes(dir / "x.bin"), want);
}

TEST(Streaming, PageBufferIsZeroedWritableAndMovable) {
  auto b = PageBuffer::Allocate(size_t(5) << 20);
  ASSERT_TRUE(b.ok());
  ASSERT_NE(b->data(), nullptr);
  EXPECT_EQ(b->size(), size_t(5) << 20);
  const unsigned char* p = static_cast<const unsigned char*>(b->data());
  EXPECT_EQ(p[0], 0);
  EXPECT_EQ(p[b->size() - 1], 0);
  std::memset(b->data(), 0x5a, b->size());
  PageBuffer moved = std::move(*b);
  EXPECT_EQ(b->data(), nullptr);
  EXPECT_EQ(static_cast<const unsigned char*>(moved.data())[12345], 0x5a);
  auto empty = PageBuffer::Allocate(0);
  ASSERT_TRUE(empty.ok());
  EXPECT_EQ(empty->size(), 0u);
}

}  // namespace
}  // namespace mcw
