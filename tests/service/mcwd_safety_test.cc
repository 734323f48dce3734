// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// mcwd against hostile folders (issue #17, "nothing lost, nothing stale"):
// links and special files, name collisions, glTF URIs, multi-clip glTF,
// multi-mesh Alembic,
// long names, log escaping.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstring>
#include <map>

#include <nlohmann/json.hpp>

#include "io/alembic.h"
#include "pipeline/mcw.h"
#include "tests/abc_util.h"
#include "tests/service/mcwd_util.h"

namespace mcw {
namespace {

namespace fs = std::filesystem;
using namespace test;

class McwdSafety : public ::testing::Test {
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
        "watch", in_,         "--out", out_,    "--kg", "1", "--stable-seconds",
        "0.2",   "--threads", "1",     "--once"};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }
  std::string Log() { return ReadBytes(log_); }
  // "HOST-PID": this host and a pid that has surely exited, as a dead
  // instance names its working folders (HOST-PID-N) and temporaries.
  static std::string DeadInstance() {
    char host[64] = {};
    ::gethostname(host, sizeof host - 1);
    const pid_t child = fork();
    if (child == 0) _exit(0);
    waitpid(child, nullptr, 0);
    return std::string(host) + "-" + std::to_string(child);
  }
  // The working folder IN/.mcwd/ID of a dead instance `id` (unlocked), with
  // NAME.pc2 + NAME.obj in it and killed while encoding them into
  // OUT/NAME.mcw (its journal, its reservation of the name).
  std::string DeadWhileEncoding(const std::string& id, const std::string& name) {
    const std::string work = in_ + "/.mcwd/" + id;
    fs::create_directories(work);
    WriteBytes(work + ".lock", "");
    DropFox(work, name);
    WriteBytes(work + "/.journal", R"({"phase":"encode","primary":")" + name +
                                       R"(.pc2","parts":[")" + name + R"(.pc2",")" + name +
                                       R"(.obj"],"targets":[{"stem":")" + name +
                                       R"(","clip":"","first":true}]})");
    WriteBytes(out_ + "/." + name + ".reserved", id);
    return work;
  }
  TempDir dir_;
  std::string in_, out_, log_;
};

size_t Lines(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = 0; (at = text.find(what, at)) != std::string::npos; ++at) ++n;
  return n;
}

bool IsLink(const std::string& p) {
  struct stat st;
  return ::lstat(p.c_str(), &st) == 0 && S_ISLNK(st.st_mode);
}

// An archive of WORK/NAME.pc2 (+ NAME.obj) as mcwd makes it: with the
// source identity and settings in its metadata.
bool EncodeAsMcwd(const std::string& work, const std::string& name, const EncodeOptions& options,
                  const std::string& out) {
  OpenOptions open;
  open.require_mesh = true;
  open.mesh_path = work + "/" + name + ".obj";
  auto src = OpenSequence(work + "/" + name + ".pc2", open);
  auto id = IdentifySource(work + "/" + name + ".pc2", open);
  if (!src.ok() || !id.ok()) return false;
  EncodeOptions o = options;
  o.metadata = SourceMetadata(*id, SettingsText(o, open));
  return EncodeToFile(**src, out, o).ok();
}

// Item 1: a link is moved as a link (never read through), a FIFO is never
// opened (it would block the daemon), and each gets a reason saying what it is.
TEST_F(McwdSafety, LinksAndSpecialFilesAreQuarantinedWithoutBeingOpened) {
  const std::string outside = dir_ / "outside";
  fs::create_directories(outside);
  DropFox(outside, "secret");
  fs::create_symlink(outside + "/secret.pc2", in_ + "/link.pc2");
  fs::copy_file(SamplePath("fox.obj"), in_ + "/link.obj");
  ASSERT_EQ(::mkfifo((in_ + "/pipe.pc2").c_str(), 0644), 0);
  fs::copy_file(SamplePath("fox.obj"), in_ + "/pipe.obj");
  DropFox(in_, "ln");  // a regular ln.pc2 whose mesh is a link
  fs::remove(in_ + "/ln.obj");
  fs::create_symlink(outside + "/secret.obj", in_ + "/ln.obj");
  DropFox(in_, "zgood");
  ASSERT_EQ(RunMcwd(Args(), log_, 40), 0) << Log();
  // The good input behind them is archived: nothing blocked the daemon.
  EXPECT_TRUE(fs::exists(out_ + "/zgood.mcw")) << Log();
  EXPECT_FALSE(fs::exists(out_ + "/link.mcw")) << "a symlinked input was read through";
  EXPECT_FALSE(fs::exists(out_ + "/ln.mcw")) << "a symlinked mesh was read through";
  EXPECT_FALSE(fs::exists(out_ + "/pipe.mcw"));
  const std::string failed = in_ + "/failed";
  EXPECT_TRUE(IsLink(failed + "/link.pc2")) << Joined(Names(failed));
  EXPECT_TRUE(IsLink(failed + "/ln.obj")) << Joined(Names(failed));
  struct stat st;
  EXPECT_TRUE(::lstat((failed + "/pipe.pc2").c_str(), &st) == 0 && S_ISFIFO(st.st_mode))
      << Joined(Names(failed));
  const std::string r1 = ReadBytes(failed + "/link.pc2.reason.json");
  EXPECT_NE(r1.find("symbolic link"), std::string::npos) << r1;
  EXPECT_NE(r1.find(in_ + "/link.pc2"), std::string::npos) << r1;
  const std::string r2 = ReadBytes(failed + "/pipe.pc2.reason.json");
  EXPECT_NE(r2.find("FIFO"), std::string::npos) << r2;
  const std::string r3 = ReadBytes(failed + "/ln.obj.reason.json");
  EXPECT_NE(r3.find("symbolic link"), std::string::npos) << r3;
  // What the links pointed to is untouched, and nothing was written there.
  EXPECT_EQ(Names(outside), (std::vector<std::string>{"secret.obj", "secret.pc2"}));
  // The regular companions wait in IN for a real partner.
  EXPECT_TRUE(fs::exists(in_ + "/link.obj"));
  EXPECT_TRUE(fs::exists(in_ + "/pipe.obj"));
  EXPECT_TRUE(fs::exists(in_ + "/ln.pc2"));
}

