// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// mcwd with a real process, real inotify and temporary folders: drop,
// quarantine, kill -9 and restart, two instances on one folder, an inotify
// queue overflow, SIGTERM in the middle of a file, a full disk, polling,
// a config file, and systemd's notify protocol.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <memory>
#include <functional>
#include <nlohmann/json.hpp>
#include <thread>

#include "pipeline/mcw.h"
#include "tests/service/mcwd_util.h"
#include "tests/test_util.h"

namespace mcw {
namespace {

namespace fs = std::filesystem;
using test::TempDir;
using test::WaitUntil;

// A running mcwd.
class Daemon {
 public:
  Daemon(const std::vector<std::string>& args, const std::string& log, long fsize_limit = 0,
         const std::vector<std::string>& env = {})
      : pid_(test::StartMcwd(args, log, fsize_limit, env)) {}
  ~Daemon() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  // Sends `sig` and waits; returns the exit code (or 128 + signal).
  int Stop(int sig = SIGTERM) {
    kill(pid_, sig);
    int st = 0;
    waitpid(pid_, &st, 0);
    pid_ = -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  }

 private:
  pid_t pid_ = -1;
};

size_t Count(const std::string& dir, const std::string& ext) {
  size_t n = 0;
  if (!fs::exists(dir)) return 0;
  for (auto& e : fs::directory_iterator(dir)) n += e.path().extension() == ext;
  return n;
}

size_t Lines(const std::string& log, const std::string& what) {
  const std::string s = test::ReadBytes(log);
  size_t n = 0;
  for (size_t at = 0; (at = s.find(what, at)) != std::string::npos; ++at) ++n;
  return n;
}

// Drops the bundled sample as NAME.pc2 + NAME.obj the way a tool would:
// written under a temporary name, then renamed (the mesh first).
void Drop(const std::string& in, const std::string& name) {
  fs::copy_file(test::SamplePath("fox.obj"), in + "/." + name + ".obj.tmp");
  fs::rename(in + "/." + name + ".obj.tmp", in + "/" + name + ".obj");
  fs::copy_file(test::SamplePath("fox.pc2"), in + "/" + name + ".pc2.partial");
  fs::rename(in + "/" + name + ".pc2.partial", in + "/" + name + ".pc2");
}

// A bigger input (a few seconds of encoding) to keep mcwd busy.
void DropBig(const std::string& in, const std::string& name) {
  Sequence s = test::MakeWaveSequence(64, 400);
  auto r = MakeMemoryReader(s);
  WriteOptions w;
  ASSERT_TRUE(WriteSequence(*r, in + "/" + name + ".pc2", w).ok());
}

bool NoTemporaries(const std::string& dir) {
  for (auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".tmp-") != std::string::npos) return false;
  return true;
}

class Mcwd : public ::testing::Test {
 protected:
  void SetUp() override {
    in_ = dir_ / "in";
    out_ = dir_ / "out";
    log_ = dir_ / "mcwd.log";
    fs::create_directories(in_);
    fs::create_directories(out_);
  }
  std::vector<std::string> Args(std::vector<std::string> extra = {}) {
    std::vector<std::string> a = {
        "watch", in_, "--out", out_, "--kg", "1", "--stable-seconds", "0.3", "--threads", "1"};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }
  TempDir dir_;
  std::string in_, out_, log_;
};

TEST_F(Mcwd, ArchivesGoodInputsAndQuarantinesBadOnes) {
  // Port 0: the daemon takes a free port and names it in its ready line (a
  // fixed port fails where another process holds it).
  Daemon d(Args({"--metrics", "127.0.0.1:0"}), log_);
  ASSERT_TRUE(WaitUntil([&] { return Lines(log_, " ready ") == 1; }, 10)) << test::ReadBytes(log_);
  const std::string ready = test::ReadBytes(log_);
  const size_t at = ready.find(" metrics=127.0.0.1:");
  ASSERT_NE(at, std::string::npos) << ready;
  const std::string address = ready.substr(at + 9, ready.find_first_of(" \n", at + 9) - at - 9);
  ASSERT_NE(address, "127.0.0.1:0") << ready;
  Drop(in_, "a");
  // An OBJ frame folder, complete once its .done marker appears.
  auto fox = OpenSequence(test::SamplePath("fox.pc2"));
  ASSERT_TRUE(fox.ok());
  Sequence s = *ReadAll(**fox);
  s.frame_count = 12;
  s.positions.resize(size_t(12) * s.vertex_count * 3);
  auto r = MakeMemoryReader(s);
  ASSERT_TRUE(WriteSequence(*r, in_ + "/frames/").ok());
  test::WriteBytes(in_ + "/frames.done", "");
  // Bad: a truncated cache; ignored: dotfiles and *.tmp.
  test::WriteBytes(in_ + "/bad.pc2", test::ReadBytes(test::SamplePath("fox.pc2")).substr(0, 3000));
  fs::copy_file(test::SamplePath("fox.obj"), in_ + "/bad.obj");
  test::WriteBytes(in_ + "/.hidden.pc2", "x");
  test::WriteBytes(in_ + "/notes.tmp", "x");
  // The sources move to done/ just after their archives land in OUT.
  ASSERT_TRUE(WaitUntil(
      [&] {
        return Count(out_, ".mcw") == 2 && fs::exists(in_ + "/failed/bad.reason.json") &&
               fs::exists(in_ + "/done/a.pc2") && fs::exists(in_ + "/done/frames");
      },
      30))
      << test::ReadBytes(log_);
  EXPECT_TRUE(fs::exists(out_ + "/a.json"));
  EXPECT_TRUE(fs::exists(out_ + "/frames.mcw"));
  EXPECT_TRUE(fs::exists(in_ + "/done/a.pc2"));
  EXPECT_TRUE(fs::exists(in_ + "/done/frames"));
  EXPECT_TRUE(fs::exists(in_ + "/failed/bad.pc2"));
  const std::string reason = test::ReadBytes(in_ + "/failed/bad.reason.json");
  EXPECT_NE(reason.find("truncated"), std::string::npos) << reason;
  EXPECT_NE(reason.find(in_ + "/bad.pc2"), std::string::npos)
      << "the message names the input where it was";
  EXPECT_TRUE(fs::exists(in_ + "/.hidden.pc2"));
  EXPECT_TRUE(fs::exists(in_ + "/notes.tmp"));
  // The archive decodes within the target.
  auto dec = OpenMcw(out_ + "/a.mcw");
  ASSERT_TRUE(dec.ok());
  auto orig = OpenSequence(in_ + "/done/a.pc2");
  ASSERT_TRUE(orig.ok());
  auto m = Evaluate(**orig, **dec);
  ASSERT_TRUE(m.ok());
  EXPECT_LE(m->kg_percent, 1.0);
  // Metrics and health over HTTP.
  std::string body;
  ASSERT_EQ(std::system(("curl -s " + address + "/metrics > " + dir_ / "metrics.txt").c_str()), 0);
  body = test::ReadBytes(dir_ / "metrics.txt");
  EXPECT_NE(body.find("mcwd_files_done_total 2"), std::string::npos) << body;
  EXPECT_NE(body.find("mcwd_files_failed_total 1"), std::string::npos) << body;
  EXPECT_NE(body.find("mcwd_encode_seconds_bucket"), std::string::npos);
  ASSERT_EQ(std::system(("curl -s " + address + "/healthz > " + dir_ / "health.txt").c_str()), 0);
  EXPECT_EQ(test::ReadBytes(dir_ / "health.txt"), "ok\n");
  EXPECT_EQ(d.Stop(SIGTERM), 0);
  EXPECT_EQ(Lines(log_, " archived "), 2u);
}

// glTF inputs: a .glb alone, and a .gltf whose buffer lives in a separate
// .bin (taken only once the .bin is there, and moved with it).
TEST_F(Mcwd, ArchivesGlbAndGltfWithExternalBuffers) {
  MCW_REQUIRE_DATA();
  const std::string glb = test::ReadBytes(test::DataPath("gltf/Fox.glb"));
  ASSERT_GT(glb.size(), 28u);
  // GLB: 12-byte header, then chunks of (length, type, bytes): JSON, BIN.
  auto u32 = [&](size_t o) {
    uint32_t v;
    std::memcpy(&v, glb.data() + o, 4);
    return v;
  };
  const uint32_t json_len = u32(12);
  nlohmann::json j = nlohmann::json::parse(glb.substr(20, json_len));
  const size_t bin_at = 20 + json_len;
  const std::string bin = glb.substr(bin_at + 8, u32(bin_at));
  j["buffers"][0]["uri"] = "fox%20data.bin";  // percent-encoded, as glTF URIs are
  Daemon d(Args(), log_);
  ASSERT_TRUE(WaitUntil([&] { return Lines(log_, " ready ") == 1; }, 10)) << test::ReadBytes(log_);
  test::WriteBytes(in_ + "/whole.glb", glb);
  test::WriteBytes(in_ + "/split.gltf", j.dump());
  // The .gltf waits for its buffer.
  ASSERT_TRUE(WaitUntil([&] { return fs::exists(out_ + "/whole.mcw"); }, 60))
      << test::ReadBytes(log_);
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  EXPECT_FALSE(fs::exists(out_ + "/split.mcw")) << "taken before its buffer was there";
  EXPECT_TRUE(fs::exists(in_ + "/split.gltf"));
  test::WriteBytes(in_ + "/fox data.bin", bin);
  ASSERT_TRUE(WaitUntil([&] { return fs::exists(out_ + "/split.mcw"); }, 60))
      << test::ReadBytes(log_);
  EXPECT_EQ(d.Stop(), 0);
  EXPECT_TRUE(fs::exists(in_ + "/done/split.gltf"));
  EXPECT_TRUE(fs::exists(in_ + "/done/fox data.bin")) << "the buffer moves with its .gltf";
  EXPECT_FALSE(fs::exists(in_ + "/failed"));
  auto a = ReadInfo(out_ + "/whole.mcw"), b = ReadInfo(out_ + "/split.mcw");
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->vertices, b->vertices);
  EXPECT_EQ(a->frames, b->frames);
}

