// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// glTF at the command line: mcw info X.glb lists what a file holds without
// baking it; mcw encode X.glb --clip all archives every clip.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "pipeline/mcw.h"
#include "tests/cli/run_cli.h"

namespace mcw {
namespace {

using test::CliResult;
using test::RunCli;
using test::ShellQuote;
using test::TempDir;

TEST(CliGltf, InfoListsScenesMeshesSkinsAndClips) {
  MCW_REQUIRE_DATA();
  const std::string soldier = test::DataPath("gltf/Soldier.glb");
  CliResult r = RunCli("info --json " + ShellQuote(soldier));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out, nullptr, false);
  ASSERT_TRUE(j.is_object()) << r.out;
  EXPECT_EQ(j["schema"], "mcw.gltf/1");
  EXPECT_EQ(j["scene_list"].size(), 1u);
  ASSERT_EQ(j["mesh_list"].size(), 2u);
  EXPECT_EQ(j["mesh_list"][0]["name"], "vanguard_Mesh");
  EXPECT_EQ(j["mesh_list"][0]["vertices"].get<int>() + j["mesh_list"][1]["vertices"].get<int>(),
            7434);
  EXPECT_EQ(j["skin_list"].size(), 1u);
  ASSERT_EQ(j["clip_list"].size(), 4u);
  std::vector<std::string> names;
  for (const auto& c : j["clip_list"]) names.push_back(c["name"]);
  EXPECT_EQ(names, (std::vector<std::string>{"Idle", "Run", "TPose", "Walk"}));
  EXPECT_EQ(j["clip_list"][3]["frames"], 31);  // Walk at 30 fps, as the bake makes it
  // --fps changes the frame counts, and the text form names every clip.
  r = RunCli("info --fps 60 " + ShellQuote(soldier));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* name : {"'Idle'", "'Run'", "'TPose'", "'Walk'", "61 frames"})
    EXPECT_NE(r.out.find(name), std::string::npos) << name << "\n" << r.out;
}

TEST(CliGltf, EncodeClipAllArchivesEveryClipOfSoldier) {
  MCW_REQUIRE_DATA();
  TempDir dir;
  const std::string soldier = test::DataPath("gltf/Soldier.glb");
  CliResult r = RunCli("encode --clip all --kg 1 --json -q " + ShellQuote(soldier) + " -o " +
                       ShellQuote(dir / "s.mcw"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  CliResult info = RunCli("info --json " + ShellQuote(soldier));
  const nlohmann::json clips = nlohmann::json::parse(info.out)["clip_list"];
  // One JSON line per clip, in file order, naming the clip and its .mcw;
  // each archive records its clip and has the clip's frame count.
  std::vector<nlohmann::json> lines;
  size_t at = 0;
  while (at < r.out.size()) {
    const size_t nl = r.out.find('\n', at);
    lines.push_back(nlohmann::json::parse(r.out.substr(at, nl - at)));
    at = nl == std::string::npos ? r.out.size() : nl + 1;
  }
  ASSERT_EQ(lines.size(), 4u) << r.out;
  for (size_t i = 0; i < 4; ++i) {
    const std::string clip = clips[i]["name"];
    EXPECT_EQ(lines[i]["clip"], clip);
    const std::string path = dir / ("s." + clip + ".mcw");
    EXPECT_EQ(lines[i]["output"], path);
    EXPECT_EQ(lines[i]["frames"], clips[i]["frames"]);
    auto fi = ReadInfo(path);
    ASSERT_TRUE(fi.ok()) << fi.status().ToString();
    EXPECT_EQ(fi->frames, clips[i]["frames"].get<uint32_t>()) << clip;
    std::string recorded;
    for (const auto& [k, v] : fi->metadata)
      if (k == "source.clip") recorded = v;
    EXPECT_EQ(recorded, clip);
  }
  EXPECT_FALSE(PathExists(dir / "s.mcw"));
  // A second run does not clobber the archives without --force.
  r = RunCli("encode --clip all --kg 1 -q " + ShellQuote(soldier) + " -o " +
             ShellQuote(dir / "s.mcw"));
  EXPECT_NE(r.exit_code, 0);
  // --clip all needs a glTF.
  r = RunCli("encode --clip all " + ShellQuote(test::SamplePath("fox.pc2")) + " -o " +
             ShellQuote(dir / "f.mcw"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
}

}  // namespace
}  // namespace mcw