// Item 1: inside an OBJ frame folder, a linked frame makes the whole input
// bad (the reader would follow it).
TEST_F(McwdSafety, LinkInsideAnObjFolderQuarantinesTheFolder) {
  const std::string outside = dir_ / "outside";
  fs::create_directories(outside);
  auto fox = OpenSequence(SamplePath("fox.pc2"));
  ASSERT_TRUE(fox.ok());
  Sequence s = *ReadAll(**fox);
  s.frame_count = 4;
  s.positions.resize(size_t(4) * s.vertex_count * 3);
  auto r = MakeMemoryReader(s);
  ASSERT_TRUE(WriteSequence(*r, in_ + "/frames/").ok());
  std::string first;
  for (const std::string& n : Names(in_ + "/frames")) {
    if (first.empty() && n.size() > 4 && n.substr(n.size() - 4) == ".obj") first = n;
  }
  ASSERT_FALSE(first.empty());
  fs::rename(in_ + "/frames/" + first, outside + "/" + first);
  fs::create_symlink(outside + "/" + first, in_ + "/frames/" + first);
  WriteBytes(in_ + "/frames.done", "");
  ASSERT_EQ(RunMcwd(Args(), log_, 40), 0) << Log();
  EXPECT_FALSE(fs::exists(out_ + "/frames.mcw"));
  EXPECT_TRUE(fs::exists(in_ + "/failed/frames/" + first) ||
              IsLink(in_ + "/failed/frames/" + first));
  const std::string why = ReadBytes(in_ + "/failed/frames.reason.json");
  EXPECT_NE(why.find("symbolic link"), std::string::npos) << why;
  EXPECT_NE(why.find(first), std::string::npos) << why;
  EXPECT_TRUE(fs::exists(outside + "/" + first));
}

// Item 1: a symlinked done/ or failed/ would let mcwd write outside its
// folders: the watch refuses to start (exit 74) and names the folder.
TEST_F(McwdSafety, SymlinkedDoneOrFailedFolderIsRefused) {
  const std::string outside = dir_ / "outside";
  fs::create_directories(outside);
  for (const char* which : {"done", "failed"}) {
    SCOPED_TRACE(which);
    fs::remove_all(in_);
    fs::remove_all(out_);
    fs::create_directories(in_);
    fs::create_directories(out_);
    fs::create_symlink(outside, in_ + "/" + which);
    DropFox(in_, "a");
    WriteBytes(in_ + "/bad.pc2", "not a cache");
    fs::copy_file(SamplePath("fox.obj"), in_ + "/bad.obj");
    const std::string log = dir_ / (std::string(which) + ".log");
    EXPECT_EQ(RunMcwd(Args(), log, 40), 74) << ReadBytes(log);
    EXPECT_NE(ReadBytes(log).find(in_ + "/" + which + ": a symbolic link"), std::string::npos)
        << ReadBytes(log);
    EXPECT_TRUE(Names(outside).empty()) << Joined(Names(outside));
    EXPECT_TRUE(fs::exists(in_ + "/a.pc2"));
  }
}

