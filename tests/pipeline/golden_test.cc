// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The format cannot drift: golden .mcw files made once are decoded forever
// to the same frames (tests/golden/checksums.txt), by every backend and
// thread count; and reference encodes of real sequences keep their bytes
// (pinned hashes below). A change that alters either is a format change: it
// needs a version bump and a note in docs/format.md, and the files and pins
// are regenerated on purpose, never silently:
//   MCW_WRITE_GOLDEN=1 build/pipeline_test --gtest_filter='Golden.*'   writes tests/golden/ first
//   MCW_WRITE_GOLDEN=NAME ...   writes only case NAME (a new file), its line (re)placed at the end
//   of checksums.txt MCW_PRINT_PINS=1  build/pipeline_test --gtest_filter='Pinned.*'    prints the
//   pin table
// The pins hash the codec's chunks (CoreBytes): not the metadata chunk (it
// names the encoder's version, which changes with every release without
// changing the codec) nor the index and footer offsets that move with it.
#include <gtest/gtest.h>

#include <bit>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>

#include "pipeline/format/container.h"
#include "pipeline/mcw.h"
#include "tests/test_util.h"

namespace mcw {
namespace {

namespace fs = std::filesystem;

uint64_t Fnv1a(const void* data, size_t n, uint64_t h = 0xcbf29ce484222325ull) {
  const uint8_t* p = static_cast<const uint8_t*>(data);
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 0x100000001b3ull;
  return h;
}

std::string Hex(uint64_t v) {
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(v));
  return b;
}

// The first `frames` frames of the bundled sample.
Sequence Fox(uint32_t frames) {
  auto in = OpenSequence(test::SamplePath("fox.pc2"));
  EXPECT_TRUE(in.ok());
  Sequence s = *ReadAll(**in);
  s.frame_count = frames;
  s.positions.resize(size_t(frames) * s.vertex_count * 3);
  return s;
}

// Two separate grids in one mesh (a multi-part mesh: no edge joins them).
Sequence TwoParts() {
  Sequence a = test::MakeWaveSequence(6, 19), b = test::MakeWaveSequence(5, 19);
  Sequence s = a;
  s.vertex_count = a.vertex_count + b.vertex_count;
  s.mesh.vertex_count = s.vertex_count;
  for (size_t f = 0; f < b.mesh.face_count(); ++f) {
    std::vector<uint32_t> face(b.mesh.face(f), b.mesh.face(f) + b.mesh.face_size(f));
    for (uint32_t& v : face) v += a.vertex_count;
    s.mesh.AddFace(face.data(), uint32_t(face.size()));
  }
  s.positions.clear();
  for (uint32_t f = 0; f < s.frame_count; ++f) {
    s.positions.insert(s.positions.end(), a.frame(f), a.frame(f) + 3 * a.vertex_count);
    for (uint32_t v = 0; v < b.vertex_count; ++v) {
      const float* p = b.frame(f) + 3 * v;
      s.positions.insert(s.positions.end(), {p[0] + 2.0f, p[1], p[2]});
    }
  }
  return s;
}

struct GoldenCase {
  const char* name;
  const char* covers;
  std::function<Sequence()> source;
  std::function<void(EncodeOptions*)> set;
  bool obj_frames = false;  // encode from an OBJ frame folder written from the source
  // Written by an earlier encoder that this one does not stand in for (format
  // 1.1's ATTR chunk, the encoder writes ATR2 since 1.2; an earlier --bpvf
  // search): WriteGolden keeps its file and line as they are, and the
  // encoder is not held to its bytes; it is decoded as every golden file.
  bool frozen = false;
};

std::vector<GoldenCase> Cases() {
  return {
      {"fox20-default", "defaults: lifting (4,2), KG 0.5, spatial predictor, auto compensation",
       [] { return Fox(20); }, [](EncodeOptions*) {}},
      {"fox20-lift20-kg1", "lifting (2,0), KG 1", [] { return Fox(20); },
       [](EncodeOptions* o) {
         o->scheme = Scheme::k20;
         o->target_value = 1.0;
       }},
      // Frozen since the --bpvf rate curves are measured around the
      // calibrated error level (the encoder's bytes for it changed, 2894 ->
      // 2892): fox20-lift22-bpvf4-calibrated is what it writes now.
      {"fox20-lift22-bpvf4", "lifting (2,2), bit rate target 4 bpvf", [] { return Fox(20); },
       [](EncodeOptions* o) {
         o->scheme = Scheme::k22;
         o->target = TargetKind::kBpvf;
         o->target_value = 4;
       },
       false, true},
      {"fox20-lift22-bpvf4-calibrated",
       "lifting (2,2), 4 bpvf, rate curves around the calibrated error level",
       [] { return Fox(20); },
       [](EncodeOptions* o) {
         o->scheme = Scheme::k22;
         o->target = TargetKind::kBpvf;
         o->target_value = 4;
       }},
      {"fox20-maxerr", "max-error 0.05 (corrections layer)", [] { return Fox(20); },
       [](EncodeOptions* o) {
         o->target = TargetKind::kMaxError;
         o->target_value = 0.05;
       }},
      {"fox20-lossless", "lossless (corrections to the exact floats)", [] { return Fox(20); },
       [](EncodeOptions* o) { o->target = TargetKind::kLossless; }},
      {"fox40-paper-gof8", "the paper's coder: compensation on, predictor none, GOF 8, 5 GOFs",
       [] { return Fox(40); },
       [](EncodeOptions* o) {
         o->compensation = Compensation::kOn;
         o->predictor = Predictor::kNone;
         o->gof = 8;
       }},
      {"twoparts-gof8", "a mesh of two parts, a polygon face, GOF 8 (last GOF shorter)",
       [] { return TwoParts(); },
       [](EncodeOptions* o) {
         o->gof = 8;
         o->target_value = 1.0;
       }},
      {"objframes12", "an OBJ frame folder source (frame names restored)", [] { return Fox(12); },
       [](EncodeOptions*) {}, true},
      {"fox20-affine",
       "format version 2: blended affine compensation, GOF 8 (3 GOFs, one boundary-free)",
       [] { return Fox(20); },
       [](EncodeOptions* o) {
         o->compensation = Compensation::kAffine;
         o->gof = 8;
       }},
      {"objframes-attributes12",
       "OBJ frames with UVs, normals, groups (format 1.1 ATTR chunk, lossless)",
       [] {
         Sequence s = Fox(12);
         test::AddTestAttributes(&s);
         return s;
       },
       [](EncodeOptions*) {}, true, true},
      {"fox12-attributes-atr2",
       "UVs, normals, groups in the format 1.2 ATR2 chunk (lossless; a -0.0 UV, a NaN normal)",
       [] {
         Sequence s = Fox(12);
         test::AddTestAttributes(&s);
         s.attributes.uvs[2] = -0.0f;
         s.attributes.normals[4] = std::bit_cast<float>(0x7FC01234u);
         return s;
       },
       [](EncodeOptions*) {}},
  };
}

std::string GoldenDir() { return std::string(MCW_TEST_SOURCE_DIR) + "/tests/golden"; }

struct Decoded {
  uint32_t vertices = 0, frames = 0;
  uint64_t hash = 0;
  std::string error;
};

Decoded DecodeHash(const std::vector<uint8_t>& bytes, Backend backend, int threads) {
  Decoded d;
  DecodeOptions o;
  o.backend = backend;
  o.threads = threads;
  auto r = OpenMcwBytes(bytes, o);
  if (!r.ok()) {
    d.error = r.status().ToString();
    return d;
  }
  auto s = ReadAll(**r);
  if (!s.ok()) {
    d.error = s.status().ToString();
    return d;
  }
  d.vertices = s->vertex_count;
  d.frames = s->frame_count;
  d.hash = Fnv1a(s->positions.data(), s->positions.size() * sizeof(float));
  for (const std::string& name : s->info.frame_names)
    d.hash = Fnv1a(name.data(), name.size(), d.hash);
  // Then the static attributes, when the file has them (format 1.1).
  const MeshAttributes& a = s->attributes;
  if (!a.empty()) {
    d.hash = Fnv1a(a.uvs.data(), a.uvs.size() * sizeof(float), d.hash);
    d.hash = Fnv1a(a.uv_corners.data(), a.uv_corners.size() * sizeof(uint32_t), d.hash);
    d.hash = Fnv1a(a.normals.data(), a.normals.size() * sizeof(float), d.hash);
    d.hash = Fnv1a(a.normal_corners.data(), a.normal_corners.size() * sizeof(uint32_t), d.hash);
    for (const MeshAttributes::Statement& st : a.statements) {
      const uint32_t head[2] = {st.before_face, uint32_t(st.kind)};
      d.hash = Fnv1a(head, sizeof head, d.hash);
      d.hash = Fnv1a(st.value.data(), st.value.size(), d.hash);
    }
  }
  return d;
}

std::vector<uint8_t> ReadFile(const std::string& path) {
  const std::string s = test::ReadBytes(path);
  return std::vector<uint8_t>(s.begin(), s.end());
}

// name -> "V F HASH" from checksums.txt.
std::map<std::string, std::string> Checksums() {
  std::map<std::string, std::string> out;
  std::istringstream in(test::ReadBytes(GoldenDir() + "/checksums.txt"));
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream l(line);
    std::string name, v, f, h;
    l >> name >> v >> f >> h;
    out[name] = v + " " + f + " " + h;
  }
  return out;
}

