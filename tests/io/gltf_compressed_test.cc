// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Compressed glTF in: Fox.glb's mesh re-encoded here with libdraco
// (KHR_draco_mesh_compression) and with libmeshoptimizer
// (EXT_meshopt_compression, KHR_mesh_quantization normals and UVs, an
// exponential filter on the skin weights) bakes to the frames of the plain
// file, within the quantization the encoders were given.
#include <draco/compression/encode.h>
#include <gtest/gtest.h>
#include <meshoptimizer.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "io/io.h"
#include "tests/test_util.h"

namespace mcw {
namespace {

using nlohmann::json;

// A .glb taken apart: its JSON and its BIN chunk.
struct Glb {
  json doc;
  std::string bin;

  static Glb Read(const std::string& path) {
    const std::string b = test::ReadBytes(path);
    uint32_t jlen = 0, blen = 0;
    std::memcpy(&jlen, b.data() + 12, 4);
    std::memcpy(&blen, b.data() + 20 + jlen, 4);
    return {json::parse(b.substr(20, jlen)), b.substr(28 + jlen, blen)};
  }

  std::string Bytes() {
    doc["buffers"][0]["byteLength"] = bin.size();
    std::string j = doc.dump();
    while (j.size() % 4) j += ' ';
    std::string b = bin;
    while (b.size() % 4) b += '\0';
    auto u32 = [](uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
    return "glTF" + u32(2) + u32(uint32_t(28 + j.size() + b.size())) + u32(uint32_t(j.size())) +
           "JSON" + j + u32(uint32_t(b.size())) + "BIN" + std::string(1, '\0') + b;
  }

  // Appends bytes to BIN (4-aligned) and a view over them; returns the view.
  int AddView(const std::string& bytes, int buffer = 0) {
    while (bin.size() % 4) bin += '\0';
    json v = {{"buffer", buffer}, {"byteOffset", bin.size()}, {"byteLength", bytes.size()}};
    bin += bytes;
    doc["bufferViews"].push_back(v);
    return int(doc["bufferViews"].size() - 1);
  }

  // Accessor `a`'s elements, tightly packed (its own component type).
  std::string Elements(int a) const {
    const json& acc = doc["accessors"][a];
    const json& v = doc["bufferViews"][acc["bufferView"].get<int>()];
    const int ct = acc["componentType"];
    const size_t cb = ct == 5126 || ct == 5125 ? 4 : (ct == 5123 || ct == 5122 ? 2 : 1);
    const std::string t = acc["type"];
    const size_t comps = t == "SCALAR" ? 1 : t == "VEC2" ? 2 : t == "VEC3" ? 3 : 4;
    const size_t elem = cb * comps, stride = v.value("byteStride", elem), count = acc["count"];
    const size_t base = v.value("byteOffset", size_t(0)) + acc.value("byteOffset", size_t(0));
    std::string out;
    for (size_t i = 0; i < count; ++i) out += bin.substr(base + i * stride, elem);
    return out;
  }
};

template <typename T>
std::vector<T> As(const std::string& bytes) {
  std::vector<T> v(bytes.size() / sizeof(T));
  std::memcpy(v.data(), bytes.data(), v.size() * sizeof(T));
  return v;
}

template <typename T>
std::string Bytes(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

Sequence Bake(const std::string& path) {
  auto r = OpenSequence(path);
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  if (!r.ok()) return {};
  auto s = ReadAll(**r);
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  return s.ok() ? std::move(*s) : Sequence{};
}

// The largest coordinate difference over every frame, and the rest pose's bbox diagonal.
double MaxDifference(const Sequence& a, const Sequence& b) {
  double d = 0;
  for (size_t i = 0; i < a.positions.size(); ++i)
    d = std::max(d, std::abs(double(a.positions[i]) - b.positions[i]));
  return d;
}
double Diagonal(const Sequence& s) {
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (uint32_t v = 0; v < s.vertex_count; ++v)
    for (int c = 0; c < 3; ++c) {
      lo[c] = std::min<double>(lo[c], s.frame(0)[3 * v + c]);
      hi[c] = std::max<double>(hi[c], s.frame(0)[3 * v + c]);
    }
  return std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                   (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

void RequireExtension(json* doc, const char* name) {
  (*doc)["extensionsUsed"].push_back(name);
  (*doc)["extensionsRequired"].push_back(name);
}

// Fox.glb with its primitive's geometry in a Draco stream (sequential
// encoding: the point order is kept; positions quantized to 16 bits).
std::string DracoFox(const Glb& fox) {
  Glb g = fox;
  json& prim = g.doc["meshes"][0]["primitives"][0];
  const json attrs = prim["attributes"];
  const int pos_acc = attrs["POSITION"];
  const uint32_t V = g.doc["accessors"][pos_acc]["count"];
  draco::Mesh mesh;
  mesh.set_num_points(V);
  json ids;
  auto add = [&](const std::string& name, draco::GeometryAttribute::Type type, int comps) {
    const int acc = attrs[name];
    const std::vector<float> values = [&] {
      const json& a = g.doc["accessors"][acc];
      const std::string raw = g.Elements(acc);
      std::vector<float> out;
      const int ct = a["componentType"];
      const size_t n = size_t(V) * comps;
      for (size_t i = 0; i < n; ++i) {
        if (ct == 5126)
          out.push_back(As<float>(raw)[i]);
        else if (ct == 5121)
          out.push_back(float(uint8_t(raw[i])));
        else if (ct == 5123)
          out.push_back(float(As<uint16_t>(raw)[i]));
        else
          ADD_FAILURE() << name << ": component type " << ct;
      }
      return out;
    }();
    draco::GeometryAttribute ga;
    ga.Init(type, nullptr, comps, draco::DT_FLOAT32, false, sizeof(float) * comps, 0);
    const int id = mesh.AddAttribute(ga, true, V);
    for (uint32_t v = 0; v < V; ++v)
      mesh.attribute(id)->SetAttributeValue(draco::AttributeValueIndex(v),
                                            &values[size_t(v) * comps]);
    ids[name] = mesh.attribute(id)->unique_id();
    g.doc["accessors"][acc].erase("bufferView");
    g.doc["accessors"][acc].erase("byteOffset");
  };
  add("POSITION", draco::GeometryAttribute::POSITION, 3);
  add("NORMAL", draco::GeometryAttribute::NORMAL, 3);
  add("TEXCOORD_0", draco::GeometryAttribute::TEX_COORD, 2);
  add("JOINTS_0", draco::GeometryAttribute::GENERIC, 4);
  add("WEIGHTS_0", draco::GeometryAttribute::GENERIC, 4);
  const int ia = prim["indices"];
  const std::string raw = g.Elements(ia);
  const int ict = g.doc["accessors"][ia]["componentType"];
  const size_t n = g.doc["accessors"][ia]["count"];
  for (size_t i = 0; i + 2 < n; i += 3) {
    draco::Mesh::Face f;
    for (int c = 0; c < 3; ++c)
      f[c] = draco::PointIndex(ict == 5125 ? As<uint32_t>(raw)[i + c] : As<uint16_t>(raw)[i + c]);
    mesh.AddFace(f);
  }
  g.doc["accessors"][ia].erase("bufferView");
  g.doc["accessors"][ia].erase("byteOffset");
  draco::Encoder enc;
  enc.SetEncodingMethod(draco::MESH_SEQUENTIAL_ENCODING);
  enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, 16);
  enc.SetAttributeQuantization(draco::GeometryAttribute::NORMAL, 12);
  enc.SetAttributeQuantization(draco::GeometryAttribute::TEX_COORD, 14);
  enc.SetAttributeQuantization(draco::GeometryAttribute::GENERIC,
                               0);  // joints and weights as they are
  draco::EncoderBuffer buf;
  const draco::Status st = enc.EncodeMeshToBuffer(mesh, &buf);
  EXPECT_TRUE(st.ok()) << st.error_msg();
  const int view = g.AddView(std::string(buf.data(), buf.size()));
  prim["extensions"]["KHR_draco_mesh_compression"] = {{"bufferView", view}, {"attributes", ids}};
  RequireExtension(&g.doc, "KHR_draco_mesh_compression");
  return g.Bytes();
}

// Fox.glb with every vertex stream and the indices meshopt-compressed into
// views over a fallback buffer: positions, joints as they are; normals as
// octahedral BYTE and UVs as normalized USHORT (KHR_mesh_quantization);
// weights through the exponential filter (24-bit mantissa).
std::string MeshoptFox(const Glb& fox) {
  Glb g = fox;
  json& prim = g.doc["meshes"][0]["primitives"][0];
  const int pos_acc = prim["attributes"]["POSITION"];
  const size_t V = g.doc["accessors"][pos_acc]["count"];
  g.doc["buffers"].push_back({{"byteLength", 1 << 24},
                              {"extensions", {{"EXT_meshopt_compression", {{"fallback", true}}}}}});
  const int fallback = int(g.doc["buffers"].size() - 1);
  // A view of `stride`-byte elements, compressed, over the fallback buffer.
  auto compressed_view = [&](const std::string& raw, size_t stride, const char* mode,
                             const char* filter) {
    const size_t count = raw.size() / stride;
    std::vector<unsigned char> enc;
    size_t bytes = 0;
    if (std::string(mode) == "ATTRIBUTES") {
      enc.resize(meshopt_encodeVertexBufferBound(count, stride));
      bytes = meshopt_encodeVertexBuffer(enc.data(), enc.size(), raw.data(), count, stride);
    } else {
      const std::vector<uint32_t> idx = As<uint32_t>(raw);
      enc.resize(meshopt_encodeIndexBufferBound(count, V));
      bytes = meshopt_encodeIndexBuffer(enc.data(), enc.size(), idx.data(), count);
    }
    EXPECT_GT(bytes, 0u);
    while (g.bin.size() % 4) g.bin += '\0';
    const size_t at = g.bin.size();
    g.bin.append(reinterpret_cast<const char*>(enc.data()), bytes);
    json v = {{"buffer", fallback},
              {"byteLength", raw.size()},
              {"extensions",
               {{"EXT_meshopt_compression",
                 {{"buffer", 0},
                  {"byteOffset", at},
                  {"byteLength", bytes},
                  {"byteStride", stride},
                  {"count", count},
                  {"mode", mode},
                  {"filter", filter}}}}}};
    if (std::string(mode) == "ATTRIBUTES") v["byteStride"] = stride;
    g.doc["bufferViews"].push_back(v);
    return int(g.doc["bufferViews"].size() - 1);
  };
  auto point = [&](const char* name, int view, int component_type, bool normalized) {
    json& a = g.doc["accessors"][prim["attributes"][name].get<int>()];
    a["bufferView"] = view;
    a["byteOffset"] = 0;
    a["componentType"] = component_type;
    if (normalized)
      a["normalized"] = true;
    else
      a.erase("normalized");
  };
  const int pa = prim["attributes"]["POSITION"], na = prim["attributes"]["NORMAL"];
  const int ta = prim["attributes"]["TEXCOORD_0"], ja = prim["attributes"]["JOINTS_0"],
            wa = prim["attributes"]["WEIGHTS_0"];
  point("POSITION", compressed_view(g.Elements(pa), 12, "ATTRIBUTES", "NONE"), 5126, false);
  // Normals: 4 floats per vector in, 4 signed bytes out (x, y, z, w=0).
  std::vector<float> n4;
  const std::vector<float> n3 = As<float>(g.Elements(na));
  for (size_t v = 0; v < V; ++v)
    n4.insert(n4.end(), {n3[3 * v], n3[3 * v + 1], n3[3 * v + 2], 0.f});
  std::vector<int8_t> oct(V * 4);
  meshopt_encodeFilterOct(oct.data(), V, 4, 8, n4.data());
  point("NORMAL", compressed_view(Bytes(oct), 4, "ATTRIBUTES", "OCTAHEDRAL"), 5120, true);
  std::vector<uint16_t> uv;
  for (float x : As<float>(g.Elements(ta)))
    uv.push_back(uint16_t(std::lround(std::clamp(x, 0.f, 1.f) * 65535)));
  point("TEXCOORD_0", compressed_view(Bytes(uv), 4, "ATTRIBUTES", "NONE"), 5123, true);
  const std::string joints = g.Elements(ja);
  EXPECT_EQ(joints.size() % 4, 0u);
  const size_t jstride = joints.size() / V;
  point("JOINTS_0", compressed_view(joints, jstride, "ATTRIBUTES", "NONE"),
        g.doc["accessors"][ja]["componentType"], false);
  const std::vector<float> w = As<float>(g.Elements(wa));
  std::vector<uint32_t> wexp(w.size());
  meshopt_encodeFilterExp(wexp.data(), V, 16, 24, w.data());
  point("WEIGHTS_0", compressed_view(Bytes(wexp), 16, "ATTRIBUTES", "EXPONENTIAL"), 5126, false);
  // Indices as 32-bit, compressed as triangles.
  const int ia = prim["indices"];
  const json& iacc = g.doc["accessors"][ia];
  const std::string iraw = g.Elements(ia);
  std::vector<uint32_t> idx;
  for (size_t i = 0; i < iacc["count"].get<size_t>(); ++i)
    idx.push_back(iacc["componentType"] == 5125 ? As<uint32_t>(iraw)[i] : As<uint16_t>(iraw)[i]);
  const int iv = compressed_view(Bytes(idx), 4, "TRIANGLES", "NONE");
  g.doc["accessors"][ia]["bufferView"] = iv;
  g.doc["accessors"][ia]["byteOffset"] = 0;
  g.doc["accessors"][ia]["componentType"] = 5125;
  RequireExtension(&g.doc, "EXT_meshopt_compression");
  RequireExtension(&g.doc, "KHR_mesh_quantization");
  return g.Bytes();
}

TEST(CompressedGltf, DracoFoxBakesAsThePlainFoxWithinItsQuantization) {
  MCW_REQUIRE_DATA();
  test::TempDir dir;
  const Glb fox = Glb::Read(test::DataPath("gltf/Fox.glb"));
  test::WriteBytes(dir / "draco.glb", DracoFox(fox));
  const Sequence plain = Bake(test::DataPath("gltf/Fox.glb"));
  const Sequence draco = Bake(dir / "draco.glb");
  ASSERT_EQ(draco.vertex_count, plain.vertex_count);
  ASSERT_EQ(draco.frame_count, plain.frame_count);
  EXPECT_EQ(draco.mesh, plain.mesh);  // sequential encoding keeps points and faces in order
  // 16-bit positions: a step of 1/65535 of the box, moved by the skin.
  const double diag = Diagonal(plain), diff = MaxDifference(plain, draco);
  EXPECT_LT(diff, 1e-4 * diag) << "diagonal " << diag;
  EXPECT_GT(diff, 0.0);  // it was quantized: the Draco stream was read, not the old views
  auto info = InspectGltf(dir / "draco.glb");
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_EQ(info->meshes[0].compression, "KHR_draco_mesh_compression");
}

TEST(CompressedGltf, MeshoptFoxBakesAsThePlainFox) {
  MCW_REQUIRE_DATA();
  test::TempDir dir;
  const Glb fox = Glb::Read(test::DataPath("gltf/Fox.glb"));
  test::WriteBytes(dir / "meshopt.glb", MeshoptFox(fox));
  const Sequence plain = Bake(test::DataPath("gltf/Fox.glb"));
  const Sequence mo = Bake(dir / "meshopt.glb");
  ASSERT_EQ(mo.vertex_count, plain.vertex_count);
  ASSERT_EQ(mo.frame_count, plain.frame_count);
  // Positions and indices are lossless in meshopt (a triangle may come back
  // rotated: compare corner sets); only the weights lost bits (24-bit mantissas).
  ASSERT_EQ(mo.mesh.face_count(), plain.mesh.face_count());
  for (size_t f = 0; f < plain.mesh.face_count(); ++f) {
    std::vector<uint32_t> a(plain.mesh.face(f), plain.mesh.face(f) + 3),
        b(mo.mesh.face(f), mo.mesh.face(f) + 3);
    std::rotate(b.begin(), std::find(b.begin(), b.end(), a[0]), b.end());
    ASSERT_EQ(a, b) << "face " << f;
  }
  EXPECT_LT(MaxDifference(plain, mo), 1e-5 * Diagonal(plain));
  auto info = InspectGltf(dir / "meshopt.glb");
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_EQ(info->meshes[0].compression, "EXT_meshopt_compression");
}

TEST(CompressedGltf, ACorruptDracoStreamIsBadInput) {
  MCW_REQUIRE_DATA();
  test::TempDir dir;
  const Glb fox = Glb::Read(test::DataPath("gltf/Fox.glb"));
  std::string bytes = DracoFox(fox);
  // The Draco view is the last: overwrite its first bytes (the "DRACO" magic).
  const size_t at = bytes.rfind("DRACO");
  ASSERT_NE(at, std::string::npos);
  bytes[at] = 'X';
  test::WriteBytes(dir / "bad.glb", bytes);
  auto r = OpenSequence(dir / "bad.glb");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kBadInput) << r.status().ToString();
  EXPECT_NE(r.status().message().find("KHR_draco_mesh_compression"), std::string::npos)
      << r.status().ToString();
}

}  // namespace
}  // namespace mcw