// Item 2: a NAME delivered again (different content, then the first content
// again) is archived under a distinct name each time; nothing lands in
// failed/, no archive, report or source in done/ is replaced.
TEST_F(McwdSafety, SameNameAgainIsArchivedUnderADistinctName) {
  DropFox(in_, "a");
  ASSERT_EQ(RunMcwd(Args(), log_, 40), 0) << Log();
  ASSERT_TRUE(fs::exists(out_ + "/a.mcw")) << Log();
  const std::string first = ReadBytes(out_ + "/a.mcw"), first_report = ReadBytes(out_ + "/a.json");
  DropFox(in_, "a", 12);
  ASSERT_EQ(RunMcwd(Args(), log_, 40), 0) << Log();
  DropFox(in_, "a");
  ASSERT_EQ(RunMcwd(Args(), log_, 40), 0) << Log();
  EXPECT_FALSE(fs::exists(in_ + "/failed")) << Joined(Names(in_ + "/failed")) << Log();
  EXPECT_EQ(Names(out_), (std::vector<std::string>{"a.2.json", "a.2.mcw", "a.3.json", "a.3.mcw",
                                                   "a.json", "a.mcw"}));
  EXPECT_EQ(ReadBytes(out_ + "/a.mcw"), first);
  EXPECT_EQ(ReadBytes(out_ + "/a.json"), first_report);
  auto two = ReadInfo(out_ + "/a.2.mcw");
  ASSERT_TRUE(two.ok());
  EXPECT_EQ(two->frames, 12u);
  const auto report = nlohmann::json::parse(ReadBytes(out_ + "/a.2.json"));
  EXPECT_EQ(report["output"], out_ + "/a.2.mcw");
  EXPECT_EQ(report["frames"], 12);
  // Each source kept in done/, beside its archive's name.
  EXPECT_EQ(ReadBytes(in_ + "/done/a.pc2"), ReadBytes(SamplePath("fox.pc2")));
  EXPECT_TRUE(fs::exists(in_ + "/done/a.2/a.pc2") && fs::exists(in_ + "/done/a.2/a.obj"))
      << Joined(Names(in_ + "/done"));
  EXPECT_TRUE(fs::exists(in_ + "/done/a.3/a.pc2")) << Joined(Names(in_ + "/done"));
  auto orig = OpenSequence(in_ + "/done/a.2/a.pc2");
  ASSERT_TRUE(orig.ok());
  EXPECT_EQ((*orig)->frame_count(), 12u);
}

// Item 2: two bad inputs of one name: two reasons, neither overwritten.
TEST_F(McwdSafety, ReasonsAreNeverOverwritten) {
  for (int i = 0; i < 2; ++i) {
    WriteBytes(in_ + "/bad.pc2", "not a cache " + std::to_string(i));
    fs::copy_file(SamplePath("fox.obj"), in_ + "/bad.obj");
    ASSERT_EQ(RunMcwd(Args(), log_, 40), 0) << Log();
  }
  const std::string failed = in_ + "/failed";
  EXPECT_TRUE(fs::exists(failed + "/bad.reason.json")) << Joined(Names(failed));
  EXPECT_TRUE(fs::exists(failed + "/bad.2.reason.json")) << Joined(Names(failed));
  EXPECT_EQ(ReadBytes(failed + "/bad.pc2"), "not a cache 0");
  EXPECT_EQ(ReadBytes(failed + "/bad.2/bad.pc2"), "not a cache 1") << Joined(Names(failed));
  const auto r = nlohmann::json::parse(ReadBytes(failed + "/bad.2.reason.json"));
  EXPECT_EQ(r["input"], in_ + "/bad.pc2");
}

// Item 2: NAME.pc2 and NAME.glb in IN together: both archived.
TEST_F(McwdSafety, PcTwoAndGlbOfOneNameAreBothArchived) {
  MCW_REQUIRE_DATA();
  DropFox(in_, "fox");
  fs::copy_file(DataPath("gltf/Fox.glb"), in_ + "/fox.glb");
  ASSERT_EQ(RunMcwd(Args(), log_, 60), 0) << Log();
  EXPECT_FALSE(fs::exists(in_ + "/failed")) << Joined(Names(in_ + "/failed")) << Log();
  EXPECT_TRUE(fs::exists(out_ + "/fox.mcw") && fs::exists(out_ + "/fox.2.mcw"))
      << Joined(Names(out_));
  EXPECT_TRUE(fs::exists(in_ + "/done/fox.glb") || fs::exists(in_ + "/done/fox.2/fox.glb"));
  EXPECT_TRUE(fs::exists(in_ + "/done/fox.pc2") || fs::exists(in_ + "/done/fox.2/fox.pc2"));
  EXPECT_TRUE(Names(in_) == (std::vector<std::string>{".mcwd", "done"})) << Joined(Names(in_));
}

