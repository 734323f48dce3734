// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Helpers shared by the tests: the real data folder, temporary folders,
// small synthetic files.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "io/io.h"

namespace mcw::test {

// ../shared/data (set by CMake). Tests that need it call MCW_REQUIRE_DATA().
inline std::string DataDir() { return MCW_TEST_DATA_DIR; }
inline std::string DataPath(const std::string& name) { return DataDir() + "/" + name; }
inline bool HaveData() { return std::filesystem::exists(DataDir() + "/SOURCES.md"); }

// The sample bundled in the repository (tests/data).
inline std::string SamplePath(const std::string& name) {
  return std::string(MCW_TEST_SAMPLE_DIR) + "/" + name;
}

#define MCW_REQUIRE_DATA()                                                                     \
  do {                                                                                         \
    if (!::mcw::test::HaveData())                                                              \
      GTEST_SKIP() << "real data folder " << ::mcw::test::DataDir() << " is missing: skipped"; \
  } while (0)

// A fresh folder under the system temp dir, removed at scope exit.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "mcw-test-XXXXXX").string();
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back('\0');
    char* p = ::mkdtemp(buf.data());
    path_ = p ? p : "";
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }
  std::string operator/(const std::string& name) const { return path_ + "/" + name; }
  // Names in the folder, sorted.
  std::vector<std::string> List() const {
    std::vector<std::string> out;
    for (auto& e : std::filesystem::directory_iterator(path_))
      out.push_back(e.path().filename().string());
    std::sort(out.begin(), out.end());
    return out;
  }

 private:
  std::string path_;
};

inline void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

inline std::string ReadBytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

// A small deterministic sequence: a grid of n x n vertices (two triangles per
// cell, one quad kept as a polygon) moving smoothly over `frames` frames.
inline Sequence MakeWaveSequence(uint32_t n, uint32_t frames) {
  Sequence s;
  s.vertex_count = n * n;
  s.frame_count = frames;
  s.has_mesh = true;
  s.mesh.vertex_count = s.vertex_count;
  for (uint32_t y = 0; y + 1 < n; ++y) {
    for (uint32_t x = 0; x + 1 < n; ++x) {
      uint32_t a = y * n + x, b = a + 1, c = a + n, d = c + 1;
      if (x == 0 && y == 0) {
        uint32_t quad[4] = {a, b, d, c};
        s.mesh.AddFace(quad, 4);
      } else {
        uint32_t t1[3] = {a, b, d}, t2[3] = {a, d, c};
        s.mesh.AddFace(t1, 3);
        s.mesh.AddFace(t2, 3);
      }
    }
  }
  s.positions.resize(size_t(frames) * s.vertex_count * 3);
  for (uint32_t f = 0; f < frames; ++f) {
    for (uint32_t v = 0; v < s.vertex_count; ++v) {
      float x = float(v % n) / n, y = float(v / n) / n;
      float* p = s.frame(f) + 3 * v;
      p[0] = x + 0.05f * f;
      p[1] = y;
      p[2] = 0.1f * std::sin(6.f * x + 0.3f * f) * std::cos(4.f * y);
    }
  }
  return s;
}

// A memory reader of `s` that a test reader wraps to change one behaviour
// (a read that fails, reads recorded): everything else is passed through.
class WrappedMemoryReader : public FrameReader {
 public:
  explicit WrappedMemoryReader(const Sequence& s) : inner_(MakeMemoryReader(s)) {}
  const std::string& path() const override { return inner_->path(); }
  uint32_t vertex_count() const override { return inner_->vertex_count(); }
  uint32_t frame_count() const override { return inner_->frame_count(); }
  bool has_mesh() const override { return inner_->has_mesh(); }
  const Mesh& mesh() const override { return inner_->mesh(); }
  const MeshAttributes& attributes() const override { return inner_->attributes(); }
  const SourceInfo& info() const override { return inner_->info(); }
  const std::vector<std::string>& warnings() const override { return inner_->warnings(); }
  Status ReadFrames(uint32_t first, uint32_t count, float* out) override {
    return inner_->ReadFrames(first, count, out);
  }

 private:
  std::unique_ptr<FrameReader> inner_;
};

// Static attributes for `s` as an exporter would give them: a UV per vertex
// (its frame-0 x, y), a flat normal per face (corners of a face share it),
// and a material library, an object and two groups with their materials
// and smoothing groups, the second group from the middle face on.
inline void AddTestAttributes(Sequence* s) {
  MeshAttributes& a = s->attributes;
  a = MeshAttributes();
  const float* p = s->frame(0);
  for (uint32_t v = 0; v < s->vertex_count; ++v)
    a.uvs.insert(a.uvs.end(), {p[3 * v], p[3 * v + 1]});
  for (size_t f = 0; f < s->mesh.face_count(); ++f) {
    const uint32_t* c = s->mesh.face(f);
    const float* p0 = p + 3 * c[0];
    const float* p1 = p + 3 * c[1];
    const float* p2 = p + 3 * c[2];
    const float u[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
    const float w[3] = {p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
    float n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (float& x : n) x = len > 0 ? x / len : 0;
    a.normals.insert(a.normals.end(), n, n + 3);
    for (uint32_t k = 0; k < s->mesh.face_size(f); ++k) {
      a.uv_corners.push_back(c[k]);
      a.normal_corners.push_back(static_cast<uint32_t>(f));
    }
  }
  using K = MeshAttributes::Kind;
  const uint32_t half = static_cast<uint32_t>(s->mesh.face_count() / 2);
  a.statements = {{0, K::kMaterialLibrary, "test.mtl"},
                  {0, K::kObject, "Body"},
                  {0, K::kGroup, "front"},
                  {0, K::kMaterial, "fur"},
                  {0, K::kSmoothing, "1"},
                  {half, K::kGroup, "back legs"},
                  {half, K::kMaterial, "dark fur"},
                  {half, K::kSmoothing, "off"}};
}

}  // namespace mcw::test
