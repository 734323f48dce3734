// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// mcwd's settings: every typo, wrong type and out-of-range value in
// mcwd.toml (and on the command line) is refused with the file, line and key,
// and `--check` makes sure of the folders.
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

// A folder with in/, out/, in2/ and a config file written from a template in
// which IN, OUT and IN2 stand for those folders.
class ConfigCheck : public ::testing::Test {
 protected:
  void SetUp() override {
    for (const char* d : {"in", "out", "in2", "out2"}) fs::create_directory(dir_ / d);
  }
  std::string Expand(std::string text) const {
    for (const auto& [from, to] :
         std::vector<std::pair<std::string, std::string>>{{"IN2", dir_ / "in2"},
                                                          {"OUT2", dir_ / "out2"},
                                                          {"IN", dir_ / "in"},
                                                          {"OUT", dir_ / "out"}}) {
      for (size_t at; (at = text.find(from)) != std::string::npos;)
        text.replace(at, from.size(), to);
    }
    return text;
  }
  CliResult Check(const std::string& text) {
    test::WriteBytes(config_, Expand(text));
    return RunCli("--config " + ShellQuote(config_) + " --check", MCWD_BINARY);
  }
  TempDir dir_;
  std::string config_ = dir_ / "mcwd.toml";
};

constexpr const char* kHead = "[[watch]]\nin = \"IN\"\nout = \"OUT\"\n";  // lines 1-3

struct BadCase {
  const char* name;
  std::string toml;
  int line;
  const char* key;
  const char* what;  // part of the message
};

TEST_F(ConfigCheck, EveryTypoWrongTypeAndRangeIsRefusedWithFileLineAndKey) {
  const std::string head = kHead;
  const std::vector<BadCase> cases = {
      {"misspelt lossless with delete_source", head + "losless = true\ndelete_source = true\n", 4,
       "losless", "unknown key in [[watch]]"},
      {"lossless as a string", head + "lossless = \"yes\"\n", 4, "lossless",
       "must be true or false"},
      {"kg as a string", head + "kg = \"abc\"\n", 4, "kg",
       "must be a positive number, got \"abc\""},
      {"kg negative", head + "kg = -1\n", 4, "kg", "must be a positive number"},
      {"kg zero", head + "kg = 0\n", 4, "kg", "must be a positive number"},
      {"kg infinite", head + "kg = inf\n", 4, "kg", "must be a positive number"},
      {"kg not a number", head + "kg = nan\n", 4, "kg", "must be a positive number"},
      {"bpvf zero", head + "bpvf = 0.0\n", 4, "bpvf", "must be a positive number"},
      {"max_error as a bool", head + "max_error = true\n", 4, "max_error",
       "must be a positive number"},
      {"two targets", head + "kg = 1\nbpvf = 2\n", 5, "bpvf", "give one target, kg is given too"},
      {"lossless and kg", head + "kg = 1\nlossless = true\n", 5, "lossless", "give one target"},
      {"gof 3", head + "gof = 3\n", 4, "gof", "from 4 to 256"},
      {"gof 300", head + "gof = 300\n", 4, "gof", "from 4 to 256"},
      {"gof fractional", head + "gof = 8.5\n", 4, "gof", "from 4 to 256"},
      {"threads negative", head + "threads = -2\n", 4, "threads", "from 0"},
      {"stable_seconds negative", head + "stable_seconds = -1\n", 4, "stable_seconds",
       "from 0 to 86400"},
      {"rescan_seconds zero", head + "rescan_seconds = 0\n", 4, "rescan_seconds", "above 0"},
      {"poll as a number", head + "poll = 1\n", 4, "poll", "must be true or false"},
      {"in as a number", "[[watch]]\nin = 3\nout = \"OUT\"\n", 2, "in", "must be a string"},
      {"no out", "[[watch]]\nin = \"IN\"\n", 1, "out", "missing"},
      {"listen nonsense", "[metrics]\nlisten = \"nonsense\"\n" + head, 2, "listen",
       "must be ADDR:PORT"},
      {"listen hostname", "[metrics]\nlisten = \"localhost:9466\"\n" + head, 2, "listen",
       "not an IPv4 address"},
      {"listen port too big", "[metrics]\nlisten = \"127.0.0.1:70000\"\n" + head, 2, "listen",
       "not a port"},
      {"listen no port", "[metrics]\nlisten = \"127.0.0.1:\"\n" + head, 2, "listen", "not a port"},
      {"unknown key in [metrics]", "[metrics]\nlisten = \"127.0.0.1:0\"\nport = 9466\n" + head, 3,
       "port", "unknown key in [metrics]"},
      {"unknown key in [log]", "[log]\njosn = true\n" + head, 2, "josn", "unknown key in [log]"},
      {"log json as a string", "[log]\njson = \"yes\"\n" + head, 2, "json",
       "must be true or false"},
      {"unknown top-level key", "threads = 4\n" + head, 1, "threads",
       "unknown key in the top level"},
      {"unknown table", "[watches]\nin = \"IN\"\n" + head, 1, "watches",
       "unknown key in the top level"},
      {"watch as a table", "[watch]\nin = \"IN\"\nout = \"OUT\"\n", 1, "watch",
       "must be [[watch]] tables"},
      {"in equals out", "[[watch]]\nin = \"IN\"\nout = \"IN/\"\n", 3, "out",
       "is this watch's in folder too"},
      {"in equals failed", head + "failed = \"IN\"\n", 4, "failed",
       "is this watch's in folder too"},
      {"the same in twice", head + "[[watch]]\nin = \"IN/.\"\nout = \"OUT2\"\n", 5, "in",
       "is already watched by the [[watch]] at line 2"},
      {"failures fed to another watch",
       head + "failed = \"IN2\"\n[[watch]]\nin = \"IN2\"\nout = \"OUT2\"\n", 4, "failed",
       "is watched by the [[watch]] at line 6"},
      {"archives fed to another watch", head + "[[watch]]\nin = \"IN2\"\nout = \"IN\"\n", 6, "out",
       "is watched by the [[watch]] at line 2"},
      {"another watch's done folder", head + "[[watch]]\nin = \"IN/done\"\nout = \"OUT2\"\n", 5,
       "in", "moves its inputs (done/)"},
  };
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.name);
    CliResult r = Check(c.toml);
    EXPECT_EQ(r.exit_code, 65) << r.out << r.err;
    const std::string want = config_ + ":" + std::to_string(c.line) + ": " + c.key + ": ";
    EXPECT_NE(r.err.find(want), std::string::npos) << "want " << want << "\ngot " << r.err;
    EXPECT_NE(r.err.find(c.what), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line: " << r.err;
    EXPECT_EQ(r.out, "") << "nothing printed as valid";
  }
}