// Fox.PC2 with Fox.OBJ, as Windows tools name them, is one input: archived,
// and both parts moved to done/ (issue #21: extensions in any case).
TEST_F(McwdSafety, UpperCaseExtensionsAreOneInput) {
  fs::copy_file(SamplePath("fox.pc2"), in_ + "/Fox.PC2");
  fs::copy_file(SamplePath("fox.obj"), in_ + "/Fox.OBJ");
  ASSERT_EQ(RunMcwd(Args(), log_, 60), 0) << Log();
  EXPECT_TRUE(fs::exists(out_ + "/Fox.mcw")) << Joined(Names(out_)) << Log();
  EXPECT_TRUE(fs::exists(in_ + "/done/Fox.PC2") && fs::exists(in_ + "/done/Fox.OBJ"))
      << Joined(Names(in_ + "/done"));
  EXPECT_FALSE(fs::exists(in_ + "/failed")) << Log();
}

// Fox.glb split into a .gltf (JSON, buffer URI `uri`) and its buffer bytes.
std::pair<std::string, std::string> SplitGlb(const std::string& uri) {
  const std::string glb = ReadBytes(DataPath("gltf/Fox.glb"));
  auto u32 = [&](size_t o) {
    uint32_t v;
    std::memcpy(&v, glb.data() + o, 4);
    return v;
  };
  const uint32_t json_len = u32(12);
  nlohmann::json j = nlohmann::json::parse(glb.substr(20, json_len));
  const size_t bin_at = 20 + json_len;
  j["buffers"][0]["uri"] = uri;
  return {j.dump(), glb.substr(bin_at + 8, u32(bin_at))};
}

std::string GltfNaming(const std::string& uri) {
  return nlohmann::json(
             {{"asset", {{"version", "2.0"}}}, {"buffers", {{{"uri", uri}, {"byteLength", 4}}}}})
      .dump();
}

// Item 3: a URI must be a plain file name beside the .gltf, not a folder,
// not done/ or failed/, not another input: else the .gltf alone is
// quarantined, its reason naming the URI, and nothing else is touched.
TEST_F(McwdSafety, GltfUrisCannotClaimFoldersOrOtherInputs) {
  fs::create_directories(in_ + "/done");
  WriteBytes(in_ + "/done/old.pc2", "an earlier source");
  WriteBytes(in_ + "/0done.gltf", GltfNaming("done/old.pc2"));
  WriteBytes(in_ + "/0whole-done.gltf", GltfNaming("done"));
  WriteBytes(in_ + "/0input.gltf", GltfNaming("a.pc2"));
  WriteBytes(in_ + "/0up.gltf", GltfNaming("%2e%2e%2Fsecret.bin"));
  fs::create_directories(in_ + "/sub");
  WriteBytes(in_ + "/sub/x.bin", "1234");
  WriteBytes(in_ + "/0sub.gltf", GltfNaming("sub"));
  DropFox(in_, "a");
  ASSERT_EQ(RunMcwd(Args({"--delete-source"}), log_, 40), 0) << Log();
  EXPECT_EQ(ReadBytes(in_ + "/done/old.pc2"), "an earlier source") << Joined(Names(in_ + "/done"));
  EXPECT_TRUE(fs::exists(out_ + "/a.mcw"))
      << "another input's part was claimed by a .gltf" << Log();
  EXPECT_TRUE(fs::exists(in_ + "/sub/x.bin")) << "a folder was claimed by a .gltf";
  const std::string failed = in_ + "/failed";
  for (const auto& [name, uri] :
       std::vector<std::pair<std::string, std::string>>{{"0done", "done/old.pc2"},
                                                        {"0whole-done", "done"},
                                                        {"0input", "a.pc2"},
                                                        {"0up", "../secret.bin"},
                                                        {"0sub", "sub"}}) {
    SCOPED_TRACE(name);
    EXPECT_TRUE(fs::exists(failed + "/" + name + ".gltf")) << Joined(Names(failed));
    const std::string why = ReadBytes(failed + "/" + name + ".reason.json");
    EXPECT_NE(why.find("'" + uri + "'"), std::string::npos) << why;
  }
  EXPECT_EQ(Names(failed).size(), 10u)
      << Joined(Names(failed)) << ": only the .gltf files and their reasons";
}

