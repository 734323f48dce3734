// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// KHR_draco_mesh_compression and EXT_meshopt_compression read into plain
// buffers (see gltf_compressed.h).
#include "io/gltf_compressed.h"

#include <draco/compression/decode.h>
#include <meshoptimizer.h>

#include <algorithm>
#include <cstring>

namespace mcw {
namespace {

constexpr const char* kDraco = "KHR_draco_mesh_compression";
constexpr const char* kMeshopt = "EXT_meshopt_compression";
// A one-byte buffer standing in for a meshopt fallback buffer (which has no data).
constexpr const char* kTinyBuffer = "data:application/octet-stream;base64,AA==";
// A decoded view or attribute larger than this is refused (a crafted count
// would otherwise size a buffer of any length).
constexpr size_t kMaxDecodedBytes = size_t(1) << 31;

const nlohmann::json* Extension(const nlohmann::json& o, const char* name) {
  if (!o.is_object()) return nullptr;
  auto e = o.find("extensions");
  if (e == o.end() || !e->is_object()) return nullptr;
  auto x = e->find(name);
  return x != e->end() && x->is_object() ? &*x : nullptr;
}

int64_t IntOr(const nlohmann::json& o, const char* key, int64_t fallback) {
  auto it = o.find(key);
  return it != o.end() && it->is_number_integer() ? it->get<int64_t>() : fallback;
}

std::string StringOr(const nlohmann::json& o, const char* key, const std::string& fallback) {
  auto it = o.find(key);
  return it != o.end() && it->is_string() ? it->get<std::string>() : fallback;
}

// Takes the Draco-held attributes and the indices out of a primitive.
bool StashDraco(nlohmann::json& prim, int mesh, int primitive, CompressedParts* parts) {
  const nlohmann::json* ext = Extension(prim, kDraco);
  if (!ext || IntOr(*ext, "bufferView", -1) < 0 || !ext->contains("attributes") ||
      !(*ext)["attributes"].is_object())
    return false;
  DracoPrimitive d;
  d.mesh = mesh;
  d.primitive = primitive;
  d.view = static_cast<int>(IntOr(*ext, "bufferView", -1));
  for (const auto& [name, id] : (*ext)["attributes"].items())
    if (id.is_number_integer()) d.draco_ids[name] = id.get<int>();
  if (prim.contains("attributes") && prim["attributes"].is_object()) {
    nlohmann::json& attrs = prim["attributes"];
    for (const auto& [name, id] : d.draco_ids) {
      auto it = attrs.find(name);
      if (it == attrs.end() || !it->is_number_integer()) continue;
      d.accessors[name] = it->get<int>();
      attrs.erase(it);
    }
  }
  d.indices = static_cast<int>(IntOr(prim, "indices", -1));
  prim.erase("indices");
  parts->draco.push_back(std::move(d));
  return true;
}

Status Bad(const std::string& file, const std::string& what) {
  return BadInputError(file + ": unreadable glTF: " + what);
}

// Appends a buffer and a view over all of it; returns the view.
int AddView(tinygltf::Model* model, std::vector<unsigned char> bytes, size_t stride) {
  tinygltf::Buffer b;
  b.data = std::move(bytes);
  tinygltf::BufferView v;
  v.buffer = static_cast<int>(model->buffers.size());
  v.byteOffset = 0;
  v.byteLength = b.data.size();
  v.byteStride = stride;
  model->buffers.push_back(std::move(b));
  model->bufferViews.push_back(v);
  return static_cast<int>(model->bufferViews.size() - 1);
}

// The bytes [offset, offset + length) of buffer `b`, or nullptr when out of range.
const unsigned char* BufferBytes(const tinygltf::Model& model, int b, size_t offset,
                                 size_t length) {
  if (b < 0 || size_t(b) >= model.buffers.size()) return nullptr;
  const std::vector<unsigned char>& data = model.buffers[b].data;
  if (offset > data.size() || length > data.size() - offset) return nullptr;
  return data.data() + offset;
}

Status DecodeMeshopt(const MeshoptView& m, const std::string& file, tinygltf::Model* model) {
  const std::string where = std::string(kMeshopt) + " bufferView " + std::to_string(m.view);
  if (m.view < 0 || size_t(m.view) >= model->bufferViews.size())
    return Bad(file, where + " does not exist");
  const unsigned char* src = BufferBytes(*model, m.buffer, m.byte_offset, m.byte_length);
  if (!src) return Bad(file, where + ": its compressed bytes run past their buffer");
  if (m.byte_stride == 0 || m.count == 0 || m.count > kMaxDecodedBytes / m.byte_stride)
    return Bad(file, where + ": bad count or byteStride");
  std::vector<unsigned char> out(m.count * m.byte_stride);
  int rc = -1;
  if (m.mode == "ATTRIBUTES") {
    if (m.byte_stride % 4 != 0 || m.byte_stride > 256)
      return Bad(file, where + ": byteStride must be a multiple of 4, at most 256");
    rc = meshopt_decodeVertexBuffer(out.data(), m.count, m.byte_stride, src, m.byte_length);
  } else if (m.mode == "TRIANGLES" || m.mode == "INDICES") {
    if (m.byte_stride != 2 && m.byte_stride != 4)
      return Bad(file, where + ": index byteStride must be 2 or 4");
    if (m.mode == "TRIANGLES") {
      if (m.count % 3 != 0) return Bad(file, where + ": TRIANGLES count is not a multiple of 3");
      rc = meshopt_decodeIndexBuffer(out.data(), m.count, m.byte_stride, src, m.byte_length);
    } else {
      rc = meshopt_decodeIndexSequence(out.data(), m.count, m.byte_stride, src, m.byte_length);
    }
  } else {
    return Bad(file, where + ": unknown mode '" + m.mode + "'");
  }
  if (rc != 0) return Bad(file, where + ": the compressed data does not decode");
  if (m.filter == "OCTAHEDRAL") {
    if (m.byte_stride != 4 && m.byte_stride != 8)
      return Bad(file, where + ": OCTAHEDRAL needs byteStride 4 or 8");
    meshopt_decodeFilterOct(out.data(), m.count, m.byte_stride);
  } else if (m.filter == "QUATERNION") {
    if (m.byte_stride != 8) return Bad(file, where + ": QUATERNION needs byteStride 8");
    meshopt_decodeFilterQuat(out.data(), m.count, m.byte_stride);
  } else if (m.filter == "EXPONENTIAL") {
    if (m.byte_stride % 4 != 0)
      return Bad(file, where + ": EXPONENTIAL needs a byteStride multiple of 4");
    meshopt_decodeFilterExp(out.data(), m.count, m.byte_stride);
  } else if (m.filter != "NONE") {
    return Bad(file, where + ": unknown filter '" + m.filter + "'");
  }
  // The view now reads the decoded bytes (a new buffer), tightly as the
  // extension's byteStride says.
  tinygltf::BufferView& v = model->bufferViews[m.view];
  v.buffer = static_cast<int>(model->buffers.size());
  v.byteOffset = 0;
  v.byteLength = out.size();
  v.byteStride = m.mode == "ATTRIBUTES" ? m.byte_stride : 0;
  model->buffers.emplace_back().data = std::move(out);
  return Status::Ok();
}

Status DecodeDraco(const DracoPrimitive& d, const std::string& file, tinygltf::Model* model) {
  const std::string where = std::string(kDraco) + " of mesh " + std::to_string(d.mesh) +
                            " primitive " + std::to_string(d.primitive);
  if (d.view < 0 || size_t(d.view) >= model->bufferViews.size())
    return Bad(file, where + ": bufferView does not exist");
  const tinygltf::BufferView& bv = model->bufferViews[d.view];
  const unsigned char* src = BufferBytes(*model, bv.buffer, bv.byteOffset, bv.byteLength);
  if (!src) return Bad(file, where + ": its bufferView runs past its buffer");
  draco::DecoderBuffer in;
  in.Init(reinterpret_cast<const char*>(src), bv.byteLength);
  draco::Decoder decoder;
  auto decoded = decoder.DecodeMeshFromBuffer(&in);
  if (!decoded.ok()) return Bad(file, where + ": " + decoded.status().error_msg_string());
  const draco::Mesh& mesh = *decoded.value();
  const size_t points = mesh.num_points();
  tinygltf::Primitive& prim = model->meshes[d.mesh].primitives[d.primitive];
  for (const auto& [name, accessor] : d.accessors) {
    if (accessor < 0 || size_t(accessor) >= model->accessors.size())
      return Bad(file, where + ": " + name + " names a missing accessor");
    const draco::PointAttribute* attr =
        mesh.GetAttributeByUniqueId(static_cast<uint32_t>(d.draco_ids.at(name)));
    if (!attr)
      return Bad(file, where + ": no Draco attribute " + std::to_string(d.draco_ids.at(name)) +
                           " for " + name);
    tinygltf::Accessor& a = model->accessors[accessor];
    const int comps = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(a.type));
    if (comps <= 0 || comps > attr->num_components() ||
        points > kMaxDecodedBytes / (4 * size_t(comps)))
      return Bad(file, where + ": " + name + " has " + std::to_string(attr->num_components()) +
                           " components in Draco");
    // Every point's value as float32 (Draco dequantizes; normalized integers map as glTF says).
    std::vector<float> values(points * comps);
    for (size_t p = 0; p < points; ++p) {
      const draco::AttributeValueIndex v =
          attr->mapped_index(draco::PointIndex(static_cast<uint32_t>(p)));
      if (!attr->ConvertValue<float>(v, static_cast<int8_t>(comps), &values[p * comps]))
        return Bad(file, where + ": " + name + " does not convert to float");
    }
    std::vector<unsigned char> bytes(values.size() * 4);
    std::memcpy(bytes.data(), values.data(), bytes.size());
    a.bufferView = AddView(model, std::move(bytes), 0);
    a.byteOffset = 0;
    a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    a.normalized = false;
    a.count = points;
    a.sparse.isSparse = false;
    prim.attributes[name] = accessor;
  }
  // Faces: 32-bit indices into the points.
  std::vector<uint32_t> idx(size_t(mesh.num_faces()) * 3);
  for (draco::FaceIndex f(0); f < mesh.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) idx[3 * size_t(f.value()) + c] = mesh.face(f)[c].value();
  std::vector<unsigned char> bytes(idx.size() * 4);
  std::memcpy(bytes.data(), idx.data(), bytes.size());
  int ia = d.indices;
  if (ia < 0 || size_t(ia) >= model->accessors.size()) {
    model->accessors.emplace_back();
    ia = static_cast<int>(model->accessors.size() - 1);
  }
  tinygltf::Accessor& a = model->accessors[ia];
  a.bufferView = AddView(model, std::move(bytes), 0);
  a.byteOffset = 0;
  a.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
  a.type = TINYGLTF_TYPE_SCALAR;
  a.normalized = false;
  a.count = idx.size();
  a.sparse.isSparse = false;
  prim.indices = ia;
  return Status::Ok();
}

}  // namespace

