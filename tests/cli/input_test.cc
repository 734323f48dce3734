// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Cheap inputs that must not cost a lot, and headers that must not pass:
// synthetic PC2 and glTF files made here, read through mcw.
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "io/alembic.h"
#include "io/json_text.h"
#include "pipeline/mcw.h"
#include "tests/abc_util.h"
#include "tests/cli/run_cli.h"

namespace mcw {
namespace {

namespace fs = std::filesystem;
using test::CliResult;
using test::Measured;
using test::RunCli;
using test::RunMeasured;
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
      CliResult r =
          RunCli(cmd + " " + ShellQuote(dir / "t.pc2") + " -o " + ShellQuote(out) + " -q");
      EXPECT_EQ(r.exit_code, 65) << cmd << ": " << r.err;
      EXPECT_NE(r.err.find(dir / "t.pc2"), std::string::npos) << r.err;
      EXPECT_NE(r.err.find(c.what), std::string::npos) << r.err;
      EXPECT_FALSE(fs::exists(out));
    }
  }
  test::WriteBytes(dir / "t.pc2", Pc2(-5, 0.5));
  CliResult r =
      RunCli("convert " + ShellQuote(dir / "t.pc2") + " -o " + ShellQuote(dir / "ok.pc2") + " -q");
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

// A glTF of `triangles` separate triangles on node `mesh_node` of a chain of
// `chain` nested nodes, moved by one translation channel whose last key is
// at `last_key` seconds (no animation when 0). The buffer is `bin` (its
// bytes are returned for a .glb's BIN chunk or a .bin file); `extra`
// adds members (images, more buffers) to the JSON object.
struct GltfParts {
  std::string json, bin;
};
GltfParts MakeGltf(uint32_t triangles, double last_key, uint32_t chain,
                   const std::string& buffer_uri, const std::string& extra_buffers = "",
                   const std::string& extra_views = "", const std::string& extra = "") {
  GltfParts g;
  const uint32_t V = 3 * triangles;
  for (uint32_t t = 0; t < triangles; ++t) {
    const float x = float(t);
    for (float p : {x, 0.f, 0.f, x + 1, 0.f, 0.f, x, 1.f, 0.f}) g.bin += LeF(p);
  }
  const size_t pos_bytes = g.bin.size();
  g.bin += LeF(0) + LeF(float(last_key));
  for (float p : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f}) g.bin += LeF(p);
  const std::string n = std::to_string(V);
  std::string nodes;
  for (uint32_t i = 0; i + 1 < chain; ++i)
    nodes += "{\"children\":[" + std::to_string(i + 1) + "]},";
  nodes += "{\"mesh\":0}";
  const std::string leaf = std::to_string(chain - 1);
  g.json = "{\"asset\":{\"version\":\"2.0\"},\"scene\":0,\"scenes\":[{\"nodes\":[0]}],\"nodes\":[" +
           nodes +
           "],\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0}}]}],"
           "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":" +
           n +
           ",\"type\":\"VEC3\"},"
           "{\"bufferView\":1,\"componentType\":5126,\"count\":2,\"type\":\"SCALAR\"},"
           "{\"bufferView\":2,\"componentType\":5126,\"count\":2,\"type\":\"VEC3\"}],"
           "\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":" +
           std::to_string(pos_bytes) +
           "},"
           "{\"buffer\":0,\"byteOffset\":" +
           std::to_string(pos_bytes) +
           ",\"byteLength\":8},"
           "{\"buffer\":0,\"byteOffset\":" +
           std::to_string(pos_bytes + 8) + ",\"byteLength\":24}" + extra_views +
           "],"
           "\"buffers\":[{" +
           (buffer_uri.empty() ? "" : "\"uri\":\"" + buffer_uri + "\",") +
           "\"byteLength\":" + std::to_string(g.bin.size()) + "}" + extra_buffers + "]" +
           (last_key > 0 ? ",\"animations\":[{\"samplers\":[{\"input\":1,\"output\":2}],"
                           "\"channels\":[{\"sampler\":0,"
                           "\"target\":{\"node\":" +
                               leaf + ",\"path\":\"translation\"}}]}]"
                         : "") +
           extra + "}";
  return g;
}

