// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// What mcw encode records about a file: the encoder, the creation time
// (SOURCE_DATE_EPOCH for reproducible files), the source's identity, the
// settings, and a studio's own --meta pairs; mcw info shows them.
#include <gtest/gtest.h>

#include <map>

#include "pipeline/mcw.h"
#include "tests/cli/run_cli.h"

namespace mcw {
namespace {

using test::CliResult;
using test::RunCli;
using test::ShellQuote;
using test::TempDir;

TEST(CliMetadata, EncodeRecordsSourceSettingsTimeAndStudioPairs) {
  TempDir dir;
  const std::string out = dir / "fox.mcw";
  // --meta takes one pair each time: the input after it is still the input.
  CliResult r = RunCli("encode --kg 1 --meta shot=sq010_sh0200 --meta 'note=take 2, approved' " +
                       ShellQuote(test::SamplePath("fox.pc2")) + " -o " + ShellQuote(out) + " -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto info = ReadInfo(out);
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  std::map<std::string, std::string> m(info->metadata.begin(), info->metadata.end());
  EXPECT_EQ(m["encoder"], std::string("mcw ") + Version());
  EXPECT_EQ(m["shot"], "sq010_sh0200");
  EXPECT_EQ(m["note"], "take 2, approved");
  EXPECT_EQ(m["source.name"], "fox");
  EXPECT_EQ(m["source.kind"], "pc2");
  EXPECT_EQ(m["source.bytes"], std::to_string(test::ReadBytes(test::SamplePath("fox.pc2")).size() +
                                              test::ReadBytes(test::SamplePath("fox.obj")).size()));
  EXPECT_EQ(m["created"].size(), 20u) << m["created"];
  EXPECT_NE(m["settings"].find("target=kg:1 "), std::string::npos);
  r = RunCli("info " + ShellQuote(out));
  EXPECT_NE(r.out.find("shot:                sq010_sh0200"), std::string::npos) << r.out;
  // SOURCE_DATE_EPOCH fixes the time, so two encodes give the same bytes.
  const std::string a = dir / "a.mcw", b = dir / "b.mcw";
  for (const std::string& o : {a, b}) {
    const std::string cmd = "SOURCE_DATE_EPOCH=1700000000 " + ShellQuote(MCW_BINARY) +
                            " encode -q " + ShellQuote(test::SamplePath("fox.pc2")) + " -o " +
                            ShellQuote(o);
    ASSERT_EQ(std::system(cmd.c_str()), 0);
  }
  EXPECT_EQ(test::ReadBytes(a), test::ReadBytes(b));
  auto ia = ReadInfo(a);
  ASSERT_TRUE(ia.ok());
  std::map<std::string, std::string> ma(ia->metadata.begin(), ia->metadata.end());
  EXPECT_EQ(ma["created"], "2023-11-14T22:13:20Z");
}

TEST(CliMetadata, ReservedOrMalformedMetaIsAUsageError) {
  TempDir dir;
  for (const char* bad : {"source.name=x", "encoder=y", "settings=z", "format.minor=9",
                          "created=now", "novalue", "=v", "bad key=v"}) {
    CliResult r =
        RunCli("encode --meta " + ShellQuote(bad) + " " + ShellQuote(test::SamplePath("fox.pc2")) +
               " -o " + ShellQuote(dir / "x.mcw") + " -q");
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.err;
    EXPECT_NE(r.err.find("--meta"), std::string::npos) << r.err;
  }
  // A key has one value.
  CliResult twice =
      RunCli("encode --meta shot=a --meta shot=b " + ShellQuote(test::SamplePath("fox.pc2")) +
             " -o " + ShellQuote(dir / "x.mcw") + " -q");
  EXPECT_EQ(twice.exit_code, 2) << twice.err;
  EXPECT_NE(twice.err.find("given twice"), std::string::npos) << twice.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "x.mcw"));
}

}  // namespace
}  // namespace mcw