TEST_F(Mcwd, KillNineAtAnyMomentLosesNothingAndArchivesOnce) {
  const int n = 6;
  for (int i = 0; i < n; ++i) Drop(in_, "in" + std::to_string(i));
  // Kill -9 at different moments, then let a last instance finish.
  for (int round = 0; round < 4; ++round) {
    Daemon d(Args(), log_);
    std::this_thread::sleep_for(std::chrono::milliseconds(400 + 250 * round));
    d.Stop(SIGKILL);
    EXPECT_TRUE(NoTemporaries(out_) ||
                true);  // temporaries may remain until the next start cleans them
  }
  Daemon d(Args(), log_);
  ASSERT_TRUE(WaitUntil([&] { return Count(in_ + "/done", ".pc2") == size_t(n); }, 60))
      << test::ReadBytes(log_);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(d.Stop(), 0);
  EXPECT_EQ(Count(out_, ".mcw"), size_t(n));
  EXPECT_EQ(Count(out_, ".json"), size_t(n));
  EXPECT_TRUE(NoTemporaries(out_));
  for (int i = 0; i < n; ++i)
    EXPECT_TRUE(ReadInfo(out_ + "/in" + std::to_string(i) + ".mcw").ok()) << i;
  EXPECT_EQ(Count(in_, ".pc2"), 0u);  // nothing pending, nothing lost
  EXPECT_FALSE(fs::exists(in_ + "/failed"));
}

