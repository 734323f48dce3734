// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// What mcw decode and mcw encode write, and what they leave alone: --force
// into a folder, decoding to stdout, output names.
#include <gtest/gtest.h>

#include <filesystem>

#include "tests/cli/run_cli.h"

namespace mcw {
namespace {

namespace fs = std::filesystem;
using test::CliResult;
using test::RunCli;
using test::ShellQuote;
using test::TempDir;

class CliOutput : public ::testing::Test {
 protected:
  void SetUp() override {
    mcw_ = dir_ / "fox.mcw";
    CliResult r = RunCli("encode " + ShellQuote(test::SamplePath("fox.pc2")) + " -o " + ShellQuote(mcw_) +
                         " --kg 1 --gof 16 -q");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  // Names in a folder other than mcw's hidden temporaries.
  static std::vector<std::string> Temporaries(const std::string& dir) {
    std::vector<std::string> t;
    for (auto& e : fs::directory_iterator(dir))
      if (e.path().filename().string().find(".tmp-") != std::string::npos) t.push_back(e.path().string());
    return t;
  }
  TempDir dir_;
  std::string mcw_;
};

TEST_F(CliOutput, DecodeForceIntoAFolderReplacesOnlyItsFrameFiles) {
  const std::string out = dir_ / "frames";
  fs::create_directories(out + "/notes");
  test::WriteBytes(out + "/README.txt", "not mine\n");
  test::WriteBytes(out + "/notes/keep.obj", "v 0 0 0\n");
  test::WriteBytes(out + "/0001.obj", "stale\n");
  // Without --force the folder is refused as it is.
  CliResult r = RunCli("decode " + ShellQuote(mcw_) + " -o " + ShellQuote(out + "/") + " --frames 0:3");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(test::ReadBytes(out + "/0001.obj"), "stale\n");
  r = RunCli("decode " + ShellQuote(mcw_) + " -o " + ShellQuote(out + "/") + " --frames 0:3 --force");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::ReadBytes(out + "/README.txt"), "not mine\n");
  EXPECT_EQ(test::ReadBytes(out + "/notes/keep.obj"), "v 0 0 0\n");
  for (const char* f : {"0001.obj", "0002.obj", "0003.obj"}) {
    const std::string text = test::ReadBytes(out + "/" + f);
    EXPECT_NE(text.find("\nv "), std::string::npos) << f << ": " << text.substr(0, 40);
    EXPECT_NE(text.find("\nf "), std::string::npos) << f;
  }
  EXPECT_FALSE(fs::exists(out + "/0004.obj"));
  EXPECT_EQ(Temporaries(dir_.path()), std::vector<std::string>{});
  EXPECT_EQ(Temporaries(out), std::vector<std::string>{});
  // The same frames as a fresh decode into a new folder.
  r = RunCli("decode " + ShellQuote(mcw_) + " -o " + ShellQuote(dir_ / "fresh/") + " --frames 0:3");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::ReadBytes(out + "/0002.obj"), test::ReadBytes(dir_ / "fresh/0002.obj"));
}

}  // namespace
}  // namespace mcw