TEST_F(ConfigCheck, AValidConfigPassesAndIsPrinted) {
  CliResult r =
      Check("[metrics]\nlisten = \"127.0.0.1:0\"\n[log]\njson = false\n" + std::string(kHead) +
            "kg = 1\nthreads = 2\ngof = 16\npoll = false\ndelete_source = false\nstable_seconds = "
            "0\nrescan_seconds = 5\n"
            "lossless = false\n[[watch]]\nin = \"IN2\"\nout = \"OUT2\"\nlossless = true\n");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("target kg 1, threads 2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("target lossless"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("metrics on 127.0.0.1:0"), std::string::npos) << r.out;
}

TEST_F(ConfigCheck, CheckNamesAMissingFolder) {
  CliResult r = Check("[[watch]]\nin = \"IN\"\nout = \"OUT/missing\"\n");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("out folder " + (dir_ / "out/missing") + ": No such file or directory"),
            std::string::npos)
      << r.err;
  test::WriteBytes(dir_ / "afile", "x");
  r = Check("[[watch]]\nin = \"IN\"\nout = \"OUT\"\nfailed = \"" + (dir_ / "afile") + "\"\n");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("failed folder " + (dir_ / "afile") + ": not a folder"), std::string::npos)
      << r.err;
}

// service/deploy/mcwd.toml, with its /srv/caches folders made under a temporary folder.
TEST_F(ConfigCheck, ExampleConfigPassesWhereItsFoldersExist) {
  std::string text = test::ReadBytes(std::string(MCW_DEPLOY_DIR) + "/mcwd.toml");
  ASSERT_NE(text.find("/srv/caches/"), std::string::npos);
  const std::string root = dir_ / "srv";
  // Every "/srv/caches..." becomes "ROOT...", and each such quoted folder is
  // made. (Plain string search: GCC 12's <regex> trips -Wmaybe-uninitialized
  // in the sanitizer build.)
  for (size_t at; (at = text.find("/srv/caches")) != std::string::npos;) text.replace(at, 11, root);
  for (size_t at = 0; (at = text.find("\"" + root, at)) != std::string::npos;) {
    const size_t end = text.find('"', at + 1);
    ASSERT_NE(end, std::string::npos);
    fs::create_directories(text.substr(at + 1, end - at - 1));
    at = end + 1;
  }
  test::WriteBytes(config_, text);
  CliResult r = RunCli("--config " + ShellQuote(config_) + " --check", MCWD_BINARY);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("watch " + root + "/incoming -> " + root + "/archive"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("lossless"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("poll"), std::string::npos) << r.out;
  // Without the folders, --check says which is missing.
  fs::remove_all(root + "/archive");
  r = RunCli("--config " + ShellQuote(config_) + " --check", MCWD_BINARY);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("out folder " + root + "/archive"), std::string::npos) << r.err;
}

TEST_F(ConfigCheck, BadCommandLineValuesAreUsageErrors) {
  const std::string base =
      "watch " + ShellQuote(dir_ / "in") + " --out " + ShellQuote(dir_ / "out") + " --check ";
  for (const char* bad : {"--kg -1", "--kg 0", "--kg abc", "--kg inf", "--bpvf 0", "--max-error -3",
                          "--threads -2", "--stable-seconds -1", "--rescan-seconds 0",
                          "--metrics nonsense", "--metrics 127.0.0.1:70000", "--kg 1 --bpvf 2"}) {
    SCOPED_TRACE(bad);
    CliResult r = RunCli(base + bad, MCWD_BINARY);
    EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
    EXPECT_EQ(r.out.find("watch "), std::string::npos) << r.out;
  }
  CliResult r =
      RunCli("watch " + ShellQuote(dir_ / "in") + " --out " + ShellQuote(dir_ / "in/") + " --check",
             MCWD_BINARY);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("is the watched folder"), std::string::npos) << r.err;
  r = RunCli(base + "--kg 1.5 --threads 2", MCWD_BINARY);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("target kg 1.5, threads 2"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace mcw