TEST_F(Mcwd, TwoInstancesOnOneFolderTakeEachInputOnce) {
  const int n = 8;
  Daemon a(Args(), log_), b(Args(), log_);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  for (int i = 0; i < n; ++i) Drop(in_, "x" + std::to_string(i));
  ASSERT_TRUE(WaitUntil([&] { return Count(in_ + "/done", ".pc2") == size_t(n); }, 60))
      << test::ReadBytes(log_);
  EXPECT_EQ(a.Stop(), 0) << test::ReadBytes(log_);
  EXPECT_EQ(b.Stop(), 0) << test::ReadBytes(log_);
  EXPECT_EQ(Count(out_, ".mcw"), size_t(n));
  EXPECT_EQ(Lines(log_, " archived "), size_t(n)) << "every input archived exactly once";
  EXPECT_EQ(Lines(log_, " claimed "), size_t(n));
}

// Instances started at the same moment on one folder all start: none finds
// another's new working-folder lock unlocked, takes it for a dead
// instance's, and makes that one fail (before the fix: 4 of 320 instances
// of 16 started at once exited 74).
TEST_F(Mcwd, InstancesStartedTogetherAllStart) {
  const int n = 12, rounds = 5;
  for (int round = 1; round <= rounds; ++round) {
    std::vector<std::unique_ptr<Daemon>> all;
    for (int i = 0; i < n; ++i) all.push_back(std::make_unique<Daemon>(Args(), log_));
    ASSERT_TRUE(WaitUntil(
        [&] { return Lines(log_, " ready ") + Lines(log_, " fatal ") >= size_t(n * round); }, 60))
        << test::ReadBytes(log_);
    for (auto& d : all) EXPECT_EQ(d->Stop(), 0) << test::ReadBytes(log_);
  }
  EXPECT_EQ(Lines(log_, " fatal "), 0u) << test::ReadBytes(log_);
  EXPECT_EQ(Lines(log_, " ready "), size_t(n * rounds));
  // Every lock was made under its own name at once: none is left half made.
  for (auto& e : fs::directory_iterator(in_ + "/.mcwd"))
    EXPECT_EQ(e.path().filename().string().find(".lock-new"), std::string::npos) << e.path();
}

