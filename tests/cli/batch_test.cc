// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// mcw batch: shards, idempotence, bad inputs, and stopping by SIGTERM.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <map>
#include <set>

#include "io/alembic.h"
#include "pipeline/mcw.h"
#include "tests/abc_util.h"
#include "tests/cli/run_cli.h"

namespace mcw {
namespace {

using test::CliResult;
using test::RunCli;
using test::ShellQuote;
using test::TempDir;

namespace fs = std::filesystem;

// `count` inputs named in00.pc2 .. (copies of the bundled sample with its mesh).
std::vector<std::string> MakeInputs(const TempDir& dir, int count) {
  fs::create_directories(dir / "in");
  fs::create_directories(dir / "out");
  std::vector<std::string> paths;
  for (int i = 0; i < count; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "in/in%02d", i);
    fs::copy_file(test::SamplePath("fox.pc2"), dir / (std::string(name) + ".pc2"));
    fs::copy_file(test::SamplePath("fox.obj"), dir / (std::string(name) + ".obj"));
    paths.push_back(dir / (std::string(name) + ".pc2"));
  }
  std::string list;
  for (auto& p : paths) list += p + "\n";
  test::WriteBytes(dir / "list.txt", list);
  return paths;
}

std::vector<std::string> Lines(const std::string& s) {
  std::vector<std::string> out;
  size_t a = 0;
  while (a < s.size()) {
    size_t b = s.find('\n', a);
    if (b == std::string::npos) b = s.size();
    if (b > a) out.push_back(s.substr(a, b - a));
    a = b + 1;
  }
  return out;
}

std::string Field(const std::string& json, const std::string& key) {
  const std::string k = "\"" + key + "\":\"";
  const size_t at = json.find(k);
  if (at == std::string::npos) return "";
  return json.substr(at + k.size(), json.find('"', at + k.size()) - at - k.size());
}

bool Verifies(const std::string& path) { return ReadInfo(path).ok(); }

TEST(Batch, ParallelShardsDoEveryInputExactlyOnce) {
  TempDir dir;
  auto inputs = MakeInputs(dir, 7);
  std::string script = "cd " + ShellQuote(dir.path()) + "; ";
  for (int s = 0; s < 3; ++s) {
    script += ShellQuote(MCW_BINARY) +
              " batch -q --files-from list.txt --out out --threads 1 --shard " + std::to_string(s) +
              "/3 --report r" + std::to_string(s) + ".jsonl & ";
  }
  script += "wait";
  ASSERT_EQ(std::system(("sh -c " + ShellQuote(script)).c_str()), 0);
  std::map<std::string, int> seen;
  for (int s = 0; s < 3; ++s) {
    for (const std::string& line :
         Lines(test::ReadBytes(dir / ("r" + std::to_string(s) + ".jsonl")))) {
      EXPECT_EQ(Field(line, "status"), "done") << line;
      ++seen[Field(line, "input")];
    }
  }
  ASSERT_EQ(seen.size(), inputs.size());
  for (auto& [input, times] : seen) EXPECT_EQ(times, 1) << input;
  for (int i = 0; i < 7; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "out/in%02d.mcw", i);
    EXPECT_TRUE(Verifies(dir / name)) << name;
  }
  // Nothing but the outputs in the folder (no temporaries).
  EXPECT_EQ(std::distance(fs::directory_iterator(dir / "out"), fs::directory_iterator{}), 7);
}

TEST(Batch, ShardFromTheSchedulersEnvironment) {
  TempDir dir;
  MakeInputs(dir, 5);
  const std::string base = "cd " + ShellQuote(dir.path()) + " && ";
  // Slurm array 10..12: task 11 is shard 1 of 3; the sorted list gives it in01 and in04.
  std::string cmd = base +
                    "SLURM_ARRAY_TASK_ID=11 SLURM_ARRAY_TASK_MIN=10 SLURM_ARRAY_TASK_COUNT=3 " +
                    ShellQuote(MCW_BINARY) + " batch -q --files-from list.txt --out out";
  ASSERT_EQ(std::system(("sh -c " + ShellQuote(cmd)).c_str()), 0);
  std::set<std::string> made;
  for (auto& e : fs::directory_iterator(dir / "out")) made.insert(e.path().filename().string());
  EXPECT_EQ(made, (std::set<std::string>{"in01.mcw", "in04.mcw"}));
  // Kubernetes Indexed Job: JOB_COMPLETION_INDEX with the count given.
  cmd = base + "JOB_COMPLETION_INDEX=0 " + ShellQuote(MCW_BINARY) +
        " batch -q --shard-count 3 --files-from list.txt --out out";
  ASSERT_EQ(std::system(("sh -c " + ShellQuote(cmd)).c_str()), 0);
  EXPECT_TRUE(fs::exists(dir / "out/in00.mcw"));
  EXPECT_TRUE(fs::exists(dir / "out/in03.mcw"));
  // Without the count the index alone is refused.
  cmd = base + "JOB_COMPLETION_INDEX=0 " + ShellQuote(MCW_BINARY) +
        " batch -q --files-from list.txt --out out 2>/dev/null";
  EXPECT_EQ(WEXITSTATUS(std::system(("sh -c " + ShellQuote(cmd)).c_str())), 2);
}

