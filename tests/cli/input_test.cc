// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Cheap inputs that must not cost a lot, and headers that must not pass:
// synthetic PC2 and glTF files made here, read through mcw.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "tests/cli/run_cli.h"

namespace mcw {
namespace {

namespace fs = std::filesystem;
using test::CliResult;
using test::RunCli;
using test::ShellQuote;
using test::TempDir;

std::string Le32(uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); }
std::string LeF(float f) { return std::string(reinterpret_cast<const char*>(&f), 4); }

// A PC2 of one triangle, two frames, with the given start frame and rate.
std::string Pc2(float start, float rate) {
  std::string s("POINTCACHE2\0", 12);
  s += Le32(1) + Le32(3) + LeF(start) + LeF(rate) + Le32(2);
  for (int f = 0; f < 2; ++f)
    for (int v = 0; v < 9; ++v) s += LeF(float(v + f));
  return s;
}

TEST(CliInput, APc2WithANonFiniteStartOrRateIsRefusedAtOpen) {
  TempDir dir;
  test::WriteBytes(dir / "t.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  struct Case {
    float start, rate;
    const char* what;
  };
  for (const Case& c : {Case{NAN, 1, "start frame is not a finite number"},
                        Case{INFINITY, 1, "start frame is not a finite number"},
                        Case{0, NAN, "sample rate is not a finite number"},
                        Case{0, -INFINITY, "sample rate is not a finite number"}}) {
    SCOPED_TRACE(c.what);
    test::WriteBytes(dir / "t.pc2", Pc2(c.start, c.rate));
    for (const std::string cmd : {"convert", "encode"}) {
      const std::string out = dir / (cmd == "convert" ? "o.mdd" : "o.mcw");
      CliResult r = RunCli(cmd + " " + ShellQuote(dir / "t.pc2") + " -o " + ShellQuote(out) + " -q");
      EXPECT_EQ(r.exit_code, 65) << cmd << ": " << r.err;
      EXPECT_NE(r.err.find(dir / "t.pc2"), std::string::npos) << r.err;
      EXPECT_NE(r.err.find(c.what), std::string::npos) << r.err;
      EXPECT_FALSE(fs::exists(out));
    }
  }
  test::WriteBytes(dir / "t.pc2", Pc2(-5, 0.5));
  CliResult r = RunCli("convert " + ShellQuote(dir / "t.pc2") + " -o " + ShellQuote(dir / "ok.pc2") + " -q");
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

}  // namespace
}  // namespace mcw