std::string Glb(std::string json, std::string bin) {
  while (json.size() % 4) json += ' ';
  while (bin.size() % 4) bin += '\0';
  const std::string chunks = Le32(uint32_t(json.size())) + "JSON" + json +
                             Le32(uint32_t(bin.size())) + std::string("BIN\0", 4) + bin;
  return "glTF" + Le32(2) + Le32(uint32_t(12 + chunks.size())) + chunks;
}

void MakeSparse(const std::string& path, uint64_t bytes) {
  test::WriteBytes(path, "");
  fs::resize_file(path, bytes);
}

// Images are never read and an external buffer only when an accessor uses
// it: a 1 GiB texture and a 1 GiB buffer used by no accessor (only by an
// image) cost nothing; the buffer the mesh uses is still read.
TEST(CliInput, AGltfsImagesAndUnusedBuffersAreNotRead) {
  TempDir dir;
  MakeSparse(dir / "big.png", uint64_t(1) << 30);
  MakeSparse(dir / "big.bin", uint64_t(1) << 30);
  const std::string big_buffer = ",{\"uri\":\"big.bin\",\"byteLength\":1073741824}";
  const std::string big_view = ",{\"buffer\":1,\"byteOffset\":0,\"byteLength\":1073741824}";
  const std::string images =
      ",\"images\":[{\"uri\":\"big.png\"},{\"bufferView\":3,\"mimeType\":\"image/png\"}],"
      "\"textures\":[{\"source\":0},{\"source\":1}]";
  GltfParts g = MakeGltf(2, 1, 1, "mesh.bin", big_buffer, big_view, images);
  test::WriteBytes(dir / "mesh.bin", g.bin);
  test::WriteBytes(dir / "a.gltf", g.json);
  GltfParts b = MakeGltf(2, 1, 1, "", big_buffer, big_view, images);
  test::WriteBytes(dir / "a.glb", Glb(b.json, b.bin));
#if defined(__SANITIZE_ADDRESS__)
  const long bound_kb = 600 * 1024;
#else
  const long bound_kb = 300 * 1024;
#endif
  for (const char* input : {"a.gltf", "a.glb"}) {
    SCOPED_TRACE(input);
    const std::string out = dir / (std::string(input) + ".pc2");
    Measured m = RunMeasured({"convert", dir / input, "-o", out, "-q"}, dir / "err");
    EXPECT_EQ(m.exit_code, 0) << m.err;
    EXPECT_LT(m.max_rss_kb, bound_kb) << "peak RSS " << m.max_rss_kb << " KiB";
    // 31 frames (1 s at 30 fps) of 6 vertices, the last moved by 1 in x.
    const std::string pc2 = test::ReadBytes(out);
    ASSERT_EQ(pc2.size(), 32u + 31 * 6 * 12);
    float x = 0;
    std::memcpy(&x, pc2.data() + 32 + 30 * 72, 4);
    EXPECT_EQ(x, 1.f);
  }
}

