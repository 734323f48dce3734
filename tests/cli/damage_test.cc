// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Damaged and hostile .mcw files through mcw: damage is reported only where
// a decode needs it, and crafted sizes cost neither memory nor temporaries.
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>

#include "pipeline/format/container.h"
#include "pipeline/mcw.h"
#include "tests/cli/run_cli.h"

namespace mcw {
namespace {

namespace fs = std::filesystem;
using test::CliResult;
using test::Measured;
using test::RunCli;
using test::RunMeasured;
using test::ShellQuote;
using test::TempDir;

// A byte flipped in the middle of the last GOF: a decode of the first frames
// does not need it (even with read-ahead on many threads), a full decode
// fails naming it.
TEST(CliDamage, ACorruptGofIsReportedOnlyByADecodeThatNeedsIt) {
  TempDir dir;
  const std::string mcw = dir / "fox.mcw";
  CliResult r = RunCli("encode " + ShellQuote(test::SamplePath("fox.pc2")) + " -o " +
                       ShellQuote(mcw) + " --kg 1 -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto info = ReadInfo(mcw);
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  ASSERT_GE(info->gofs.size(), 4u);
  const uint32_t last = uint32_t(info->gofs.size() - 1);
  const GofInfo& g = info->gofs.back();
  std::string bytes = test::ReadBytes(mcw);
  bytes[g.offset + g.bytes / 2] ^= 0x20;
  test::WriteBytes(mcw, bytes);
  for (const char* threads : {"1", "2", "16"}) {
    SCOPED_TRACE(std::string("--threads ") + threads);
    r = RunCli("decode " + ShellQuote(mcw) + " -o " + ShellQuote(dir / "head.pc2") +
               " --frames 0:10 --force --threads " + threads);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    r = RunCli("decode " + ShellQuote(mcw) + " -o " + ShellQuote(dir / "mid.pc2") +
               " --frames 64:200 --force --threads " + threads);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    r = RunCli("decode " + ShellQuote(mcw) + " -o " + ShellQuote(dir / "all.pc2") + " --threads " +
               threads);
    EXPECT_EQ(r.exit_code, 65) << r.err;
    EXPECT_NE(
        r.err.find("GOF " + std::to_string(last) + " (frames " + std::to_string(g.first_frame)),
        std::string::npos)
        << r.err;
    EXPECT_FALSE(fs::exists(dir / "all.pc2"));
  }
  // The last frame needs the damaged GOF.
  r = RunCli("decode " + ShellQuote(mcw) + " -o " + ShellQuote(dir / "end.pc2") + " --frames " +
             std::to_string(g.first_frame) + ":");
  EXPECT_EQ(r.exit_code, 65) << r.err;
}

// A valid file whose header (CRC and all) claims `vertices`: the header
// chunk rewritten, everything after it moved along, the index and footer
// remade.
std::string WithVertexCount(const std::string& file, uint32_t vertices) {
  std::vector<uint8_t> bytes(file.begin(), file.end());
  auto src = MakeMemorySource(bytes, "x");
  Container c;
  EXPECT_TRUE(OpenContainer(*src, &c).ok());
  std::vector<uint8_t> payload;
  uint64_t header_end = 0;
  EXPECT_TRUE(ReadChunk(*src, 8, kChunkHeader, &payload, &header_end).ok());
  FileHeader h = c.header;
  h.config.vertices = vertices;
  std::vector<uint8_t> out(bytes.begin(), bytes.begin() + 8);
  AppendChunk(&out, kChunkHeader, SerializeHeader(h));
  const int64_t delta = int64_t(out.size()) - int64_t(header_end);
  const uint64_t index_at = bytes.size() - c.index_bytes;
  out.insert(out.end(), bytes.begin() + header_end, bytes.begin() + index_at);
  std::vector<IndexEntry> index = c.index;
  for (IndexEntry& e : index) e.offset += delta;
  const uint64_t new_index_at = out.size();
  AppendChunk(&out, kChunkIndex, SerializeIndex(index));
  const std::vector<uint8_t> footer = MakeFooter(new_index_at);
  out.insert(out.end(), footer.begin(), footer.end());
  return std::string(out.begin(), out.end());
}

// A small CRC-valid file claiming as many vertices as its size allows: the
// decode must not allocate for them what the file cannot hold, fail
// cleanly (exit 65 or 74, one line), and leave no temporary.
TEST(CliDamage, ACraftedVertexCountCostsNeitherMemoryNorATemporary) {
  TempDir dir;
  const std::string mcw = dir / "fox.mcw";
  CliResult r = RunCli("encode " + ShellQuote(test::SamplePath("fox.pc2")) + " -o " +
                       ShellQuote(mcw) + " --kg 1 -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string good = test::ReadBytes(mcw);
  const std::string crafted = WithVertexCount(good, uint32_t(60 * good.size()));
  ASSERT_TRUE(OpenMcwBytes(std::vector<uint8_t>(good.begin(), good.end())).ok());
  test::WriteBytes(dir / "crafted.mcw", crafted);
  fs::create_directory(dir / "out");
#if defined(__SANITIZE_ADDRESS__)
  // AddressSanitizer reserves terabytes of address space and doubles RSS:
  // no address-space limit, a looser RSS bound.
  const uint64_t limits[] = {0};
  const long rss_bound_kb = 3 * 1024 * 1024;
#else
  // 3 GiB, and so little that the decode runs out of memory (which must be
  // an error like any other, leaving no temporary).
  const uint64_t limits[] = {uint64_t(3) << 30, uint64_t(400) << 20};
  const long rss_bound_kb = 1024 * 1024;
#endif
  for (const uint64_t limit : limits)
    for (const char* output : {"x.pc2", "x.mdd", "frames/"}) {
      SCOPED_TRACE(std::string(output) + " under " + std::to_string(limit >> 20) + " MiB");
      Measured l = RunMeasured(
          {"decode", dir / "crafted.mcw", "-o", dir / "out/" + output, "--threads", "2"},
          dir / "err", limit);
      EXPECT_TRUE(l.exit_code == 65 || l.exit_code == 74) << l.exit_code << ": " << l.err;
      EXPECT_NE(l.err.find("crafted.mcw"), std::string::npos) << l.err;
      EXPECT_EQ(std::count(l.err.begin(), l.err.end(), '\n'), 1) << l.err;
      EXPECT_LT(l.max_rss_kb, rss_bound_kb) << "peak RSS " << l.max_rss_kb << " KiB";
      std::vector<std::string> left;
      for (auto& e : fs::directory_iterator(dir / "out"))
        left.push_back(e.path().filename().string());
      EXPECT_EQ(left, std::vector<std::string>{}) << "nothing left in out/";
    }
}

}  // namespace
}  // namespace mcw
