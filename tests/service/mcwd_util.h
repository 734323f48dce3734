// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Helpers for the mcwd tests that run the real daemon: start it, run it to
// its exit with a time limit, wait for a condition, list folders.
#pragma once

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "tests/test_util.h"

namespace mcw::test {

namespace mfs = std::filesystem;

// Starts mcwd with ARGS, stderr appended to `log`; `fsize_limit` > 0 sets
// RLIMIT_FSIZE (a full disk), `env` adds NAME=VALUE entries.
inline pid_t StartMcwd(const std::vector<std::string>& args, const std::string& log,
                       long fsize_limit = 0, const std::vector<std::string>& env = {}) {
  const pid_t pid = fork();
  if (pid == 0) {
    if (fsize_limit > 0) {
      rlimit r{rlim_t(fsize_limit), rlim_t(fsize_limit)};
      setrlimit(RLIMIT_FSIZE, &r);
    }
    for (const std::string& e : env) putenv(const_cast<char*>(e.c_str()));
    FILE* f = std::fopen(log.c_str(), "a");
    if (f) dup2(fileno(f), 2);
    std::vector<char*> argv;
    std::string bin = MCWD_BINARY;
    argv.push_back(bin.data());
    std::vector<std::string> copy = args;
    for (std::string& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(bin.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

// Runs mcwd to its exit; kills it after `seconds` and returns -1 then.
inline int RunMcwd(const std::vector<std::string>& args, const std::string& log, double seconds) {
  const pid_t pid = StartMcwd(args, log);
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  int st = 0;
  while (std::chrono::steady_clock::now() < end) {
    if (waitpid(pid, &st, WNOHANG) == pid)
      return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill(pid, SIGKILL);
  waitpid(pid, &st, 0);
  return -1;
}

inline bool WaitUntil(const std::function<bool()>& cond, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (cond()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return cond();
}

// Names in a folder (not following links), sorted; empty if it is missing.
inline std::vector<std::string> Names(const std::string& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (auto& e : mfs::directory_iterator(dir, ec)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

inline std::string Joined(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : " ") + x;
  return s;
}

// NAME.pc2 + NAME.obj from the bundled sample (first `frames` frames if > 0).
inline void DropFox(const std::string& in, const std::string& name, uint32_t frames = 0) {
  if (frames == 0) {
    mfs::copy_file(SamplePath("fox.obj"), in + "/" + name + ".obj");
    mfs::copy_file(SamplePath("fox.pc2"), in + "/" + name + ".pc2");
    return;
  }
  auto fox = OpenSequence(SamplePath("fox.pc2"));
  ASSERT_TRUE(fox.ok());
  Sequence s = *ReadAll(**fox);
  s.frame_count = frames;
  s.positions.resize(size_t(frames) * s.vertex_count * 3);
  auto r = MakeMemoryReader(s);
  const std::string tmp = in + "/." + name + ".stage";
  mfs::create_directories(tmp);
  WriteOptions w;
  w.write_mesh = false;
  ASSERT_TRUE(WriteSequence(*r, tmp + "/" + name + ".pc2", w).ok());
  mfs::copy_file(SamplePath("fox.obj"), in + "/" + name + ".obj");
  mfs::rename(tmp + "/" + name + ".pc2", in + "/" + name + ".pc2");
  mfs::remove_all(tmp);
}

}  // namespace mcw::test
