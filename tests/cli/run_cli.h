// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Runs the built mcw binary and captures its exit code, stdout and stderr.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>

#include "io/file.h"
#include "tests/test_util.h"

namespace mcw::test {

struct CliResult {
  int exit_code = -1;
  std::string out, err;
};

inline std::string ShellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'') q += "'\\''";
    else q += c;
  }
  return q + "'";
}

// `args` is appended to the binary path as shell words (quote them yourself).
inline CliResult RunCli(const std::string& args, const std::string& binary = MCW_BINARY) {
  TempDir tmp;
  const std::string cmd = ShellQuote(binary) + " " + args + " >" + ShellQuote(tmp / "out") + " 2>" +
                          ShellQuote(tmp / "err") + " </dev/null";
  int st = std::system(cmd.c_str());
  CliResult r;
  r.exit_code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  r.out = ReadBytes(tmp / "out");
  r.err = ReadBytes(tmp / "err");
  return r;
}

}  // namespace mcw::test