// Writes tests/golden/ anew (only with MCW_WRITE_GOLDEN set).
void WriteGolden(const std::string& only) {
  std::string table =
      "# Golden .mcw files (format versions 1 and 2) and their decoded frames: NAME VERTICES "
      "FRAMES FNV1A64\n"
      "# FNV-1a 64 over the decoded float32 frames (little-endian, frame after frame, x y z),\n"
      "# then the OBJ frame names, if any, then the static attributes, if any (uvs, uv_corners, "
      "normals,\n"
      "# normal_corners, each statement's u32 before_face, u32 kind and value bytes).\n"
      "# Made by tests/pipeline/golden_test.cc; never regenerated silently.\n";
  if (only == "1") {
    // The frozen cases' lines as they are.
    std::istringstream in(test::ReadBytes(GoldenDir() + "/checksums.txt"));
    for (std::string line; std::getline(in, line);)
      for (const GoldenCase& c : Cases())
        if (c.frozen && line.rfind(std::string(c.name) + " ", 0) == 0) table += line + "\n";
  } else {
    // The other cases' lines as they are; the case's own line, if any, replaced.
    std::istringstream in(test::ReadBytes(GoldenDir() + "/checksums.txt"));
    table.clear();
    for (std::string line; std::getline(in, line);)
      if (line.rfind(only + " ", 0) != 0) table += line + "\n";
  }
  for (const GoldenCase& c : Cases()) {
    if ((only != "1" && only != c.name) || c.frozen) continue;
    Sequence s = c.source();
    EncodeOptions o;
    o.threads = 1;
    c.set(&o);
    std::unique_ptr<FrameReader> reader;
    test::TempDir tmp;
    if (c.obj_frames) {
      auto r = MakeMemoryReader(s);
      ASSERT_TRUE(WriteSequence(*r, tmp / "frames/").ok());
      auto opened = OpenSequence(tmp / "frames");
      ASSERT_TRUE(opened.ok()) << opened.status().ToString();
      reader = std::move(*opened);
    } else {
      reader = MakeMemoryReader(s);
    }
    auto bytes = EncodeToMemory(*reader, o);
    ASSERT_TRUE(bytes.ok()) << c.name << ": " << bytes.status().ToString();
    test::WriteBytes(GoldenDir() + "/" + c.name + ".mcw",
                     std::string(bytes->begin(), bytes->end()));
    const Decoded d = DecodeHash(*bytes, Backend::kScalar, 1);
    ASSERT_TRUE(d.error.empty()) << d.error;
    table += std::string(c.name) + " " + std::to_string(d.vertices) + " " +
             std::to_string(d.frames) + " " + Hex(d.hash) + "  # " + c.covers + "\n";
  }
  test::WriteBytes(GoldenDir() + "/checksums.txt", table);
}