TEST(Batch, IdempotentAndBadInputsReported) {
  TempDir dir;
  auto inputs = MakeInputs(dir, 3);
  test::WriteBytes(dir / "in/broken.pc2",
                   test::ReadBytes(test::SamplePath("fox.pc2")).substr(0, 500));
  fs::copy_file(test::SamplePath("fox.obj"), dir / "in/broken.obj");
  const std::string args = ShellQuote(dir / "in") + "/*.pc2 --out " + ShellQuote(dir / "out") +
                           " --report " + ShellQuote(dir / "r.jsonl") + " -q";
  CliResult r = RunCli("batch " + args);
  EXPECT_EQ(r.exit_code, 65) << r.err;
  EXPECT_NE(r.err.find("broken.pc2"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "out/broken.mcw"));
  const auto first = Lines(test::ReadBytes(dir / "r.jsonl"));
  ASSERT_EQ(first.size(), 4u);
  // Again: the three good ones verify and are skipped; the bad one is still bad.
  r = RunCli("batch " + args);
  EXPECT_EQ(r.exit_code, 65);
  const auto all = Lines(test::ReadBytes(dir / "r.jsonl"));
  ASSERT_EQ(all.size(), 8u);
  int skipped = 0;
  for (size_t i = 4; i < all.size(); ++i) skipped += Field(all[i], "status") == "skipped";
  EXPECT_EQ(skipped, 3);
}

