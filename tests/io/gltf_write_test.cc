// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// glTF out, checked structurally: the .glb's chunks, every accessor's count
// and byte range, the extensions, the kept attributes per corner, and every
// frame's positions (base + its morph target) equal to the sequence's.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "io/io.h"
#include "tests/test_util.h"

namespace mcw {
namespace {

using nlohmann::json;

struct ParsedGlb {
  json doc;
  std::string bin;
};

// Splits a .glb, checking its header and chunk lengths.
ParsedGlb SplitGlb(const std::string& b) {
  ParsedGlb g;
  auto u32 = [&](size_t at) {
    uint32_t v = 0;
    std::memcpy(&v, b.data() + at, 4);
    return v;
  };
  EXPECT_EQ(b.compare(0, 4, "glTF"), 0);
  EXPECT_EQ(u32(4), 2u);
  EXPECT_EQ(u32(8), b.size());
  const uint32_t jlen = u32(12);
  EXPECT_EQ(b.compare(16, 4, "JSON"), 0);
  EXPECT_EQ(jlen % 4, 0u);
  g.doc = json::parse(b.substr(20, jlen));
  const uint32_t blen = u32(20 + jlen);
  EXPECT_EQ(b.compare(24 + jlen, 4, std::string("BIN\0", 4)), 0);
  EXPECT_EQ(blen % 4, 0u);
  EXPECT_EQ(28 + size_t(jlen) + blen, b.size());
  g.bin = b.substr(28 + jlen, blen);
  EXPECT_LE(g.doc["buffers"][0]["byteLength"].get<size_t>(), g.bin.size());
  return g;
}

// Accessor `a` of a plain (not meshopt) file as floats (uint32 for indices),
// after checking that its bytes lie inside its view and the view inside BIN.
std::vector<double> Read(const ParsedGlb& g, int a) {
  const json& acc = g.doc["accessors"][a];
  const json& v = g.doc["bufferViews"][acc["bufferView"].get<int>()];
  const std::string t = acc["type"];
  const size_t comps = t == "SCALAR" ? 1 : t == "VEC2" ? 2 : 3;
  const size_t count = acc["count"], off = acc.value("byteOffset", size_t(0));
  const size_t voff = v["byteOffset"], vlen = v["byteLength"];
  EXPECT_EQ(v["buffer"], 0);
  EXPECT_LE(voff + vlen, g.bin.size());
  EXPECT_LE(off + count * comps * 4, vlen) << "accessor " << a;
  std::vector<double> out(count * comps);
  for (size_t i = 0; i < out.size(); ++i) {
    const char* p = g.bin.data() + voff + off + 4 * i;
    if (acc["componentType"] == 5125) {
      uint32_t u;
      std::memcpy(&u, p, 4);
      out[i] = u;
    } else {
      float f;
      std::memcpy(&f, p, 4);
      out[i] = f;
    }
  }
  return out;
}

// A 4x4 wave (its first face a quad), 6 frames, with a UV seam (vertex 5
// has another UV on the faces after the fourth), normals, and two materials.
Sequence AttributedWave() {
  Sequence s = test::MakeWaveSequence(4, 6);
  s.info.frame_rate = 24;
  MeshAttributes& a = s.attributes;
  for (uint32_t v = 0; v < s.vertex_count; ++v) {
    a.uvs.insert(a.uvs.end(), {float(v % 4) / 3, float(v / 4) / 3});
    a.normals.insert(a.normals.end(), {0.f, 0.f, 1.f});
  }
  a.uvs.insert(a.uvs.end(), {0.9f, 0.9f});  // value 16: vertex 5's second UV
  for (size_t f = 0; f < s.mesh.face_count(); ++f) {
    for (uint32_t c = 0; c < s.mesh.face_size(f); ++c) {
      const uint32_t v = s.mesh.face(f)[c];
      a.uv_corners.push_back(v == 5 && f >= 4 ? 16 : v);
      a.normal_corners.push_back(v);
    }
  }
  a.statements.push_back({0, MeshAttributes::Kind::kMaterial, "skin"});
  a.statements.push_back({3, MeshAttributes::Kind::kGroup, "g1"});
  a.statements.push_back({5, MeshAttributes::Kind::kMaterial, "cloth"});
  return s;
}

// The source corner of each index of the output, primitives in order
// (polygons were written as fans).
std::vector<size_t> FanCorners(const Mesh& m) {
  std::vector<size_t> out;
  for (size_t f = 0; f < m.face_count(); ++f)
    for (uint32_t k = 1; k + 1 < m.face_size(f); ++k)
      out.insert(out.end(), {m.face_offsets[f], m.face_offsets[f] + k, m.face_offsets[f] + k + 1});
  return out;
}

TEST(GltfWrite, GlbHoldsTheMeshItsAttributesAndEveryFrameAsMorphTargets) {
  test::TempDir dir;
  const Sequence s = AttributedWave();
  auto reader = MakeMemoryReader(s, "wave");
  ASSERT_TRUE(WriteSequence(*reader, dir / "w.glb").ok());
  const ParsedGlb g = SplitGlb(test::ReadBytes(dir / "w.glb"));
  const json& doc = g.doc;
  EXPECT_EQ(doc["asset"]["version"], "2.0");
  EXPECT_FALSE(doc.contains("extensionsRequired"));
  // Two primitives (material statements at faces 0 and 5), sharing attributes and targets.
  const json& prims = doc["meshes"][0]["primitives"];
  ASSERT_EQ(prims.size(), 2u);
  ASSERT_EQ(doc["materials"].size(), 2u);
  EXPECT_EQ(doc["materials"][prims[0]["material"].get<int>()]["name"], "skin");
  EXPECT_EQ(doc["materials"][prims[1]["material"].get<int>()]["name"], "cloth");
  const json& attrs = prims[0]["attributes"];
  EXPECT_EQ(prims[1]["attributes"], attrs);
  ASSERT_EQ(prims[0]["targets"].size(), s.frame_count - 1);
  EXPECT_EQ(doc["meshes"][0]["weights"].size(), s.frame_count - 1);
  // 16 vertices + 1 for the seam.
  const std::vector<double> base = Read(g, attrs["POSITION"]);
  const std::vector<double> uv = Read(g, attrs["TEXCOORD_0"]);
  const std::vector<double> nrm = Read(g, attrs["NORMAL"]);
  ASSERT_EQ(base.size(), 17u * 3);
  ASSERT_EQ(uv.size(), 17u * 2);
  ASSERT_EQ(nrm.size(), 17u * 3);
  std::vector<double> idx;
  for (const json& p : prims) {
    const std::vector<double> i = Read(g, p["indices"]);
    idx.insert(idx.end(), i.begin(), i.end());
  }
  const std::vector<size_t> corners = FanCorners(s.mesh);
  ASSERT_EQ(idx.size(), corners.size());
  EXPECT_EQ(Read(g, prims[0]["indices"]).size(),
            18u);  // faces 0..4: the quad as 2 triangles, then 4
  // Every frame of every corner: base + target k-1 = frame k (float precision).
  for (uint32_t k = 0; k < s.frame_count; ++k) {
    const std::vector<double> d =
        k ? Read(g, prims[0]["targets"][k - 1]["POSITION"]) : std::vector<double>(base.size(), 0);
    ASSERT_EQ(d.size(), base.size());
    for (size_t i = 0; i < idx.size(); ++i) {
      const size_t o = size_t(idx[i]);
      const uint32_t v = s.mesh.face_vertices[corners[i]];
      for (int c = 0; c < 3; ++c) {
        const float played = float(float(base[3 * o + c]) + float(d[3 * o + c]));
        ASSERT_NEAR(played, s.frame(k)[3 * v + c], 1e-6) << "frame " << k << " corner " << i;
      }
      const uint32_t t = s.attributes.uv_corners[corners[i]];
      ASSERT_EQ(uv[2 * o], s.attributes.uvs[2 * t]);
      ASSERT_EQ(uv[2 * o + 1], s.attributes.uvs[2 * t + 1]);
      ASSERT_EQ(nrm[3 * o + 2], 1.0);
    }
  }
  // Every POSITION accessor's min/max is that of its data.
  std::vector<int> pos_accessors = {attrs["POSITION"].get<int>()};
  for (const json& t : prims[0]["targets"]) pos_accessors.push_back(t["POSITION"]);
  for (int a : pos_accessors) {
    const std::vector<double> d = Read(g, a);
    for (int c = 0; c < 3; ++c) {
      double lo = INFINITY, hi = -INFINITY;
      for (size_t i = c; i < d.size(); i += 3) {
        lo = std::min(lo, d[i]);
        hi = std::max(hi, d[i]);
      }
      EXPECT_EQ(float(doc["accessors"][a]["min"][c].get<double>()), float(lo)) << a;
      EXPECT_EQ(float(doc["accessors"][a]["max"][c].get<double>()), float(hi)) << a;
    }
  }
  // The animation: F keys at k / 24 s, LINEAR, one-hot weights held sparse.
  const json& anim = doc["animations"][0];
  EXPECT_EQ(anim["samplers"][0]["interpolation"], "LINEAR");
  EXPECT_EQ(anim["channels"][0]["target"]["path"], "weights");
  const std::vector<double> times = Read(g, anim["samplers"][0]["input"]);
  ASSERT_EQ(times.size(), s.frame_count);
  EXPECT_FLOAT_EQ(float(times[5]), 5.f / 24);
  const json& w = doc["accessors"][anim["samplers"][0]["output"].get<int>()];
  EXPECT_EQ(w["count"], s.frame_count * (s.frame_count - 1));
  EXPECT_FALSE(w.contains("bufferView"));
  EXPECT_EQ(w["sparse"]["count"], s.frame_count - 1);
}

// The file mcw writes is one mcw reads: baked back at its frame rate, it
// gives the sequence again (vertices as written: the seam vertex split).
TEST(GltfWrite, MeshoptGlbReadsBackAsTheSequence) {
  test::TempDir dir;
  const Sequence s = AttributedWave();
  auto reader = MakeMemoryReader(s, "wave");
  WriteOptions w;
  w.meshopt = true;
  ASSERT_TRUE(WriteSequence(*reader, dir / "m.glb", w).ok());
  ASSERT_TRUE(WriteSequence(*reader, dir / "p.glb").ok());
  const ParsedGlb m = SplitGlb(test::ReadBytes(dir / "m.glb"));
  EXPECT_EQ(m.doc["extensionsRequired"], json::array({"EXT_meshopt_compression"}));
  EXPECT_EQ(m.doc["buffers"].size(), 2u);
  EXPECT_TRUE(m.doc["buffers"][1]["extensions"]["EXT_meshopt_compression"]["fallback"].get<bool>());
  size_t compressed = 0;
  for (const json& v : m.doc["bufferViews"]) {
    if (!v.contains("extensions")) continue;
    ++compressed;
    const json& e = v["extensions"]["EXT_meshopt_compression"];
    EXPECT_EQ(v["buffer"], 1);
    EXPECT_LE(e["byteOffset"].get<size_t>() + e["byteLength"].get<size_t>(), m.bin.size());
    EXPECT_EQ(e["count"].get<size_t>() * e["byteStride"].get<size_t>(),
              v["byteLength"].get<size_t>());
  }
  EXPECT_EQ(compressed, 4u + (s.frame_count - 1));  // positions, normals, UVs, indices, targets
  for (const char* name : {"m.glb", "p.glb"}) {
    OpenOptions o;
    o.fps = 24;
    auto r = OpenSequence(dir / name, o);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    auto back = ReadAll(**r);
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    ASSERT_EQ(back->frame_count, s.frame_count) << name;
    ASSERT_EQ(back->vertex_count,
              2 * 17u);  // mcw reads each primitive's vertices apart (here: shared)
    const std::vector<size_t> corners = FanCorners(s.mesh);
    ASSERT_EQ(back->mesh.face_vertices.size(), corners.size());
    // meshopt's index codec may rotate a triangle's corners: each triangle
    // is matched at the rotation its frame-0 positions give, then checked
    // in every frame, with its UVs.
    const MeshAttributes& a = back->attributes;
    ASSERT_EQ(a.uv_corners.size(), corners.size());
    for (size_t t = 0; t < corners.size() / 3; ++t) {
      auto back_corner = [&](int r, int i) { return 3 * t + (i + r) % 3; };
      auto error = [&](uint32_t k, int r) {
        double e = 0;
        for (int i = 0; i < 3; ++i)
          for (int c = 0; c < 3; ++c)
            e = std::max(e, std::abs(double(back->frame(
                                         k)[3 * back->mesh.face_vertices[back_corner(r, i)] + c]) -
                                     s.frame(k)[3 * s.mesh.face_vertices[corners[3 * t + i]] + c]));
        return e;
      };
      int rot = 0;
      for (int r = 1; r < 3; ++r) {
        if (error(0, r) < error(0, rot)) rot = r;
      }
      if (std::string(name) == "p.glb") {
        ASSERT_EQ(rot, 0);  // stored as it is: no rotation
      }
      for (uint32_t k = 0; k < s.frame_count; ++k)
        ASSERT_LE(error(k, rot), 1e-6) << name << " frame " << k;
      for (int i = 0; i < 3; ++i)
        ASSERT_EQ(a.uvs[2 * a.uv_corners[back_corner(rot, i)]],
                  s.attributes.uvs[2 * s.attributes.uv_corners[corners[3 * t + i]]]);
    }
    ASSERT_EQ(a.statements.size(), 2u);
    EXPECT_EQ(a.statements[1].value, "cloth");
  }
}

TEST(GltfWrite, OutputKindsAndRefusals) {
  EXPECT_EQ(*OutputKindForPath("a.glb"), OutputKind::kGlb);
  EXPECT_EQ(*OutputKindForPath("a.GLTF"), OutputKind::kGltf);
  test::TempDir dir;
  Sequence s = test::MakeWaveSequence(3, 2);
  s.has_mesh = false;
  auto reader = MakeMemoryReader(s);
  EXPECT_FALSE(WriteSequence(*reader, dir / "x.glb").ok());  // glTF needs faces
  EXPECT_FALSE(std::filesystem::exists(dir / "x.glb"));
}

// A .gltf: the JSON with its buffer in NAME.bin beside it.
TEST(GltfWrite, GltfWritesItsBinBeside) {
  test::TempDir dir;
  const Sequence s = test::MakeWaveSequence(3, 4);
  auto reader = MakeMemoryReader(s);
  ASSERT_TRUE(WriteSequence(*reader, dir / "w.gltf").ok());
  const json doc = json::parse(test::ReadBytes(dir / "w.gltf"));
  EXPECT_EQ(doc["buffers"][0]["uri"], "w.bin");
  EXPECT_EQ(doc["buffers"][0]["byteLength"].get<size_t>(), test::ReadBytes(dir / "w.bin").size());
  auto r = OpenSequence(dir / "w.gltf");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ((*r)->frame_count(), 4u);
  EXPECT_EQ((*r)->vertex_count(), s.vertex_count);  // no attributes: the vertices as they are
  auto back = ReadAll(**r);
  ASSERT_TRUE(back.ok());
  for (size_t i = 0; i < s.positions.size(); ++i)
    ASSERT_NEAR(back->positions[i], s.positions[i], 1e-6);
}

}  // namespace
}  // namespace mcw