// A clip whose last key is at 300,000 s (9 M frames at 30 fps) and one of
// 900,001 frames x 3000 vertices are refused at once, with the limit named.
TEST(CliInput, AGltfBakeBeyondTheLimitsIsRefusedAtOnce) {
  TempDir dir;
  GltfParts g = MakeGltf(1, 300000, 1, "");
  test::WriteBytes(dir / "long.glb", Glb(g.json, g.bin));
  Measured m =
      RunMeasured({"convert", dir / "long.glb", "-o", dir / "long.pc2", "-q"}, dir / "err");
  EXPECT_EQ(m.exit_code, 65) << m.err;
  EXPECT_NE(m.err.find("too long to bake: 9000001 frames at 30 fps (the limit is 1000000)"),
            std::string::npos)
      << m.err;
  EXPECT_LT(m.seconds, 20);
  g = MakeGltf(1000, 30000, 1, "");
  test::WriteBytes(dir / "wide.glb", Glb(g.json, g.bin));
  m = RunMeasured({"convert", dir / "wide.glb", "-o", dir / "wide.pc2", "-q"}, dir / "err");
  EXPECT_EQ(m.exit_code, 65) << m.err;
  EXPECT_NE(
      m.err.find("900001 frames x 3000 vertices at 30 fps (the limit is 2147483648 vertex-frames)"),
      std::string::npos)
      << m.err;
  EXPECT_LT(m.seconds, 20);
  EXPECT_FALSE(fs::exists(dir / "wide.pc2"));
}

// 200,000 nested nodes, the mesh on the innermost, animated: linear time.
TEST(CliInput, AGltfChainOfNestedNodesIsReadInLinearTime) {
  TempDir dir;
  GltfParts g = MakeGltf(1, 0.1, 200000, "");
  test::WriteBytes(dir / "chain.glb", Glb(g.json, g.bin));
  Measured m =
      RunMeasured({"convert", dir / "chain.glb", "-o", dir / "chain.pc2", "-q"}, dir / "err");
  EXPECT_EQ(m.exit_code, 0) << m.err;
  EXPECT_LT(m.seconds, 20) << "a chain of 200,000 nodes";
  EXPECT_EQ(test::ReadBytes(dir / "chain.pc2").size(), 32u + 4 * 3 * 12);
}

// Upper-case extensions, as Windows tools write them: Fox.PC2 is encoded
// with Fox.OBJ beside it (encode needs a mesh: without it, exit 65).
TEST(CliInput, UpperCaseExtensionsFindTheMeshBeside) {
  TempDir dir;
  std::filesystem::copy_file(test::SamplePath("fox.pc2"), dir / "Fox.PC2");
  std::filesystem::copy_file(test::SamplePath("fox.obj"), dir / "Fox.OBJ");
  CliResult r = RunCli("encode " + ShellQuote(dir / "Fox.PC2") + " -o " +
                       ShellQuote(dir / "Fox.mcw") + " --kg 1 -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  CliResult dec = RunCli("decode " + ShellQuote(dir / "Fox.mcw") + " -o " +
                         ShellQuote(dir / "back.pc2") + " -q");
  ASSERT_EQ(dec.exit_code, 0) << dec.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "back.obj"))
      << "the decode has the mesh to write beside";
}

std::string AbcDir() { return test::DataDir() + "/abc"; }

// Each of the reference library's 44 malformed Alembic files: exit 65 from
// info, convert and encode, a message naming the file, no output, no hang,
// and memory bounded by the file's size (a fixed base plus 16 times it).
// info may succeed only on an archive with nothing to encode (its damage is
// in a sample no mesh uses): info opens every mesh an encode would write.
TEST(CliInput, MalformedAlembicFilesExit65WithBoundedMemory) {
  if (!fs::is_directory(AbcDir())) GTEST_SKIP() << AbcDir() << " is missing: skipped";
  TempDir dir;
  Measured base = RunMeasured({"info", dir / "none.mcw"}, dir / "err");
  for (const auto& e : fs::directory_iterator(AbcDir() + "/malformed")) {
    const std::string in = e.path().string(), name = e.path().filename().string();
    SCOPED_TRACE(name);
    bool info_ok = false;
    const long limit_kb = base.max_rss_kb + 16 * long(fs::file_size(in) / 1024) + 16 * 1024;
    for (const std::vector<std::string>& args :
         {std::vector<std::string>{"info", in},
          std::vector<std::string>{"convert", in, "-o", dir / "o.pc2", "-q"},
          std::vector<std::string>{"encode", in, "-o", dir / "o.mcw", "-q"}}) {
      Measured m = RunMeasured(args, dir / "err");
      if (args[0] == "info" && m.exit_code == 0) {
        info_ok = true;  // a tree that parses, and no mesh to encode (checked below)
        continue;
      }
      if (args[0] == "encode" && info_ok) {
        EXPECT_NE(m.err.find("Alembic: no "), std::string::npos)
            << "info passed an archive whose encode fails: " << m.err;
      }
      EXPECT_EQ(m.exit_code, 65) << args[0] << ": " << m.err;
      EXPECT_NE(m.err.find(name), std::string::npos) << m.err;
      EXPECT_LT(m.seconds, 20) << args[0];
      EXPECT_LT(m.max_rss_kb, limit_kb) << args[0];
    }
    EXPECT_FALSE(fs::exists(dir / "o.pc2"));
    EXPECT_FALSE(fs::exists(dir / "o.mcw"));
  }
}