TEST(Batch, SigtermStopsCleanlyAndARerunFinishes) {
  TempDir dir;
  auto inputs = MakeInputs(dir, 24);
  const std::string script =
      "cd " + ShellQuote(dir.path()) + "; " + ShellQuote(MCW_BINARY) +
      " batch -q --files-from list.txt --out out --threads 1 --report r.jsonl & pid=$!; "
      "sleep 0.7; kill -TERM $pid; wait $pid; echo $? > rc";
  std::system(("sh -c " + ShellQuote(script)).c_str());
  const int rc = std::atoi(test::ReadBytes(dir / "rc").c_str());
  size_t made = 0;
  for (auto& e : fs::directory_iterator(dir / "out")) {
    const std::string name = e.path().filename().string();
    EXPECT_NE(name[0], '.') << "temporary left behind: " << name;
    EXPECT_TRUE(Verifies(e.path().string())) << name;
    ++made;
  }
  if (made < inputs.size()) {
    EXPECT_EQ(rc, 75) << "stopped early must say: retry";
    EXPECT_NE(test::ReadBytes(dir / "r.jsonl").find("cancelled"), std::string::npos);
  }
  CliResult r = RunCli("batch -q --files-from " + ShellQuote(dir / "list.txt") + " --out " +
                       ShellQuote(dir / "out"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(size_t(std::distance(fs::directory_iterator(dir / "out"), fs::directory_iterator{})),
            inputs.size());
}

// The rerun matrix: an output is skipped only when it verifies and records
// this input's bytes and these settings; other settings, a changed input, a
// corrupt, truncated or foreign output are redone (atomically), never failed
// and never kept.
TEST(Batch, RerunSkipsOnlyTheSameInputWithTheSameSettings) {
  TempDir dir;
  auto inputs = MakeInputs(dir, 2);
  const std::string out0 = dir / "out/in00.mcw", out1 = dir / "out/in01.mcw";
  auto run = [&](const std::string& extra) {
    const std::string report = dir / "r.jsonl";
    fs::remove(report);
    CliResult r =
        RunCli("batch -q --threads 1 --files-from " + ShellQuote(dir / "list.txt") + " --out " +
               ShellQuote(dir / "out") + " --report " + ShellQuote(report) + " " + extra);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    std::map<std::string, std::string> status;
    for (const std::string& line : Lines(test::ReadBytes(report)))
      status[Field(line, "input")] = Field(line, "status");
    return status;
  };
  auto st = run("--kg 1");
  EXPECT_EQ(st[inputs[0]], "done");
  // The file records where it came from and how it was made.
  auto info = ReadInfo(out0);
  ASSERT_TRUE(info.ok());
  std::map<std::string, std::string> meta(info->metadata.begin(), info->metadata.end());
  EXPECT_EQ(meta["source.name"], "in00");
  EXPECT_EQ(meta["source.kind"], "pc2");
  EXPECT_EQ(meta["source.xxh3_128"].size(), 32u);
  EXPECT_NE(meta["settings"].find("target=kg:1 "), std::string::npos) << meta["settings"];
  // Same input, same settings: skipped, the file untouched.
  const std::string bytes0 = test::ReadBytes(out0);
  st = run("--kg 1");
  EXPECT_EQ(st[inputs[0]], "skipped");
  EXPECT_EQ(st[inputs[1]], "skipped");
  EXPECT_EQ(test::ReadBytes(out0), bytes0);
  // Other settings: redone, and the file says so.
  st = run("--lossless");
  EXPECT_EQ(st[inputs[0]], "redone");
  EXPECT_EQ(st[inputs[1]], "redone");
  info = ReadInfo(out0);
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info->target, TargetKind::kLossless);
  // A changed input (a re-bake: one byte of the cache differs): only it is redone.
  std::string cache = test::ReadBytes(inputs[0]);
  cache[cache.size() - 3] ^= 0x01;
  test::WriteBytes(inputs[0], cache);
  st = run("--lossless");
  EXPECT_EQ(st[inputs[0]], "redone");
  EXPECT_EQ(st[inputs[1]], "skipped");
  auto dec = OpenMcw(out0);
  auto src = OpenSequence(inputs[0]);
  ASSERT_TRUE(dec.ok() && src.ok());
  auto m = Evaluate(**src, **dec);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->max_error, 0.0) << "the archive is of the new bytes";
  // A corrupt output (a flipped byte) and a truncated one: redone.
  std::string corrupt = test::ReadBytes(out0);
  corrupt[corrupt.size() / 2] ^= 0x40;
  test::WriteBytes(out0, corrupt);
  test::WriteBytes(out1, test::ReadBytes(out1).substr(0, 1000));
  st = run("--lossless");
  EXPECT_EQ(st[inputs[0]], "redone");
  EXPECT_EQ(st[inputs[1]], "redone");
  EXPECT_TRUE(Verifies(out0));
  EXPECT_TRUE(Verifies(out1));
  // No temporaries left.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir / "out"), fs::directory_iterator{}), 2);
}

// Two inputs of one base name in different folders would write one output,
// maybe from different shards: every shard refuses the list up front.
TEST(Batch, SameNameInTwoFoldersFailsEveryShardUpFront) {
  TempDir dir;
  MakeInputs(dir, 2);
  fs::create_directories(dir / "other");
  fs::copy_file(test::SamplePath("fox.pc2"), dir / "other/in00.pc2");
  fs::copy_file(test::SamplePath("fox.obj"), dir / "other/in00.obj");
  test::WriteBytes(dir / "list.txt",
                   test::ReadBytes(dir / "list.txt") + (dir / "other/in00.pc2") + "\n");
  for (int s = 0; s < 3; ++s) {
    CliResult r = RunCli("batch -q --files-from " + ShellQuote(dir / "list.txt") + " --out " +
                         ShellQuote(dir / "out") + " --shard " + std::to_string(s) + "/3");
    EXPECT_EQ(r.exit_code, 65) << "shard " << s << ": " << r.err;
    EXPECT_NE(r.err.find("would both write"), std::string::npos) << r.err;
  }
  EXPECT_EQ(std::distance(fs::directory_iterator(dir / "out"), fs::directory_iterator{}), 0);
}

// DIR/NAME.abc written by WriteTwoMeshAbc and DIR/out made; the batch
// arguments that encode it into out/ with TARGET, reporting to DIR/r.jsonl
// ("" when the archive cannot be written).
std::string TwoMeshBatch(const TempDir& dir, const std::string& name, test::SecondMesh second,
                         const std::string& target) {
  fs::create_directories(dir / "out");
  const std::string in = dir / (name + ".abc");
  if (!test::WriteTwoMeshAbc(in, second)) return "";
  return ShellQuote(in) + " --out " + ShellQuote(dir / "out") + " " + target + " --report " +
         ShellQuote(dir / "r.jsonl") + " -q";
}