// Item 3: two .gltf sharing one buffer are both archived; the buffer stays
// until the last of them is, then goes (to done/, or deleted).
TEST_F(McwdSafety, GltfFilesSharingABufferAreAllArchived) {
  MCW_REQUIRE_DATA();
  for (bool del : {false, true}) {
    SCOPED_TRACE(del ? "--delete-source" : "done/");
    fs::remove_all(in_);
    fs::remove_all(out_);
    fs::create_directories(in_);
    fs::create_directories(out_);
    const auto [json, bin] = SplitGlb("shared.bin");
    WriteBytes(in_ + "/shared.bin", bin);
    WriteBytes(in_ + "/one.gltf", json);
    WriteBytes(in_ + "/two.gltf", json);
    ASSERT_EQ(RunMcwd(Args(del ? std::vector<std::string>{"--delete-source"}
                               : std::vector<std::string>{}),
                      log_, 60),
              0)
        << Log();
    EXPECT_TRUE(fs::exists(out_ + "/one.mcw") && fs::exists(out_ + "/two.mcw"))
        << Joined(Names(out_)) << Log();
    const std::vector<std::string> left =
        del ? std::vector<std::string>{".mcwd"} : std::vector<std::string>{".mcwd", "done"};
    EXPECT_EQ(Names(in_), left) << Joined(Names(in_));
    EXPECT_FALSE(fs::exists(in_ + "/failed"));
    if (!del) {
      EXPECT_TRUE(fs::exists(in_ + "/done/one.gltf") && fs::exists(in_ + "/done/two.gltf"));
      EXPECT_EQ(ReadBytes(in_ + "/done/shared.bin"), bin) << Joined(Names(in_ + "/done"));
    }
  }
}

// Item 4: every clip of a glTF is archived (NAME.CLIP.mcw, its report
// naming the clip), and the source is deleted only once all are.
TEST_F(McwdSafety, EveryClipOfAGltfIsArchived) {
  MCW_REQUIRE_DATA();
  fs::copy_file(DataPath("gltf/Soldier.glb"), in_ + "/soldier.glb");
  ASSERT_EQ(RunMcwd(Args({"--delete-source"}), log_, 300), 0) << Log();
  EXPECT_FALSE(fs::exists(in_ + "/failed")) << Log();
  const std::vector<std::string> clips = {"Idle", "Run", "TPose", "Walk"};
  std::vector<std::string> want;
  for (const std::string& c : clips) {
    want.push_back("soldier." + c + ".json");
    want.push_back("soldier." + c + ".mcw");
  }
  EXPECT_EQ(Names(out_), want) << Log();
  for (const std::string& c : clips) {
    SCOPED_TRACE(c);
    OpenOptions o;
    o.clip = c;
    auto src = OpenSequence(DataPath("gltf/Soldier.glb"), o);
    ASSERT_TRUE(src.ok());
    auto info = ReadInfo(out_ + "/soldier." + c + ".mcw");
    ASSERT_TRUE(info.ok());
    EXPECT_EQ(info->frames, (*src)->frame_count());
    EXPECT_EQ(info->vertices, (*src)->vertex_count());
    const auto report = nlohmann::json::parse(ReadBytes(out_ + "/soldier." + c + ".json"));
    EXPECT_EQ(report["clip"], c);
    EXPECT_EQ(report["frames"], (*src)->frame_count());
  }
  EXPECT_EQ(Names(in_), std::vector<std::string>{".mcwd"});
}

// Every deforming mesh of an Alembic archive is archived (NAME.MESH.mcw as
// mcw encode names it, its report naming the mesh) and the source is
// deleted only once all are; when one mesh is bad, neither archive is
// kept and the source is quarantined whole.
TEST_F(McwdSafety, EveryDeformingMeshOfAnAlembicArchiveIsArchived) {
  if (!fs::is_directory(DataDir() + "/abc")) GTEST_SKIP() << "no Alembic data: skipped";
  ASSERT_TRUE(test::WriteTwoMeshAbc(in_ + "/two.abc", test::SecondMesh::kDeforming));
  ASSERT_EQ(RunMcwd(Args({"--delete-source"}), log_, 300), 0) << Log();
  EXPECT_FALSE(fs::exists(in_ + "/failed")) << Log();
  EXPECT_EQ(Names(out_), (std::vector<std::string>{"two.sphere1_OUT.json", "two.sphere1_OUT.mcw",
                                                   "two.sphere2_OUT.json", "two.sphere2_OUT.mcw"}))
      << Log();
  for (const char* mesh : {"/sphere1/OUT", "/sphere2/OUT"}) {
    SCOPED_TRACE(mesh);
    const std::string stem = out_ + "/two." + AlembicMeshFileName(mesh, 0);
    auto info = ReadInfo(stem + ".mcw");
    ASSERT_TRUE(info.ok()) << info.status().ToString();
    EXPECT_EQ(info->frames, 60u);
    const auto report = nlohmann::json::parse(ReadBytes(stem + ".json"));
    EXPECT_EQ(report["clip"], mesh);
  }
  EXPECT_EQ(Names(in_), std::vector<std::string>{".mcwd"});

  ASSERT_TRUE(test::WriteTwoMeshAbc(in_ + "/bad.abc", test::SecondMesh::kBroken));
  ASSERT_EQ(RunMcwd(Args({"--delete-source"}), log_, 300), 0) << Log();
  EXPECT_TRUE(fs::exists(in_ + "/failed/bad.abc")) << Log();
  EXPECT_FALSE(fs::exists(out_ + "/bad.sphere1_OUT.mcw")) << Log();
  EXPECT_FALSE(fs::exists(out_ + "/bad.sphere2_OUT.mcw")) << Log();
  EXPECT_EQ(Names(out_).size(), 4u) << Log();
}

