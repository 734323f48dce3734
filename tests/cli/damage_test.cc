// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Damaged and hostile .mcw files through mcw: damage is reported only where
// a decode needs it, and crafted sizes cost neither memory nor temporaries.
#include <gtest/gtest.h>

#include <filesystem>

#include "pipeline/mcw.h"
#include "tests/cli/run_cli.h"

namespace mcw {
namespace {

namespace fs = std::filesystem;
using test::CliResult;
using test::RunCli;
using test::ShellQuote;
using test::TempDir;

// A byte flipped in the middle of the last GOF: a decode of the first frames
// does not need it (even with read-ahead on many threads), a full decode
// fails naming it.
TEST(CliDamage, ACorruptGofIsReportedOnlyByADecodeThatNeedsIt) {
  TempDir dir;
  const std::string mcw = dir / "fox.mcw";
  CliResult r = RunCli("encode " + ShellQuote(test::SamplePath("fox.pc2")) + " -o " + ShellQuote(mcw) + " --kg 1 -q");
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
    r = RunCli("decode " + ShellQuote(mcw) + " -o " + ShellQuote(dir / "head.pc2") + " --frames 0:10 --force --threads " +
               threads);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    r = RunCli("decode " + ShellQuote(mcw) + " -o " + ShellQuote(dir / "mid.pc2") + " --frames 64:200 --force --threads " +
               threads);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    r = RunCli("decode " + ShellQuote(mcw) + " -o " + ShellQuote(dir / "all.pc2") + " --threads " + threads);
    EXPECT_EQ(r.exit_code, 65) << r.err;
    EXPECT_NE(r.err.find("GOF " + std::to_string(last) + " (frames " + std::to_string(g.first_frame)), std::string::npos)
        << r.err;
    EXPECT_FALSE(fs::exists(dir / "all.pc2"));
  }
  // The last frame needs the damaged GOF.
  r = RunCli("decode " + ShellQuote(mcw) + " -o " + ShellQuote(dir / "end.pc2") + " --frames " +
             std::to_string(g.first_frame) + ":");
  EXPECT_EQ(r.exit_code, 65) << r.err;
}

}  // namespace
}  // namespace mcw