TEST(Golden, EveryGoldenFileDecodesToItsChecksumWithEveryBackendAndThreadCount) {
  if (std::getenv("MCW_WRITE_GOLDEN")) {
    WriteGolden(std::getenv("MCW_WRITE_GOLDEN"));
    if (HasFatalFailure()) return;
  }
  const auto sums = Checksums();
  for (const GoldenCase& c : Cases()) {
    ASSERT_TRUE(sums.count(c.name)) << c.name << " is missing from tests/golden/checksums.txt";
    const std::string path = GoldenDir() + "/" + c.name + ".mcw";
    ASSERT_TRUE(fs::exists(path)) << path;
    const auto bytes = ReadFile(path);
    auto info = ReadInfoBytes(bytes);
    ASSERT_TRUE(info.ok()) << c.name << ": " << info.status().ToString();
    EXPECT_EQ(info->has_attributes, std::string(c.name).find("attributes") != std::string::npos)
        << c.name;
    const bool atr2 = std::string(c.name).find("atr2") != std::string::npos;
    EXPECT_EQ(info->format_minor, atr2                   ? kAttributesFormatMinor
                                  : info->has_attributes ? kDeltaAttributesFormatMinor
                                                         : 0u)
        << c.name;
    if (info->target == TargetKind::kMaxError || info->target == TargetKind::kLossless) {
      EXPECT_GT(info->sizes.corrections, 0u)
          << c.name << " does not exercise the corrections layer";
    }
    std::vector<Backend> backends = {Backend::kScalar, Backend::kHighway};
    std::string why;
    if (kernels::GetKernels(kernels::Backend::kOpenCL, &why)) backends.push_back(Backend::kOpenCL);
    for (Backend b : backends) {
      for (int threads : {1, 2}) {
        const Decoded d = DecodeHash(bytes, b, threads);
        ASSERT_TRUE(d.error.empty()) << c.name << ": " << d.error;
        EXPECT_EQ(std::to_string(d.vertices) + " " + std::to_string(d.frames) + " " + Hex(d.hash),
                  sums.at(c.name))
            << c.name << " (" << BackendName(b) << ", " << threads
            << " threads) decodes to other frames: "
            << "a format change?";
      }
    }
  }
  EXPECT_EQ(sums.size(), Cases().size()) << "checksums.txt lists files no case makes";
}