// A static mesh beside a deforming one: both archived (the static one as one
// frame, its positions bit for bit under --lossless), the source deleted
// once both are; a mesh without faces is not archived: the other is, and
// the source is kept in done/ even with --delete-source.
TEST_F(McwdSafety, StaticMeshesOfAnAlembicArchiveAreArchivedOnce) {
  if (!fs::is_directory(DataDir() + "/abc")) GTEST_SKIP() << "no Alembic data: skipped";
  ASSERT_TRUE(test::WriteTwoMeshAbc(in_ + "/scene.abc", test::SecondMesh::kStatic));
  const std::vector<float> first = test::AbcFirstFrame(in_ + "/scene.abc", "/sphere1/OUT");
  ASSERT_EQ(first.size(), 252u * 3);
  std::vector<std::string> lossless = Args({"--delete-source", "--lossless"});
  const auto kg = std::find(lossless.begin(), lossless.end(), "--kg");
  lossless.erase(kg, kg + 2);  // one target only
  ASSERT_EQ(RunMcwd(lossless, log_, 300), 0) << Log();
  EXPECT_FALSE(fs::exists(in_ + "/failed")) << Log();
  EXPECT_EQ(Names(out_),
            (std::vector<std::string>{"scene.sphere1_OUT.json", "scene.sphere1_OUT.mcw",
                                      "scene.sphere2_OUT.json", "scene.sphere2_OUT.mcw"}))
      << Log();
  auto still = OpenMcw(out_ + "/scene.sphere2_OUT.mcw");
  ASSERT_TRUE(still.ok()) << still.status().ToString();
  ASSERT_EQ((*still)->frame_count(), 1u);
  std::vector<float> got(first.size());
  ASSERT_TRUE((*still)->ReadFrames(0, 1, got.data()).ok());
  EXPECT_EQ(std::memcmp(got.data(), first.data(), first.size() * 4), 0);
  const auto report = nlohmann::json::parse(ReadBytes(out_ + "/scene.sphere2_OUT.json"));
  EXPECT_EQ(report["clip"], "/sphere2/OUT");
  EXPECT_EQ(report["frames"], 1);
  EXPECT_EQ(Names(in_), std::vector<std::string>{".mcwd"});

  ASSERT_TRUE(test::WriteTwoMeshAbc(in_ + "/holes.abc", test::SecondMesh::kNoFaces));
  ASSERT_EQ(RunMcwd(Args({"--delete-source"}), log_, 300), 0) << Log();
  EXPECT_TRUE(fs::exists(out_ + "/holes.mcw")) << Log();
  EXPECT_TRUE(fs::exists(in_ + "/done/holes.abc")) << Log();
  EXPECT_NE(Log().find("/sphere2/OUT (no faces)"), std::string::npos) << Log();
}

// Item 5: a long base name is archived when its names fit, and failed with
// a reason when they cannot (it was classed as transient: retried forever).
TEST_F(McwdSafety, LongNamesAreArchivedOrFailedNeverRetriedForever) {
  const std::string fits(240, 'a'), too_long(250, 'b');
  DropFox(in_, fits);
  DropFox(in_, too_long);
  ASSERT_EQ(RunMcwd(Args(), log_, 40), 0) << Log();
  EXPECT_TRUE(fs::exists(out_ + "/" + fits + ".mcw")) << Log();
  EXPECT_TRUE(fs::exists(out_ + "/" + fits + ".json")) << Log();
  EXPECT_TRUE(fs::exists(in_ + "/failed/" + too_long + ".pc2")) << Joined(Names(in_ + "/failed"));
  std::string reason;
  for (const std::string& n : Names(in_ + "/failed"))
    if (n.find(".reason.json") != std::string::npos) reason = ReadBytes(in_ + "/failed/" + n);
  EXPECT_NE(reason.find("too long"), std::string::npos) << reason;
  EXPECT_NE(reason.find(too_long + ".pc2"), std::string::npos) << reason;
  EXPECT_EQ(Lines(Log(), "retry-later"), 0u) << Log();
}