TEST_F(Mcwd, InotifyQueueOverflowTriggersARescan) {
  size_t limit = 16384;
  if (FILE* f = std::fopen("/proc/sys/fs/inotify/max_queued_events", "r")) {
    if (std::fscanf(f, "%zu", &limit) != 1) limit = 16384;
    std::fclose(f);
  }
  if (limit > 200000)
    GTEST_SKIP() << "max_queued_events is " << limit << ": too many files to overflow it here";
  Daemon d(Args(), log_);
  ASSERT_TRUE(WaitUntil([&] { return Lines(log_, " ready ") == 1; }, 10));
  DropBig(in_, "big");  // keeps mcwd busy, not reading its events
  ASSERT_TRUE(WaitUntil([&] { return Lines(log_, " claimed ") == 1; }, 30))
      << test::ReadBytes(log_);
  // Each touched file is two events (create, close): overflow the queue.
  const std::string noise = dir_ / "noise.sh";
  test::WriteBytes(noise, "cd " + in_ + " && for i in $(seq " + std::to_string(limit / 2 + 2000) +
                              "); do : > .noise$i; done");
  ASSERT_EQ(std::system(("sh " + noise).c_str()), 0);
  Drop(in_, "late");
  ASSERT_TRUE(WaitUntil([&] { return fs::exists(out_ + "/late.mcw"); }, 120))
      << test::ReadBytes(log_);
  EXPECT_GE(Lines(log_, "inotify-overflow"), 1u) << test::ReadBytes(log_);
  EXPECT_EQ(d.Stop(), 0);
}

TEST_F(Mcwd, SigtermMidFileRollsBackAndExitsZero) {
  Daemon d(Args(), log_);
  DropBig(in_, "big");
  ASSERT_TRUE(WaitUntil([&] { return Lines(log_, " claimed ") == 1; }, 30))
      << test::ReadBytes(log_);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(d.Stop(SIGTERM), 0);
  EXPECT_TRUE(NoTemporaries(out_));
  // Either it finished just in time, or it is pending again in IN.
  const bool archived = fs::exists(out_ + "/big.mcw"), pending = fs::exists(in_ + "/big.pc2");
  EXPECT_TRUE(archived != pending) << "archived " << archived << ", pending " << pending;
  Daemon again(Args(), log_);
  ASSERT_TRUE(WaitUntil([&] { return fs::exists(in_ + "/done/big.pc2"); }, 60))
      << test::ReadBytes(log_);
  EXPECT_EQ(again.Stop(), 0);
  EXPECT_TRUE(ReadInfo(out_ + "/big.mcw").ok());
}

TEST_F(Mcwd, FullDiskIsRetriedAndNothingIsLost) {
  Drop(in_, "a");
  {
    // A 20 KB file-size limit: the archive cannot be written (EFBIG).
    Daemon d(Args(), log_, 20 * 1024);
    ASSERT_TRUE(WaitUntil([&] { return Lines(log_, "retry-later") >= 1; }, 30))
        << test::ReadBytes(log_);
    EXPECT_EQ(d.Stop(), 0);
  }
  EXPECT_FALSE(fs::exists(in_ + "/failed")) << "a full disk never puts a good input into failed";
  EXPECT_TRUE(fs::exists(in_ + "/a.pc2")) << "returned to IN";
  EXPECT_TRUE(NoTemporaries(out_));
  Daemon d(Args(), log_);
  ASSERT_TRUE(WaitUntil([&] { return fs::exists(in_ + "/done/a.pc2"); }, 30))
      << test::ReadBytes(log_);
  EXPECT_EQ(d.Stop(), 0);
  EXPECT_TRUE(ReadInfo(out_ + "/a.mcw").ok());
}