// `mcw batch ARGS` run a second time over two outputs made by a first run
// that reported to REPORT: both are skipped.
void ExpectRerunSkipsBoth(const std::string& args, const std::string& report) {
  CliResult r = RunCli("batch " + args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = Lines(test::ReadBytes(report));
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(Field(lines[2], "status"), "skipped");
  EXPECT_EQ(Field(lines[3], "status"), "skipped");
}

// An Alembic archive with two deforming meshes: one output each, named as
// mcw encode names them, each recording its mesh; a rerun skips both.
TEST(Batch, EveryDeformingMeshOfAnAlembicArchive) {
  if (!fs::is_directory(test::DataDir() + "/abc")) GTEST_SKIP() << "no Alembic data: skipped";
  TempDir dir;
  const std::string args = TwoMeshBatch(dir, "two", test::SecondMesh::kDeforming, "--kg 1");
  ASSERT_FALSE(args.empty());
  CliResult r = RunCli("batch " + args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* mesh : {"sphere1", "sphere2"}) {
    SCOPED_TRACE(mesh);
    const std::string out = dir / ("out/two." + std::string(mesh) + "_OUT.mcw");
    auto info = ReadInfo(out);
    ASSERT_TRUE(info.ok()) << info.status().ToString();
    EXPECT_EQ(info->frames, 60u);
    std::string clip;
    for (const auto& [k, v] : info->metadata)
      if (k == "source.clip") clip = v;
    EXPECT_EQ(clip, "/" + std::string(mesh) + "/OUT");
  }
  EXPECT_FALSE(fs::exists(dir / "out/two.mcw"));
  ExpectRerunSkipsBoth(args, dir / "r.jsonl");
  // One bad mesh: that output alone is bad, the other is made.
  ASSERT_TRUE(test::WriteTwoMeshAbc(dir / "bad.abc", test::SecondMesh::kBroken));
  r = RunCli("batch " + ShellQuote(dir / "bad.abc") + " --out " + ShellQuote(dir / "out") +
             " --kg 1 -q");
  EXPECT_EQ(r.exit_code, 65) << r.err;
  EXPECT_TRUE(Verifies(dir / "out/bad.sphere1_OUT.mcw"));
  EXPECT_FALSE(fs::exists(dir / "out/bad.sphere2_OUT.mcw"));
}

// A static mesh beside a deforming one: batch archives both, the static one
// as one frame that decodes (--lossless) to its positions bit for bit; a
// rerun skips both; --deforming-only archives the deforming one alone.
TEST(Batch, StaticMeshOfAnAlembicArchiveIsKeptOnce) {
  if (!fs::is_directory(test::DataDir() + "/abc")) GTEST_SKIP() << "no Alembic data: skipped";
  TempDir dir;
  const std::string args = TwoMeshBatch(dir, "scene", test::SecondMesh::kStatic, "--lossless");
  ASSERT_FALSE(args.empty());
  fs::create_directories(dir / "only");
  CliResult r = RunCli("batch " + args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto moving = ReadInfo(dir / "out/scene.sphere1_OUT.mcw");
  ASSERT_TRUE(moving.ok()) << moving.status().ToString();
  EXPECT_EQ(moving->frames, 60u);
  auto still = OpenMcw(dir / "out/scene.sphere2_OUT.mcw");
  ASSERT_TRUE(still.ok()) << still.status().ToString();
  ASSERT_EQ((*still)->frame_count(), 1u);
  const std::vector<float> first = test::AbcFirstFrame(dir / "scene.abc", "/sphere1/OUT");
  ASSERT_EQ(first.size(), size_t((*still)->vertex_count()) * 3);
  std::vector<float> got(first.size());
  ASSERT_TRUE((*still)->ReadFrames(0, 1, got.data()).ok());
  EXPECT_EQ(std::memcmp(got.data(), first.data(), first.size() * 4), 0);
  EXPECT_FALSE(fs::exists(dir / "out/scene.mcw"));
  ExpectRerunSkipsBoth(args, dir / "r.jsonl");
  r = RunCli("batch " + ShellQuote(dir / "scene.abc") + " --out " + ShellQuote(dir / "only") +
             " --kg 1 --deforming-only -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto only = ReadInfo(dir / "only/scene.mcw");
  ASSERT_TRUE(only.ok()) << only.status().ToString();
  EXPECT_EQ(only->frames, 60u);
  EXPECT_FALSE(fs::exists(dir / "only/scene.sphere2_OUT.mcw"));
}

}  // namespace
}  // namespace mcw