// Item 5: the temporaries of a dead instance are removed by a running one
// as soon as it sees the instance is dead, and a temporary of another host
// (its name says which) is never removed.
TEST_F(McwdSafety, DeadInstancesTemporariesAreRemovedOtherHostsAreKept) {
  const std::string dead_instance = DeadInstance();                             // HOST-PID
  const std::string dead = dead_instance.substr(dead_instance.rfind('-') + 1);  // PID
  const std::string other = out_ + "/.x.mcw.tmp-some-other-host-" + dead + "-0";
  WriteBytes(other, "being written on another host");
  const pid_t pid = StartMcwd(
      {"watch", in_, "--out", out_, "--stable-seconds", "0.2", "--rescan-seconds", "0.3"}, log_);
  ASSERT_TRUE(WaitUntil([&] { return Lines(Log(), " ready ") == 1; }, 10)) << Log();
  // An instance of this host dies: its working folder, its free lock, a
  // temporary it left in OUT.
  const std::string id = dead_instance + "-7";
  fs::create_directories(in_ + "/.mcwd/" + id);
  WriteBytes(in_ + "/.mcwd/" + id + ".lock", "");
  const std::string mine = out_ + "/.y.mcw.tmp-" + dead_instance + "-0";
  WriteBytes(mine, "left by a killed instance");
  const bool removed = WaitUntil([&] { return !fs::exists(mine); }, 10);
  kill(pid, SIGTERM);
  waitpid(pid, nullptr, 0);
  EXPECT_TRUE(removed) << Log();
  EXPECT_TRUE(fs::exists(other)) << "another host's temporary was removed";
  EXPECT_FALSE(fs::exists(in_ + "/.mcwd/" + id)) << Log();
}

// Item 5: plain-text logs escape control characters in names (one event,
// one line); JSON logs stay valid UTF-8 whatever bytes a name has.
TEST_F(McwdSafety, LogsEscapeNames) {
  const std::string nl = "evil\nname", bad = "bad\xff\xfe";
  for (const std::string& n : {nl, bad}) {
    WriteBytes(in_ + "/" + n + ".pc2", "not a cache");
    fs::copy_file(SamplePath("fox.obj"), in_ + "/" + n + ".obj");
  }
  ASSERT_EQ(RunMcwd(Args(), log_, 40), 0) << Log();
  const std::string text = Log();
  EXPECT_NE(text.find("evil\\x0aname"), std::string::npos) << text;
  size_t lines = 0;
  for (size_t at = 0; at < text.size(); at = text.find('\n', at) + 1) {
    ++lines;
    EXPECT_TRUE(std::isdigit(uint8_t(text[at])))
        << "a line that is not an event: " << text.substr(at, 40);
    if (text.find('\n', at) == std::string::npos) break;
  }
  EXPECT_GT(lines, 2u);
  // JSON, on fresh copies of the same names.
  fs::remove_all(in_);
  fs::create_directories(in_);
  for (const std::string& n : {nl, bad}) {
    WriteBytes(in_ + "/" + n + ".pc2", "not a cache");
    fs::copy_file(SamplePath("fox.obj"), in_ + "/" + n + ".obj");
  }
  const std::string jlog = dir_ / "json.log";
  ASSERT_EQ(RunMcwd(Args({"--log-json"}), jlog, 40), 0) << ReadBytes(jlog);
  const std::string js = ReadBytes(jlog);
  size_t events = 0, failed = 0;
  for (size_t at = 0, end; at < js.size(); at = end + 1) {
    end = js.find('\n', at);
    if (end == std::string::npos) end = js.size();
    const auto j = nlohmann::json::parse(js.substr(at, end - at), nullptr, false);
    EXPECT_FALSE(j.is_discarded()) << js.substr(at, end - at);
    ++events;
    if (!j.is_discarded() && j.value("event", "") == "failed") ++failed;
  }
  EXPECT_GT(events, 2u);
  EXPECT_EQ(failed, 2u) << js;
}

// Item 5: the report written when recovery finds a dead instance's
// finished archive gives the archive's true KG and max error (were 0, 0).
TEST_F(McwdSafety, RecoveredReportHasTrueErrors) {
  const std::string work = DeadWhileEncoding(DeadInstance() + "-3", "r");
  EncodeOptions o;
  o.target = TargetKind::kKg;
  o.target_value = 1;
  o.threads = 1;
  ASSERT_TRUE(EncodeAsMcwd(work, "r", o, out_ + "/r.mcw"));
  ASSERT_EQ(RunMcwd(Args(), log_, 40), 0) << Log();
  ASSERT_TRUE(fs::exists(out_ + "/r.json")) << Log();
  const auto report = nlohmann::json::parse(ReadBytes(out_ + "/r.json"));
  auto orig = OpenSequence(in_ + "/done/r.pc2");
  auto dec = OpenMcw(out_ + "/r.mcw");
  ASSERT_TRUE(orig.ok() && dec.ok());
  auto m = Evaluate(**orig, **dec);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(report["recovered"], true) << Log();
  EXPECT_TRUE(report["encode_seconds"].is_null()) << "another instance's time is not known";
  EXPECT_GT(m->kg_percent, 0);
  EXPECT_NEAR(report["kg_percent"].get<double>(), m->kg_percent, 1e-9);
  EXPECT_NEAR(report["max_error"].get<double>(), m->max_error, 1e-9);
  EXPECT_EQ(Names(out_), (std::vector<std::string>{"r.json", "r.mcw"}))
      << "the reservation is released";
}