// An Alembic mesh encoded --lossless decodes to its (world-space) positions
// bit for bit, the ones convert reads; decode writes .abc too.
TEST(CliInput, AlembicLosslessEncodeDecodesBitForBit) {
  if (!fs::is_directory(AbcDir())) GTEST_SKIP() << AbcDir() << " is missing: skipped";
  TempDir dir;
  for (const char* name : {"animatedcube_maya", "deformingsubd_houdini", "cloth300_unity"}) {
    SCOPED_TRACE(name);
    const std::string in = AbcDir() + "/" + name + ".abc";
    CliResult r =
        RunCli("convert " + ShellQuote(in) + " -o " + ShellQuote(dir / "ref.pc2") + " -q --force");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    // --deforming-only: the one mesh convert reads (cloth300 has a static sphere too).
    r = RunCli("encode " + ShellQuote(in) + " -o " + ShellQuote(dir / "x.mcw") +
               " --lossless --deforming-only -q --force");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    r = RunCli("decode " + ShellQuote(dir / "x.mcw") + " -o " + ShellQuote(dir / "x.pc2") +
               " -q --force");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const std::string ref = test::ReadBytes(dir / "ref.pc2"), dec = test::ReadBytes(dir / "x.pc2");
    ASSERT_EQ(ref.size(), dec.size());
    EXPECT_EQ(ref.compare(32, std::string::npos, dec, 32, std::string::npos), 0);
    r = RunCli("decode " + ShellQuote(dir / "x.mcw") + " -o " + ShellQuote(dir / "x.abc") +
               " -q --force");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    r = RunCli("convert " + ShellQuote(dir / "x.abc") + " -o " + ShellQuote(dir / "y.pc2") +
               " -q --force");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const std::string again = test::ReadBytes(dir / "y.pc2");
    ASSERT_EQ(again.size(), ref.size());
    EXPECT_EQ(ref.compare(32, std::string::npos, again, 32, std::string::npos), 0);
  }
  // Two deforming meshes (the Houdini sphere twice): one .mcw each, named
  // after the object path; --object picks one; convert needs --object.
  ASSERT_TRUE(test::WriteTwoMeshAbc(dir / "two.abc", test::SecondMesh::kDeforming));
  CliResult two = RunCli("encode " + ShellQuote(dir / "two.abc") + " -o " +
                         ShellQuote(dir / "two.mcw") + " -q");
  EXPECT_EQ(two.exit_code, 0) << two.err;
  EXPECT_TRUE(fs::exists(dir / "two.sphere1_OUT.mcw"));
  EXPECT_TRUE(fs::exists(dir / "two.sphere2_OUT.mcw"));
  two = RunCli("convert " + ShellQuote(dir / "two.abc") + " -o " + ShellQuote(dir / "two.pc2") +
               " -q");
  EXPECT_EQ(two.exit_code, 2) << two.err;
  EXPECT_NE(two.err.find("--object"), std::string::npos) << two.err;
  two = RunCli("convert " + ShellQuote(dir / "two.abc") + " --object /sphere2/OUT -o " +
               ShellQuote(dir / "two.pc2") + " -q");
  EXPECT_EQ(two.exit_code, 0) << two.err;

  CliResult info = RunCli("info " + ShellQuote(AbcDir() + "/mvpcloth_maya.abc"));
  EXPECT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("/pPlane1/outputCloth1  PolyMesh, 110 samples, deforming"),
            std::string::npos)
      << info.out;
  EXPECT_NE(info.out.find("skipped: /nCloth1/nClothShape1 (AbcGeom_Points_v1)"), std::string::npos)
      << info.out;
}

