// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// What mcw decode and mcw encode write, and what they leave alone: --force
// into a folder, decoding to stdout, output names.
#include <gtest/gtest.h>

#include <algorithm>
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

class CliOutput : public ::testing::Test {
 protected:
  void SetUp() override {
    mcw_ = dir_ / "fox.mcw";
    CliResult r = RunCli("encode " + ShellQuote(test::SamplePath("fox.pc2")) + " -o " +
                         ShellQuote(mcw_) + " --kg 1 --gof 16 -q");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  // Names in a folder other than mcw's hidden temporaries.
  static std::vector<std::string> Temporaries(const std::string& dir) {
    std::vector<std::string> t;
    for (auto& e : fs::directory_iterator(dir))
      if (e.path().filename().string().find(".tmp-") != std::string::npos)
        t.push_back(e.path().string());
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
  CliResult r =
      RunCli("decode " + ShellQuote(mcw_) + " -o " + ShellQuote(out + "/") + " --frames 0:3");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(test::ReadBytes(out + "/0001.obj"), "stale\n");
  r = RunCli("decode " + ShellQuote(mcw_) + " -o " + ShellQuote(out + "/") +
             " --frames 0:3 --force");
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

// `mcw decode -o -` into a pipe: stdout gets what -o OUT.pc2 (or with
// --format mdd, OUT.mdd) writes, byte for byte; the summary goes to stderr.
TEST_F(CliOutput, DecodeToStdoutWritesTheCacheIntoAPipe) {
  struct Case {
    std::string args, file;
  };
  for (const Case& c :
       {Case{"", "all.pc2"}, Case{"--frames 10:40", "part.pc2"}, Case{"--format mdd", "all.mdd"},
        Case{"--format mdd --frames 3:5", "part.mdd"}}) {
    SCOPED_TRACE(c.args);
    CliResult f =
        RunCli("decode " + ShellQuote(mcw_) + " -o " + ShellQuote(dir_ / c.file) + " " + c.args);
    ASSERT_EQ(f.exit_code, 0) << f.err;
    const std::string piped = dir_ / ("piped-" + c.file), err = dir_ / "err", rc = dir_ / "rc";
    // Run in dir_ (where a file or folder "-" would appear); bash: the exit
    // code of mcw itself, not of the cat behind it.
    const std::string cmd =
        "cd " + ShellQuote(dir_.path()) + " && bash -c " +
        ShellQuote(ShellQuote(MCW_BINARY) + " decode " + ShellQuote(mcw_) + " -o - " + c.args +
                   " 2>" + ShellQuote(err) + " | cat >" + ShellQuote(piped) +
                   "; echo ${PIPESTATUS[0]} >" + ShellQuote(rc));
    ASSERT_EQ(std::system(cmd.c_str()), 0);
    EXPECT_EQ(test::ReadBytes(rc), "0\n") << test::ReadBytes(err);
    const std::string want = test::ReadBytes(dir_ / c.file), got = test::ReadBytes(piped);
    EXPECT_GT(want.size(), 1000u);
    EXPECT_EQ(got.size(), want.size());
    EXPECT_TRUE(got == want) << "the piped cache differs from the file";
    EXPECT_NE(test::ReadBytes(err).find("decoded"), std::string::npos) << "summary on stderr";
  }
  EXPECT_FALSE(fs::exists(dir_ / "-")) << "no file or folder named -";
  EXPECT_EQ(RunCli("decode " + ShellQuote(mcw_) + " -o - --format obj").exit_code, 2);
  EXPECT_EQ(
      RunCli("decode " + ShellQuote(mcw_) + " -o " + ShellQuote(dir_ / "x.pc2") + " --format mdd")
          .exit_code,
      2);
}

TEST_F(CliOutput, EncodeRefusesAnOutputNameNotEndingInMcw) {
  const std::string sample = ShellQuote(test::SamplePath("fox.pc2"));
  for (const char* name : {"x.pc2", "x.mdd", "x", "x.mcw.tmp"}) {
    SCOPED_TRACE(name);
    CliResult r = RunCli("encode " + sample + " -o " + ShellQuote(dir_ / name) + " --kg 2 -q");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.err.find("does not end in .mcw"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(dir_ / name));
  }
  EXPECT_EQ(Temporaries(dir_.path()), std::vector<std::string>{});
  CliResult r = RunCli("encode " + sample + " -o " + ShellQuote(dir_ / "X.MCW") + " --kg 2 -q");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = RunCli("encode " + sample + " -o " + ShellQuote(dir_ / "x.bin") + " --kg 2 -q --force");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(LooksLikeMcw(dir_ / "x.bin"));
}

}  // namespace
}  // namespace mcw