// Item 6: a dead instance's folder with only some parts of an input (a kill
// between the renames of its claim, or of its move to done/) is finished or
// undone from its journal: nothing stays in IN/.mcwd, nothing is lost or
// made twice. (tests/service/kill_trials.sh kills at every such rename.)
TEST_F(McwdSafety, HalfDoneClaimAndArchiveOfADeadInstanceAreCompleted) {
  const std::string dead = DeadInstance();
  // Killed between the two renames of its claim: x.pc2 taken, x.obj in IN.
  const std::string a = in_ + "/.mcwd/" + dead + "-1";
  fs::create_directories(a);
  WriteBytes(a + ".lock", "");
  DropFox(in_, "x");
  fs::rename(in_ + "/x.pc2", a + "/x.pc2");
  WriteBytes(a + "/.journal", R"({"phase":"claim","primary":"x.pc2","parts":["x.pc2","x.obj"]})");
  // Killed between the two renames of its move to done/: y archived,
  // y.pc2 in done/, y.obj still in its folder.
  const std::string b = in_ + "/.mcwd/" + dead + "-2";
  fs::create_directories(b);
  WriteBytes(b + ".lock", "");
  DropFox(b, "y");
  {
    auto src = OpenSequence(b + "/y.pc2");
    ASSERT_TRUE(src.ok());
    EncodeOptions o;
    o.target_value = 1;
    o.threads = 1;
    ASSERT_TRUE(EncodeToFile(**src, out_ + "/y.mcw", o).ok());
    WriteBytes(out_ + "/y.json", "{}");
  }
  fs::create_directories(in_ + "/done");
  fs::rename(b + "/y.pc2", in_ + "/done/y.pc2");
  WriteBytes(
      b + "/.journal",
      R"({"phase":"archive","primary":"y.pc2","parts":["y.pc2","y.obj"],"targets":[{"stem":"y","clip":""}],"dest":"","del":false})");
  ASSERT_EQ(RunMcwd(Args(), log_, 40), 0) << Log();
  EXPECT_EQ(Names(in_ + "/.mcwd"), std::vector<std::string>{}) << Log();
  EXPECT_EQ(Names(out_), (std::vector<std::string>{"x.json", "x.mcw", "y.json", "y.mcw"}));
  EXPECT_EQ(Names(in_ + "/done"), (std::vector<std::string>{"x.obj", "x.pc2", "y.obj", "y.pc2"}));
  EXPECT_EQ(Names(in_), (std::vector<std::string>{".mcwd", "done"}));
}

// Issue #18: mcwd records the source identity and its settings in every
// archive, as mcw encode does, and recovery keeps a dead instance's archive
// only when both match: one made with other settings (a restart with
// another --kg) is made again, and the log says why.
TEST_F(McwdSafety, ArchivesRecordTheSourceAndRecoveryRedoesOtherSettings) {
  const std::string work = DeadWhileEncoding(DeadInstance() + "-4", "s");
  EncodeOptions other;
  other.target_value = 2;  // mcwd runs with --kg 1
  other.threads = 1;
  ASSERT_TRUE(EncodeAsMcwd(work, "s", other, out_ + "/s.mcw"));
  ASSERT_EQ(RunMcwd(Args({"--log-json"}), log_, 60), 0) << Log();
  EXPECT_NE(Log().find("\"event\":\"redo\""), std::string::npos) << Log();
  EXPECT_NE(Log().find("other settings"), std::string::npos) << Log();
  const auto report = nlohmann::json::parse(ReadBytes(out_ + "/s.json"));
  EXPECT_EQ(report["recovered"], false) << "made again, not kept";
  auto info = ReadInfo(out_ + "/s.mcw");
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info->target_value, 1);
  // The archive names the bytes it was made of: those now in done/.
  OpenOptions open;
  open.mesh_path = in_ + "/done/s.obj";
  auto now = IdentifySource(in_ + "/done/s.pc2", open);
  ASSERT_TRUE(now.ok());
  std::map<std::string, std::string> meta(info->metadata.begin(), info->metadata.end());
  EXPECT_EQ(meta["source.xxh3_128"], now->xxh3_128);
  EXPECT_EQ(meta["source.bytes"], std::to_string(now->bytes));
  EXPECT_EQ(meta["source.name"], "s");
  EXPECT_EQ(meta["source.kind"], "pc2");
  EXPECT_NE(meta["settings"].find("target=kg:1 "), std::string::npos) << meta["settings"];
  EXPECT_NE(meta["settings"].find("mesh=\"s.obj\""), std::string::npos)
      << "by name, not the working folder's path";
  EXPECT_TRUE(MatchesSource(*info, *now, meta["settings"]).ok());
}

}  // namespace
}  // namespace mcw