// `mcw info IN.abc` succeeds and prints each of `lines`.
void ExpectInfoLines(const std::string& in, std::initializer_list<const char*> lines) {
  CliResult info = RunCli("info " + ShellQuote(in));
  ASSERT_EQ(info.exit_code, 0) << info.err;
  for (const char* line : lines)
    EXPECT_NE(info.out.find(line), std::string::npos) << line << "\n" << info.out;
}

// A static mesh beside a deforming one (issue #23: static meshes are kept
// once): info says which is static and what an encode writes; encode writes
// both, listing each, the static one as one frame at its sample's time that
// decodes (--lossless) to its positions bit for bit: the deforming sphere's
// first frame (the same sample under the same Xform). --deforming-only
// writes the deforming one alone, as before.
TEST(CliInput, AlembicStaticMeshIsKeptOnceAsOneFrame) {
  if (!fs::is_directory(AbcDir())) GTEST_SKIP() << AbcDir() << " is missing: skipped";
  TempDir dir;
  const std::string in = dir / "scene.abc";
  ASSERT_TRUE(test::WriteTwoMeshAbc(in, test::SecondMesh::kStatic));
  ExpectInfoLines(in,
                  {"/sphere1/OUT  PolyMesh, 60 samples, deforming, 252 points, 500 faces",
                   "/sphere2/OUT  PolyMesh, 1 samples, static (one frame), 252 points, 500 faces",
                   "OUT.sphere1_OUT.mcw  /sphere1/OUT, deforming, 60 frames",
                   "OUT.sphere2_OUT.mcw  /sphere2/OUT, static, 1 frame"});
  CliResult r = RunCli("encode " + ShellQuote(in) + " -o " + ShellQuote(dir / "scene.mcw") +
                       " --lossless --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"output\":" + JsonQuoted(dir / "scene.sphere1_OUT.mcw")),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("\"output\":" + JsonQuoted(dir / "scene.sphere2_OUT.mcw") +
                       ",\"clip\":\"/sphere2/OUT\",\"vertices\":252,\"frames\":1,"),
            std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(dir / "scene.mcw"));
  auto still = ReadInfo(dir / "scene.sphere2_OUT.mcw");
  ASSERT_TRUE(still.ok()) << still.status().ToString();
  EXPECT_EQ(still->frames, 1u);
  auto a = abc::Archive::Open(in);
  ASSERT_TRUE(a.ok());
  const abc::Property* p = a->top().children[1].children[0].properties.Find(".geom")->Find("P");
  EXPECT_EQ(still->source.time_start, a->SamplingOf(*p).TimeOf(0));  // its one sample's time
  r = RunCli("decode " + ShellQuote(dir / "scene.sphere2_OUT.mcw") + " -o " +
             ShellQuote(dir / "still.pc2") + " -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<float> first = test::AbcFirstFrame(in, "/sphere1/OUT");
  ASSERT_EQ(first.size(), 252u * 3);
  const std::string dec = test::ReadBytes(dir / "still.pc2");
  ASSERT_EQ(dec.size(), 32 + first.size() * 4);
  EXPECT_EQ(std::memcmp(dec.data() + 32, first.data(), first.size() * 4), 0);
  // --deforming-only: the old output, the deforming mesh alone.
  r = RunCli("encode " + ShellQuote(in) + " -o " + ShellQuote(dir / "only.mcw") +
             " --deforming-only --kg 1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("/sphere2/OUT: skipped, static (--deforming-only)"), std::string::npos)
      << r.err;
  auto only = ReadInfo(dir / "only.mcw");
  ASSERT_TRUE(only.ok()) << only.status().ToString();
  EXPECT_EQ(only->frames, 60u);
  EXPECT_FALSE(fs::exists(dir / "only.sphere2_OUT.mcw"));
}

// A mesh without faces is listed and skipped with a note (never a crash);
// the other is written alone, as the archive's only output.
TEST(CliInput, AlembicMeshWithoutFacesIsSkippedWithANote) {
  if (!fs::is_directory(AbcDir())) GTEST_SKIP() << AbcDir() << " is missing: skipped";
  TempDir dir;
  const std::string in = dir / "holes.abc";
  ASSERT_TRUE(test::WriteTwoMeshAbc(in, test::SecondMesh::kNoFaces));
  ExpectInfoLines(
      in, {"/sphere2/OUT  PolyMesh, 60 samples, deforming, 252 points, 0 faces",
           "  OUT.mcw  /sphere1/OUT, deforming, 60 frames", "skipped: /sphere2/OUT (no faces)"});
  CliResult r =
      RunCli("encode " + ShellQuote(in) + " -o " + ShellQuote(dir / "holes.mcw") + " --kg 1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("/sphere2/OUT: skipped, no faces"), std::string::npos) << r.err;
  auto written = ReadInfo(dir / "holes.mcw");
  ASSERT_TRUE(written.ok()) << written.status().ToString();
  EXPECT_EQ(written->frames, 60u);
  // Named with --object it is read as it was: points without faces.
  r = RunCli("encode " + ShellQuote(in) + " -o " + ShellQuote(dir / "points.mcw") +
             " --object /sphere2/OUT --kg 1 -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto points = ReadInfo(dir / "points.mcw");
  ASSERT_TRUE(points.ok()) << points.status().ToString();
  EXPECT_EQ(points->faces, 0u);
  EXPECT_EQ(points->vertices, 252u);
}

// P's time sampling in an archive written here: the first mesh's.
const abc::TimeSampling* PSampling(const abc::Archive& a) {
  if (a.top().children.empty()) return nullptr;
  const abc::Property* geom = a.top().children[0].properties.Find(".geom");
  const abc::Property* p = geom ? geom->Find("P") : nullptr;
  return p ? &a.SamplingOf(*p) : nullptr;
}

// An acyclic, a cyclic and a uniform (from 2.5 s) Alembic time sampling each
// survive encode, mcw info, decode -o .abc and a read: every frame at the
// same time, exactly (uniform stays uniform; cyclic comes back acyclic), and
// an MDD decode carries the times rounded to float32.
TEST(CliInput, AlembicFrameTimesSurviveEncodeAndDecode) {
  TempDir dir;
  const uint32_t F = 9;
  Sequence s = test::MakeWaveSequence(5, F);
  auto mem = MakeMemoryReader(s);
  ASSERT_TRUE(WriteSequence(*mem, dir / "wave.abc").ok());
  auto a = abc::Archive::Open(dir / "wave.abc");
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  auto tree = abc::CopyTree(*a);
  ASSERT_TRUE(tree.ok());
  struct Case {
    const char* name;
    abc::TimeSampling ts;
  };
  abc::TimeSampling acyclic{F, abc::kAcyclicTimePerCycle, {}};
  for (uint32_t f = 0; f < F; ++f) acyclic.times.push_back(0.1 + f * f / 3.0);
  const Case cases[] = {{"acyclic", acyclic},
                        {"cyclic", abc::TimeSampling{F, 1.0 / 7, {0.01, 1.0 / 70, 0.1}}},
                        {"uniform", abc::TimeSampling{F, 1.0 / 24, {2.5}}}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string base = dir / c.name;
    std::vector<abc::TimeSampling> samplings = a->time_samplings();
    samplings[1] = c.ts;
    ASSERT_TRUE(abc::WriteArchive(base + ".abc", false, a->metadata(), samplings, *tree).ok());
    CliResult r = RunCli("encode " + ShellQuote(base + ".abc") + " -o " +
                         ShellQuote(base + ".mcw") + " --lossless -q");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    r = RunCli("info " + ShellQuote(base + ".mcw"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const bool uniform = c.ts.uniform();
    EXPECT_NE(r.out.find(
                  uniform ? "source.time_sampling: uniform, every 0.041666666666666664 s from 2.5 s"
                          : "source.time_sampling: 9 frame times"),
              std::string::npos)
        << r.out;
    r = RunCli("decode " + ShellQuote(base + ".mcw") + " -o " + ShellQuote(base + ".back.abc") +
               " -q");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    auto b = abc::Archive::Open(base + ".back.abc");
    ASSERT_TRUE(b.ok()) << b.status().ToString();
    const abc::TimeSampling* back = PSampling(*b);
    ASSERT_NE(back, nullptr);
    EXPECT_EQ(back->uniform(), uniform);
    EXPECT_EQ(back->acyclic(), !uniform);
    if (uniform) {
      EXPECT_EQ(back->time_per_cycle, c.ts.time_per_cycle);
    }
    for (uint32_t f = 0; f < F; ++f) EXPECT_EQ(back->TimeOf(f), c.ts.TimeOf(f)) << "frame " << f;
    auto seq = OpenSequence(base + ".back.abc");
    ASSERT_TRUE(seq.ok()) << seq.status().ToString();
    if (!uniform) {
      ASSERT_EQ((*seq)->info().frame_times.size(), F);
      r = RunCli("decode " + ShellQuote(base + ".mcw") + " -o " + ShellQuote(base + ".mdd") +
                 " -q");
      ASSERT_EQ(r.exit_code, 0) << r.err;
      auto mdd = OpenSequence(base + ".mdd");
      ASSERT_TRUE(mdd.ok()) << mdd.status().ToString();
      ASSERT_EQ((*mdd)->info().mdd_times.size(), F);
      for (uint32_t f = 0; f < F; ++f)
        EXPECT_EQ((*mdd)->info().mdd_times[f], float(c.ts.TimeOf(f))) << "frame " << f;
    } else {
      EXPECT_EQ((*seq)->info().time_start, 2.5);
      EXPECT_EQ((*seq)->info().time_step, 1.0 / 24);
    }
  }
  // A frame range keeps the times of the frames it holds.
  CliResult r = RunCli("decode " + ShellQuote(dir / "acyclic.mcw") + " --frames 3:7 -o " +
                       ShellQuote(dir / "part.abc") + " -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto part = abc::Archive::Open(dir / "part.abc");
  ASSERT_TRUE(part.ok());
  const abc::TimeSampling* pt = PSampling(*part);
  ASSERT_NE(pt, nullptr);
  for (uint32_t f = 0; f < 4; ++f) EXPECT_EQ(pt->TimeOf(f), acyclic.TimeOf(f + 3)) << "frame " << f;
}

// The Alembic writer writes no Xforms: convert --local to .abc says that the
// parent transforms are dropped (the Maya cloth's parent is translated), and
// a world-space convert says nothing of it.
TEST(CliInput, AlembicLocalToAbcWarnsOfTheDroppedTransforms) {
  if (!fs::is_directory(AbcDir())) GTEST_SKIP() << AbcDir() << " is missing: skipped";
  TempDir dir;
  const std::string in =
      ShellQuote(AbcDir() + "/mvpcloth_maya.abc") + " --object /pPlane1/outputCloth1";
  CliResult r = RunCli("convert " + in + " --local -o " + ShellQuote(dir / "local.abc"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("without their parent transforms"), std::string::npos) << r.err;
  r = RunCli("convert " + in + " -o " + ShellQuote(dir / "world.abc"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("without their parent transforms"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace mcw