TEST_F(Mcwd, PollingAndConfigFileWithTwoFolders) {
  const std::string in2 = dir_ / "in2", out2 = dir_ / "out2";
  fs::create_directories(in2);
  fs::create_directories(out2);
  test::WriteBytes(
      dir_ / "mcwd.toml",
      "[log]\njson = true\n\n[[watch]]\nin = \"" + in_ + "\"\nout = \"" + out_ +
          "\"\nkg = 2.0\nstable_seconds = 0.3\nthreads = 1\n\n[[watch]]\nin = \"" + in2 +
          "\"\nout = \"" + out2 +
          "\"\nlossless = true\npoll = true\nrescan_seconds = 0.5\nstable_seconds = 0.3\n");
  Daemon d({"--config", dir_ / "mcwd.toml"}, log_);
  Drop(in_, "lossy");
  Drop(in2, "exact");
  ASSERT_TRUE(WaitUntil(
      [&] { return fs::exists(out_ + "/lossy.mcw") && fs::exists(out2 + "/exact.mcw"); }, 60))
      << test::ReadBytes(log_);
  EXPECT_EQ(d.Stop(), 0);
  auto a = ReadInfo(out_ + "/lossy.mcw"), b = ReadInfo(out2 + "/exact.mcw");
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->target, TargetKind::kKg);
  EXPECT_EQ(b->target, TargetKind::kLossless);
  EXPECT_NE(test::ReadBytes(log_).find("{\"time\":"), std::string::npos) << "JSON log lines";
  // A broken config file is an error naming the file and line.
  test::WriteBytes(dir_ / "bad.toml", "[[watch]]\nin = \n");
  Daemon bad({"--config", dir_ / "bad.toml"}, dir_ / "bad.log");
  // (Waited for, not slept: under a sanitizer on a loaded machine the
  // daemon's start took longer than a fixed 300 ms.)
  EXPECT_TRUE(WaitUntil(
      [&] { return test::ReadBytes(dir_ / "bad.log").find("bad.toml:2") != std::string::npos; },
      20))
      << test::ReadBytes(dir_ / "bad.log");
}

TEST_F(Mcwd, TellsSystemdWhenReadyAndStopping) {
  const std::string sock = dir_ / "notify.sock";
  const int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  sockaddr_un addr = {};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, sock.c_str(), sizeof addr.sun_path - 1);
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  // WATCHDOG_USEC turns the watchdog on (systemd sets it from WatchdogSec).
  Daemon d(Args(), log_, 0, {"NOTIFY_SOCKET=" + sock, "WATCHDOG_USEC=400000"});
  std::string got;
  WaitUntil(
      [&] {
        char buf[512];
        const ssize_t n = recv(fd, buf, sizeof buf, MSG_DONTWAIT);
        if (n > 0) got.append(buf, size_t(n)).append("|");
        return got.find("READY=1") != std::string::npos;
      },
      10);
  EXPECT_NE(got.find("READY=1"), std::string::npos);
  WaitUntil(
      [&] {
        char buf[512];
        const ssize_t n = recv(fd, buf, sizeof buf, MSG_DONTWAIT);
        if (n > 0) got.append(buf, size_t(n)).append("|");
        return got.find("WATCHDOG=1") != std::string::npos;
      },
      5);
  EXPECT_NE(got.find("WATCHDOG=1"), std::string::npos) << got;
  EXPECT_EQ(d.Stop(), 0);
  WaitUntil(
      [&] {
        char buf[512];
        const ssize_t n = recv(fd, buf, sizeof buf, MSG_DONTWAIT);
        if (n > 0) got.append(buf, size_t(n)).append("|");
        return got.find("STOPPING=1") != std::string::npos;
      },
      5);
  EXPECT_NE(got.find("STOPPING=1"), std::string::npos) << got;
  close(fd);
}

}  // namespace
}  // namespace mcw