bool StashCompressed(nlohmann::json* doc, CompressedParts* parts) {
  bool changed = false;
  if (auto meshes = doc->find("meshes"); meshes != doc->end() && meshes->is_array()) {
    for (size_t mi = 0; mi < meshes->size(); ++mi) {
      nlohmann::json& mesh = (*meshes)[mi];
      if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array())
        continue;
      for (size_t pi = 0; pi < mesh["primitives"].size(); ++pi)
        changed |=
            StashDraco(mesh["primitives"][pi], static_cast<int>(mi), static_cast<int>(pi), parts);
    }
  }
  if (auto views = doc->find("bufferViews"); views != doc->end() && views->is_array()) {
    for (size_t vi = 0; vi < views->size(); ++vi) {
      const nlohmann::json* ext = Extension((*views)[vi], kMeshopt);
      if (!ext) continue;
      MeshoptView m;
      m.view = static_cast<int>(vi);
      m.buffer = static_cast<int>(IntOr(*ext, "buffer", -1));
      m.byte_offset = static_cast<size_t>(std::max<int64_t>(0, IntOr(*ext, "byteOffset", 0)));
      m.byte_length = static_cast<size_t>(std::max<int64_t>(0, IntOr(*ext, "byteLength", 0)));
      m.byte_stride = static_cast<size_t>(std::max<int64_t>(0, IntOr(*ext, "byteStride", 0)));
      m.count = static_cast<size_t>(std::max<int64_t>(0, IntOr(*ext, "count", 0)));
      m.mode = StringOr(*ext, "mode", "");
      m.filter = StringOr(*ext, "filter", "NONE");
      parts->meshopt.push_back(std::move(m));
    }
  }
  // A fallback buffer holds no data (it has no uri, or one never fetched):
  // a one-byte stand-in, as its views are decoded from elsewhere.
  if (auto buffers = doc->find("buffers");
      buffers != doc->end() && buffers->is_array() && !parts->meshopt.empty()) {
    for (nlohmann::json& b : *buffers) {
      const nlohmann::json* ext = Extension(b, kMeshopt);
      if (!ext || !ext->contains("fallback") || !(*ext)["fallback"].is_boolean() ||
          !(*ext)["fallback"].get<bool>())
        continue;
      b["uri"] = kTinyBuffer;
      b["byteLength"] = 1;
      changed = true;
    }
  }
  return changed;
}

std::vector<int> CompressedSourceViews(const CompressedParts& parts) {
  std::vector<int> out;
  for (const DracoPrimitive& d : parts.draco) out.push_back(d.view);
  return out;
}

std::vector<int> CompressedSourceBuffers(const CompressedParts& parts) {
  std::vector<int> out;
  for (const MeshoptView& m : parts.meshopt) out.push_back(m.buffer);
  return out;
}

Status DecodeCompressed(const CompressedParts& parts, const std::string& file,
                        tinygltf::Model* model) {
  for (const MeshoptView& m : parts.meshopt) MCW_RETURN_IF_ERROR(DecodeMeshopt(m, file, model));
  for (const DracoPrimitive& d : parts.draco) {
    if (d.mesh < 0 || size_t(d.mesh) >= model->meshes.size() ||
        size_t(d.primitive) >= model->meshes[d.mesh].primitives.size())
      return Bad(file, std::string(kDraco) + ": a primitive that does not exist");
    MCW_RETURN_IF_ERROR(DecodeDraco(d, file, model));
  }
  return Status::Ok();
}

}  // namespace mcw
