// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// mcw encode / decode / info / eval as a user runs them.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "tests/cli/run_cli.h"

namespace mcw {
namespace {

using test::CliResult;
using test::RunCli;
using test::ShellQuote;
using test::TempDir;

// Value of "key": in a one-line JSON object (numbers only).
double JsonNumber(const std::string& json, const std::string& key) {
  const size_t at = json.find("\"" + key + "\":");
  if (at == std::string::npos) return NAN;
  return std::stod(json.substr(at + key.size() + 3));
}

class CliCodec : public ::testing::Test {
 protected:
  void SetUp() override {
    sample_ = ShellQuote(test::SamplePath("fox.pc2"));
    mcw_ = ShellQuote(dir_ / "fox.mcw");
    CliResult r = RunCli("encode " + sample_ + " -o " + mcw_ + " --kg 0.5 --json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    encode_json_ = r.out;
  }
  TempDir dir_;
  std::string sample_, mcw_, encode_json_;
};

TEST_F(CliCodec, EncodeReportsSizeBpvfKgAndTime) {
  EXPECT_NEAR(JsonNumber(encode_json_, "bpvf") * 290 * 479 / 8, JsonNumber(encode_json_, "bytes"),
              1.0);
  EXPECT_LE(JsonNumber(encode_json_, "kg_percent"), 0.5);
  EXPECT_GT(JsonNumber(encode_json_, "encode_seconds"), 0);
  CliResult r = RunCli("encode " + sample_ + " -o " + ShellQuote(dir_ / "b.mcw") + " --bpvf 3");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("bpvf total"), std::string::npos) << r.out;
}

TEST_F(CliCodec, InfoShowsPartsAndGofs) {
  CliResult r = RunCli("info " + mcw_ + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(JsonNumber(r.out, "frames"), 479);
  EXPECT_EQ(JsonNumber(r.out, "gof_size"), 64);
  EXPECT_NEAR(JsonNumber(r.out, "bpvf"), JsonNumber(encode_json_, "bpvf"), 1e-9);
  r = RunCli("info --gofs " + mcw_);
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("coefficients"), std::string::npos);
  EXPECT_NE(r.out.find("predictor spatial"), std::string::npos);
}

TEST_F(CliCodec, DecodeAllAndAFrameRangeThenEval) {
  CliResult r = RunCli("decode " + mcw_ + " -o " + ShellQuote(dir_ / "out.pc2"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir_ / "out.obj"));
  r = RunCli("eval " + sample_ + " " + ShellQuote(dir_ / "out.pc2") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_LE(JsonNumber(r.out, "kg_percent"), 0.5);
  EXPECT_GT(JsonNumber(r.out, "psnr_db"), 30);
  // eval reads an .mcw directly too, with the same result.
  CliResult r2 = RunCli("eval " + sample_ + " " + mcw_ + " --json");
  EXPECT_EQ(JsonNumber(r2.out, "kg_percent"), JsonNumber(r.out, "kg_percent"));
  r = RunCli("decode " + mcw_ + " -o " + ShellQuote(dir_ / "part/") + " --frames 100:110 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(JsonNumber(r.out, "frames"), 10);
  size_t files = 0;
  for (auto& e : std::filesystem::directory_iterator(dir_ / "part"))
    files += e.path().extension() == ".obj";
  EXPECT_EQ(files, 10u);
  EXPECT_EQ(RunCli("decode " + mcw_ + " -o " + ShellQuote(dir_ / "x.pc2") + " --frames 400:900")
                .exit_code,
            2);
}

TEST_F(CliCodec, BadInputsGetTheDocumentedExitCodes) {
  // A cache without its mesh: a usage problem (give --mesh).
  std::filesystem::copy_file(test::SamplePath("fox.pc2"), dir_ / "bare.pc2");
  CliResult r =
      RunCli("encode " + ShellQuote(dir_ / "bare.pc2") + " -o " + ShellQuote(dir_ / "bare.mcw"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--mesh"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "bare.mcw"));
  // A truncated .mcw: bad input, one line naming the file.
  std::string bytes = test::ReadBytes(dir_ / "fox.mcw");
  test::WriteBytes(dir_ / "cut.mcw", bytes.substr(0, bytes.size() / 2));
  r = RunCli("decode " + ShellQuote(dir_ / "cut.mcw") + " -o " + ShellQuote(dir_ / "cut.pc2"));
  EXPECT_EQ(r.exit_code, 65);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("cut.mcw"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "cut.pc2"));
  // Not an .mcw at all.
  r = RunCli("info " + sample_);
  EXPECT_EQ(r.exit_code, 65);
  // An existing output is kept unless --force.
  r = RunCli("encode " + sample_ + " -o " + mcw_);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(RunCli("encode " + sample_ + " -o " + mcw_ + " --force -q").exit_code, 0);
  // Conflicting targets.
  EXPECT_EQ(RunCli("encode " + sample_ + " -o " + ShellQuote(dir_ / "y.mcw") + " --kg 1 --bpvf 2")
                .exit_code,
            2);
  EXPECT_EQ(
      RunCli("encode " + sample_ + " -o " + ShellQuote(dir_ / "y.mcw") + " --gof 2").exit_code, 2);
}

// Common mistakes get a message that says what is wrong (issue #21).
TEST_F(CliCodec, CommonMistakesAreNamed) {
  CliResult r = RunCli("frobnicate " + sample_);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("unknown command 'frobnicate'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("encode"), std::string::npos) << "the commands are listed: " << r.err;
  for (const char* bad : {"--kg 0", "--kg -1", "--bpvf inf", "--max-error nan"}) {
    r = RunCli("encode " + sample_ + " -o " + ShellQuote(dir_ / "x.mcw") + " " + bad);
    EXPECT_EQ(r.exit_code, 2) << bad;
    EXPECT_NE(r.err.find("must be a positive number"), std::string::npos) << bad << ": " << r.err;
    EXPECT_LT(r.err.size(), 200u) << bad << ": " << r.err;
  }
  // The encoder's range checks name EncodeOptions fields; the CLI says its flags.
  const std::pair<const char*, const char*> kRanges[] = {
      {"--gof 3", "--gof must be in 4..256"},
      {"--levels 9", "--levels must be in 0..8"},
      {"--kg 101", "--kg must be in (0, 100]"},
      {"--format-version 1 --compensation affine",
       "--compensation affine needs --format-version 2"}};
  for (const auto& [bad, message] : kRanges) {
    r = RunCli("encode " + sample_ + " -o " + ShellQuote(dir_ / "x.mcw") + " " + bad);
    EXPECT_EQ(r.exit_code, 2) << bad;
    EXPECT_NE(r.err.find(message), std::string::npos) << bad << ": " << r.err;
  }
  r = RunCli("decode " + mcw_ + " -o " + ShellQuote(dir_ / "y.pc2") + " --frames 10:5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("empty or reversed"), std::string::npos) << r.err;
  r = RunCli("decode " + mcw_ + " -o " + ShellQuote(dir_ / "y.pc2") + " --frames 10:900");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("the file has frames 0:479"), std::string::npos) << r.err;
}

// -q prints nothing but errors: warnings too (issue #21).
TEST_F(CliCodec, QuietSilencesWarnings) {
  const std::string args =
      "encode " + sample_ + " -o " + ShellQuote(dir_ / "w.mcw") + " --force --bpvf 0.001";
  CliResult loud = RunCli(args);
  ASSERT_EQ(loud.exit_code, 0) << loud.err;
  EXPECT_NE(loud.err.find("warning"), std::string::npos) << "a rate out of reach is warned about";
  CliResult quiet = RunCli(args + " -q");
  ASSERT_EQ(quiet.exit_code, 0) << quiet.err;
  EXPECT_EQ(quiet.err, "");
  EXPECT_EQ(quiet.out, "");
}

// The encoder's warnings speak EncodeOptions' words (target_value, target
// kLossless); mcw prints them, and lists them in --json, in its flags'.
TEST_F(CliCodec, WarningsNameTheFlags) {
  const std::string args = "encode " + sample_ + " -o " + ShellQuote(dir_ / "w.mcw") + " --force";
  CliResult low = RunCli(args + " --bpvf 0.001 --json");
  ASSERT_EQ(low.exit_code, 0) << low.err;
  EXPECT_NE(low.err.find("--bpvf 0.001 is below the lowest rate"), std::string::npos) << low.err;
  EXPECT_NE(low.out.find("\"--bpvf 0.001 is below the lowest rate"), std::string::npos) << low.out;
  CliResult high = RunCli(args + " --bpvf 900");
  ASSERT_EQ(high.exit_code, 0) << high.err;
  EXPECT_NE(high.err.find("--bpvf 900 is above the highest rate"), std::string::npos) << high.err;
  EXPECT_NE(high.err.find("--lossless keeps every bit"), std::string::npos) << high.err;
  for (const std::string& err : {low.err, high.err}) {
    EXPECT_EQ(err.find("target_value"), std::string::npos) << err;
    EXPECT_EQ(err.find("kLossless"), std::string::npos) << err;
  }
}

// The lines of an OBJ text but comments.
std::string WithoutComments(const std::string& text) {
  std::string out;
  size_t at = 0;
  while (at < text.size()) {
    size_t eol = text.find('\n', at);
    if (eol == std::string::npos) eol = text.size();
    if (text[at] != '#') out += text.substr(at, eol - at) + "\n";
    at = eol + 1;
  }
  return out;
}

TEST(CliAttributes, ObjFramesKeepUvsNormalsAndGroupsThroughEncodeAndDecode) {
  TempDir dir;
  std::filesystem::create_directory(dir / "src");
  const std::string tail =
      "vt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\nvn 0 1 0\ng front\nusemtl red\ns 1\nf 1/1/1 2/2/1 3/3/1\n"
      "g back\nusemtl blue\ns off\nf 1/1/2 3/3/2 4//2\n";
  const std::string f1 = "mtllib m.mtl\no Card\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n" + tail;
  const std::string f2 = "mtllib m.mtl\no Card\nv 0 0 0.5\nv 1 0 0.25\nv 1 1 0\nv 0 1 0\n" + tail;
  test::WriteBytes(dir / "src/0001.obj", f1 + "l 1 2\n");
  test::WriteBytes(dir / "src/0002.obj", f2 + "l 1 2\n");
  CliResult r = RunCli("encode " + ShellQuote(dir / "src") + " -o " + ShellQuote(dir / "a.mcw") +
                       " --lossless");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: " + (dir / "src/0001.obj") +
                       ": 1 `l` statement (first at line 20) not kept"),
            std::string::npos)
      << r.err;
  r = RunCli("info " + ShellQuote(dir / "a.mcw"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("mcw format 1.2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("UVs      3 values, 5 corners, lossless (float32 bits)"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("normals  2 values, 6 corners, lossless"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("statements 8: 1 mtllib, 1 o, 2 g, 2 usemtl, 2 s"), std::string::npos)
      << r.out;
  // Decoded: the same files but for the comment and the line not kept.
  r = RunCli("decode " + ShellQuote(dir / "a.mcw") + " -o " + ShellQuote(dir / "out/"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(WithoutComments(test::ReadBytes(dir / "out/0001.obj")), f1);
  EXPECT_EQ(WithoutComments(test::ReadBytes(dir / "out/0002.obj")), f2);
  // Quantized: the precision is stated.
  r = RunCli("encode " + ShellQuote(dir / "src") + " -o " + ShellQuote(dir / "q.mcw") +
             " --attributes-bits 12 -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCli("info " + ShellQuote(dir / "q.mcw"));
  EXPECT_NE(r.out.find("UVs      3 values, 5 corners, 12 bits per coordinate (step <= 0.000244, "
                       "error <= 0.000122)"),
            std::string::npos)
      << r.out;
  r = RunCli("encode " + ShellQuote(dir / "src") + " -o " + ShellQuote(dir / "x.mcw") +
             " --attributes-bits 25");
  EXPECT_EQ(r.exit_code, 2) << r.err;
}

}  // namespace
}  // namespace mcw
