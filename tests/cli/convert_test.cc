// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// mcw convert as a user runs it: exit codes, one-line errors, no partial output.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <limits>

#include "tests/cli/run_cli.h"

namespace mcw {
namespace {

using test::CliResult;
using test::RunCli;
using test::ShellQuote;
using test::TempDir;

size_t Lines(const std::string& s) {
  return static_cast<size_t>(std::count(s.begin(), s.end(), '\n'));
}

TEST(CliConvert, SampleToMddAndBack) {
  TempDir dir;
  CliResult r = RunCli("convert " + ShellQuote(test::SamplePath("fox.pc2")) + " -o " +
                       ShellQuote(dir / "fox.mdd"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("479 frames x 290 vertices"), std::string::npos) << r.out;
  r = RunCli("convert " + ShellQuote(dir / "fox.mdd") + " -o " + ShellQuote(dir / "fox.pc2"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // MDD has no place for PC2's start frame and sample rate: frames must match exactly.
  EXPECT_EQ(test::ReadBytes(dir / "fox.pc2").substr(28),
            test::ReadBytes(test::SamplePath("fox.pc2")).substr(28));
  r = RunCli("convert " + ShellQuote(dir / "fox.pc2") + " -o " + ShellQuote(dir / "frames/"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(PathExists(dir / "frames/0479.obj"));
}

TEST(CliConvert, UsageErrorsExitTwo) {
  EXPECT_EQ(RunCli("").exit_code, 2);
  EXPECT_EQ(RunCli("convert").exit_code, 2);
  EXPECT_EQ(RunCli("frobnicate x").exit_code, 2);
  EXPECT_EQ(RunCli("--help").exit_code, 0);
  TempDir dir;
  CliResult r = RunCli("convert " + ShellQuote(test::SamplePath("fox.pc2")) + " -o " +
                       ShellQuote(dir / "x.txt"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
}

TEST(CliConvert, BadInputExits65WithOneLineNamingTheFile) {
  TempDir dir;
  std::string good = test::ReadBytes(test::SamplePath("fox.pc2"));
  test::WriteBytes(dir / "cut.pc2", good.substr(0, good.size() / 2));
  CliResult r =
      RunCli("convert " + ShellQuote(dir / "cut.pc2") + " -o " + ShellQuote(dir / "out.mdd"));
  EXPECT_EQ(r.exit_code, 65);
  EXPECT_EQ(Lines(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find("cut.pc2"), std::string::npos);
  EXPECT_EQ(dir.List(), (std::vector<std::string>{"cut.pc2"}));  // no partial output, no temp

  // A NaN deep inside: the error comes after writing began; still nothing left.
  std::string nan = good;
  const float q = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&nan[nan.size() - 8], &q, 4);
  test::WriteBytes(dir / "nan.pc2", nan);
  r = RunCli("convert --mesh " + ShellQuote(test::SamplePath("fox.obj")) + " " +
             ShellQuote(dir / "nan.pc2") + " -o " + ShellQuote(dir / "out.mdd"));
  EXPECT_EQ(r.exit_code, 65) << r.err;
  EXPECT_NE(r.err.find("NaN"), std::string::npos) << r.err;
  EXPECT_EQ(dir.List(), (std::vector<std::string>{"cut.pc2", "nan.pc2"}));
}

TEST(CliConvert, ExistingOutputIsKeptUnlessForced) {
  TempDir dir;
  test::WriteBytes(dir / "out.mdd", "precious");
  const std::string args =
      "convert " + ShellQuote(test::SamplePath("fox.pc2")) + " -o " + ShellQuote(dir / "out.mdd");
  CliResult r = RunCli(args);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(test::ReadBytes(dir / "out.mdd"), "precious");
  r = RunCli(args + " --force");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(test::ReadBytes(dir / "out.mdd"), "precious");
}

TEST(CliConvert, GltfBakeWithClipAndWeld) {
  MCW_REQUIRE_DATA();
  TempDir dir;
  CliResult r =
      RunCli("convert --clip Walk --weld " + ShellQuote(test::DataPath("gltf/Soldier.glb")) +
             " -o " + ShellQuote(dir / "s.pc2"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("31 frames x 5890 vertices"), std::string::npos) << r.out;
  test::WriteBytes(dir / "bad.glb", "not a glb");
  r = RunCli("convert " + ShellQuote(dir / "bad.glb") + " -o " + ShellQuote(dir / "b.pc2"));
  EXPECT_EQ(r.exit_code, 65);
  EXPECT_NE(r.err.find("bad.glb"), std::string::npos);
}

}  // namespace
}  // namespace mcw
