// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Runs the built mcw binary and captures its exit code, stdout and stderr.
#pragma once

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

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
    if (c == '\'')
      q += "'\\''";
    else
      q += c;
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

// Runs mcw with ARGS (no shell), stderr to `err_path`, its address space
// limited to `as_bytes` (0: not limited): its exit code (128 + signal when
// killed), peak RSS, wall time and stderr.
struct Measured {
  int exit_code = -1;
  long max_rss_kb = 0;
  double seconds = 0;
  std::string err;
};
inline Measured RunMeasured(const std::vector<std::string>& args, const std::string& err_path,
                            uint64_t as_bytes = 0) {
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    if (as_bytes > 0) {
      rlimit r{rlim_t(as_bytes), rlim_t(as_bytes)};
      setrlimit(RLIMIT_AS, &r);
    }
    FILE* f = std::fopen(err_path.c_str(), "w");
    if (f) dup2(fileno(f), 2);
    std::vector<std::string> copy = args;
    std::string bin = MCW_BINARY;
    std::vector<char*> argv = {bin.data()};
    for (std::string& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(bin.c_str(), argv.data());
    _exit(127);
  }
  int st = 0;
  rusage ru{};
  Measured m;
  if (wait4(pid, &st, 0, &ru) == pid) {
    m.exit_code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    m.max_rss_kb = ru.ru_maxrss;
  }
  m.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  m.err = ReadBytes(err_path);
  return m;
}

}  // namespace mcw::test