// The golden files were made by this encoder: encoding the same sources
// again gives the same bytes (the metadata chunk aside), so the "same bytes"
// claims of later changes are checked here too.
// A file's codec bytes: every chunk (type, length, payload) but the metadata
// chunk, which names the encoder's version, and the index and footer, whose
// offsets move with the metadata chunk's length (golden files cover them).
std::vector<uint8_t> CoreBytes(const std::vector<uint8_t>& f) {
  std::vector<uint8_t> out;
  size_t at = 8;
  while (at + kChunkFraming <= f.size()) {
    uint32_t type;
    uint64_t len;
    std::memcpy(&type, f.data() + at, 4);
    std::memcpy(&len, f.data() + at + 4, 8);
    if (len > f.size() - at - kChunkFraming || type == kChunkIndex) break;
    const size_t end = at + kChunkFraming + len;
    if (type != kChunkMetadata) out.insert(out.end(), f.begin() + at, f.begin() + end - 4);
    at = end;
  }
  return out;
}

TEST(Golden, TheEncoderStillMakesTheGoldenBytes) {
  for (const GoldenCase& c : Cases()) {
    // The same frames as fox (its source is a folder), or an earlier encoder's.
    if (c.obj_frames || c.frozen) continue;
    Sequence s = c.source();
    for (int threads : {1, 2}) {
      EncodeOptions o;
      o.threads = threads;
      c.set(&o);
      auto r = MakeMemoryReader(s);
      auto bytes = EncodeToMemory(*r, o);
      ASSERT_TRUE(bytes.ok()) << bytes.status().ToString();
      EXPECT_TRUE(CoreBytes(*bytes) == CoreBytes(ReadFile(GoldenDir() + "/" + c.name + ".mcw")))
          << c.name << " at " << threads << " threads: the encoder's bytes changed";
    }
  }
}

// Reference encodes of real sequences (the first 64 or 48 frames), their
// bytes pinned by hash (metadata chunk aside). Encoding settings, thread
// counts and backends vary; every backend and thread count gives one file.
struct Pin {
  const char* name;
  const char* sequence;
  uint32_t frames;
  std::function<void(EncodeOptions*)> set;
  const char* hash;
};

std::vector<Pin> Pins() {
  return {
      {"samba-default-2t", "samba", 64, [](EncodeOptions* o) { o->threads = 2; },
       "e526308301f7e986-150186"},
      {"samba-default-1t-scalar", "samba", 64,
       [](EncodeOptions* o) {
         o->threads = 1;
         o->backend = Backend::kScalar;
       },
       "e526308301f7e986-150186"},
      {"cow-predictor-none", "cow", 48, [](EncodeOptions* o) { o->predictor = Predictor::kNone; },
       "b41956c28e91b98b-95773"},
      {"horse-lift20", "horse-gallop", 48, [](EncodeOptions* o) { o->scheme = Scheme::k20; },
       "a4ec886ae6f75a6b-152578"},
      {"horse-lift22-opencl", "horse-gallop", 48,
       [](EncodeOptions* o) {
         o->scheme = Scheme::k22;
         o->backend = Backend::kOpenCL;
       },
       "a1aeb256ff918ade-142387"},
      {"soldier-maxerr", "soldier-walk", 48,
       [](EncodeOptions* o) {
         o->target = TargetKind::kMaxError;
         o->target_value = 1e-3;
       },
       "11d2857e20426d57-70213"},
      {"fox-lossless", "fox", 64, [](EncodeOptions* o) { o->target = TargetKind::kLossless; },
       "f2c5455c1270e991-91642"},
      {"robot-bpvf3-comp-on", "robot-dance", 48,
       [](EncodeOptions* o) {
         o->target = TargetKind::kBpvf;
         o->target_value = 3;
         o->compensation = Compensation::kOn;
       },
       "ff5ee6a06009c4e4-32715"},
  };
}

TEST(Pinned, ReferenceEncodesOfRealSequencesKeepTheirBytes) {
  MCW_REQUIRE_DATA();
  const bool print = std::getenv("MCW_PRINT_PINS") != nullptr;
  std::string why;
  const bool opencl = kernels::GetKernels(kernels::Backend::kOpenCL, &why) != nullptr;
  for (const Pin& p : Pins()) {
    auto in = OpenSequence(test::DataPath(std::string(p.sequence) + ".pc2"));
    ASSERT_TRUE(in.ok()) << in.status().ToString();
    Sequence s = *ReadAll(**in);
    s.frame_count = std::min(s.frame_count, p.frames);
    s.positions.resize(size_t(s.frame_count) * s.vertex_count * 3);
    EncodeOptions o;
    p.set(&o);
    if (o.backend == Backend::kOpenCL && !opencl) {
      ADD_FAILURE() << p.name << ": OpenCL unavailable: " << why;
      continue;
    }
    auto r = MakeMemoryReader(s);
    auto bytes = EncodeToMemory(*r, o);
    ASSERT_TRUE(bytes.ok()) << p.name << ": " << bytes.status().ToString();
    const auto core = CoreBytes(*bytes);
    const std::string got =
        Hex(Fnv1a(core.data(), core.size())) + "-" + std::to_string(core.size());
    if (print) std::printf("      {\"%s\", ... \"%s\"},\n", p.name, got.c_str());
    EXPECT_EQ(got, p.hash)
        << p.name << ": the bytes of this reference encode changed (a format or encoder change: "
        << "rerun with MCW_PRINT_PINS=1 only when it is meant)";
  }
}

}  // namespace
}  // namespace mcw
