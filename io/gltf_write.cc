// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// A sequence written as glTF 2.0 (.glb, or .gltf + .bin): the mesh with the
// static attributes the reader holds, and the animation as morph targets.
//
// Representation: the base mesh is frame 0; frame k (k >= 1) is morph
// target k-1, holding frame k - frame 0 per vertex; one animation drives the
// mesh's weights with key k at k / fps set to the one-hot vector of target
// k-1 (all zeros at key 0), LINEAR, so that a player shows frame k exactly
// at its time and blends two neighbouring frames between (as a vertex-cache
// player does). The weights output (F keys x F-1 weights) is a sparse
// accessor holding only the F-1 ones: the file grows as F * V, not F^2.
//
// Vertices: a glTF vertex has one UV and one normal, so a vertex whose
// corners have different ones (a seam) is split, one output vertex per
// distinct (vertex, UV, normal); without UVs and normals the vertices are
// written as they are. Polygons become triangle fans. Each material
// statement starts a primitive naming that material; the primitives share
// the vertex accessors and the morph targets.
//
// Streaming: frame 0 is held; the other frames are read in chunks and
// written as they come. The JSON, which gives sizes and the targets'
// min/max before the data, is written first with those numbers in fixed
// width and rewritten in place at the end (same length).
//
// --meshopt: every vertex and index view is compressed with
// EXT_meshopt_compression (lossless vertex and index codecs, no filters)
// over a fallback buffer without data, so the extension is required.
#include <meshoptimizer.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "io/file.h"
#include "io/json_text.h"
#include "io/reader_base.h"

namespace mcw {
namespace {

// Sparse weight indices are k * (F-1) + k-1 < F * (F-1): 32 bits hold them up to this.
constexpr uint32_t kMaxGltfFrames = 65536;

// The vertices, triangles and primitives written.
struct Layout {
  std::vector<uint32_t> source;      // per output vertex: the sequence's vertex
  std::vector<uint32_t> uv, normal;  // per output vertex: its value's index (kNone: none)
  std::vector<uint32_t> indices;     // triangles of output vertices, primitive after primitive
  struct Part {
    uint32_t first_index = 0, count = 0;
    int material = -1;
  };
  std::vector<Part> parts;
  std::vector<std::string> materials;
  bool has_uv = false, has_normal = false;
};

// The output vertices of every corner and the primitives of the material statements.
Layout PlanLayout(const Mesh& mesh, const MeshAttributes& a) {
  Layout L;
  const size_t corners = mesh.face_vertices.size();
  L.has_uv = !a.uvs.empty() && a.uv_corners.size() == corners;
  L.has_normal = !a.normals.empty() && a.normal_corners.size() == corners;
  const bool split = L.has_uv || L.has_normal;
  std::vector<std::vector<std::pair<uint64_t, uint32_t>>> seen(split ? mesh.vertex_count : 0);
  std::vector<uint32_t> out_of_corner(corners);
  if (!split) {
    L.source.resize(mesh.vertex_count);
    for (uint32_t v = 0; v < mesh.vertex_count; ++v) L.source[v] = v;
    L.uv.assign(mesh.vertex_count, MeshAttributes::kNone);
    L.normal.assign(mesh.vertex_count, MeshAttributes::kNone);
    std::copy(mesh.face_vertices.begin(), mesh.face_vertices.end(), out_of_corner.begin());
  } else {
    for (size_t c = 0; c < corners; ++c) {
      const uint32_t v = mesh.face_vertices[c];
      const uint32_t uv = L.has_uv ? a.uv_corners[c] : MeshAttributes::kNone;
      const uint32_t n = L.has_normal ? a.normal_corners[c] : MeshAttributes::kNone;
      const uint64_t key = (uint64_t(uv) << 32) | n;
      auto& list = seen[v];
      auto it =
          std::find_if(list.begin(), list.end(), [&](const auto& p) { return p.first == key; });
      if (it == list.end()) {
        list.emplace_back(key, static_cast<uint32_t>(L.source.size()));
        L.source.push_back(v);
        L.uv.push_back(uv);
        L.normal.push_back(n);
        it = list.end() - 1;
      }
      out_of_corner[c] = it->second;
    }
  }
  // Primitives: a new one at each material statement (faces before the first have none).
  std::vector<std::pair<uint32_t, int>> starts;  // (face, material)
  for (const MeshAttributes::Statement& s : a.statements) {
    if (s.kind != MeshAttributes::Kind::kMaterial) continue;
    auto m = std::find(L.materials.begin(), L.materials.end(), s.value);
    if (m == L.materials.end()) m = L.materials.insert(L.materials.end(), s.value);
    starts.emplace_back(s.before_face, static_cast<int>(m - L.materials.begin()));
  }
  size_t next = 0;
  int material = -1;
  L.parts.push_back({0, 0, -1});
  for (size_t f = 0; f < mesh.face_count(); ++f) {
    while (next < starts.size() && starts[next].first <= f) material = starts[next++].second;
    if (material != L.parts.back().material) {
      if (L.parts.back().count == 0) L.parts.pop_back();
      L.parts.push_back({static_cast<uint32_t>(L.indices.size()), 0, material});
    }
    const uint32_t* c = &out_of_corner[mesh.face_offsets[f]];
    for (uint32_t k = 1; k + 1 < mesh.face_size(f); ++k) {
      L.indices.insert(L.indices.end(), {c[0], c[k], c[k + 1]});
      L.parts.back().count += 3;
    }
  }
  if (L.parts.size() > 1 && L.parts.front().count == 0) L.parts.erase(L.parts.begin());
  return L;
}

// A number whose value is known only after the data is written, in fixed
// width (the JSON's length does not depend on it).
std::string LateFloat(float v) {
  char b[32];
  std::snprintf(b, sizeof b, "% .8e", double(v));  // 15 characters; 9 digits round-trip a float
  return b;
}
std::string LateInt(uint64_t v) {
  char b[32];
  std::snprintf(b, sizeof b, "%14llu", static_cast<unsigned long long>(v));
  return b;
}

// One buffer view as written: where its bytes are in the BIN data and, for
// a meshopt view, where its decoded bytes go in the fallback buffer.
struct View {
  uint64_t offset = 0, length = 0;          // in the BIN data (compressed bytes when meshopt)
  uint64_t raw_offset = 0, raw_length = 0;  // decoded: in the fallback buffer
  uint32_t stride = 0, count = 0;
  const char* mode = nullptr;  // meshopt mode; nullptr: stored as it is
  int target = 0;              // 34962 vertices, 34963 indices, 0 other
};

struct Box {
  float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  void Add(const float* p) {
    for (int c = 0; c < 3; ++c) {
      lo[c] = std::min(lo[c], p[c]);
      hi[c] = std::max(hi[c], p[c]);
    }
  }
  std::string Json() const {
    const bool empty = !(lo[0] <= hi[0]);
    std::string s = "\"min\":[";
    for (int c = 0; c < 3; ++c) s += (c ? "," : "") + LateFloat(empty ? 0.f : lo[c]);
    s += "],\"max\":[";
    for (int c = 0; c < 3; ++c) s += (c ? "," : "") + LateFloat(empty ? 0.f : hi[c]);
    return s + "]";
  }
};

class GltfWriter {
 public:
  GltfWriter(FrameReader& reader, const WriteOptions& options, std::string path, bool binary,
             std::string bin_uri)
      : reader_(reader),
        options_(options),
        path_(std::move(path)),
        binary_(binary),
        bin_uri_(std::move(bin_uri)) {}

  Status Write(AtomicFile& main, AtomicFile* bin) {
    MCW_RETURN_IF_ERROR(Prepare());
    AtomicFile& data = binary_ ? main : *bin;
    if (binary_) MCW_RETURN_IF_ERROR(WriteGlbHead(main));
    MCW_RETURN_IF_ERROR(WriteData(data));
    return binary_ ? RewriteGlbHead(main) : WriteGltfJson(main);
  }

 private:
  Status Prepare() {
    const uint32_t V = reader_.vertex_count(), F = reader_.frame_count();
    if (!reader_.has_mesh())
      return InvalidArgumentError(reader_.path() + ": glTF output needs a mesh (faces)");
    if (F == 0) return InvalidArgumentError(reader_.path() + ": no frames to write");
    if (F > kMaxGltfFrames)
      return InvalidArgumentError(reader_.path() + ": glTF output holds at most " +
                                  std::to_string(kMaxGltfFrames) + " frames (this has " +
                                  std::to_string(F) + "; decode a range with --frames)");
    layout_ = PlanLayout(reader_.mesh(), reader_.attributes());
    if (layout_.source.size() > (size_t(1) << 31) / 12)
      return InvalidArgumentError(reader_.path() + ": too many vertices");
    frame0_.resize(size_t(V) * 3);
    MCW_RETURN_IF_ERROR(reader_.ReadFrames(0, 1, frame0_.data()));
    fps_ = reader_.info().frame_rate > 0 ? reader_.info().frame_rate : 30;
    // The views in the order their bytes are written.
    const uint32_t Vo = static_cast<uint32_t>(layout_.source.size());
    const bool mo = options_.meshopt;
    auto add = [&](uint64_t bytes, uint32_t stride, uint32_t count, const char* mode, int target) {
      views_.push_back({0, bytes, 0, bytes, stride, count, mo ? mode : nullptr, target});
      return static_cast<int>(views_.size() - 1);
    };
    v_pos_ = add(uint64_t(Vo) * 12, 12, Vo, "ATTRIBUTES", 34962);
    if (layout_.has_normal) v_normal_ = add(uint64_t(Vo) * 12, 12, Vo, "ATTRIBUTES", 34962);
    if (layout_.has_uv) v_uv_ = add(uint64_t(Vo) * 8, 8, Vo, "ATTRIBUTES", 34962);
    v_idx_ = add(uint64_t(layout_.indices.size()) * 4, 4,
                 static_cast<uint32_t>(layout_.indices.size()), "TRIANGLES", 34963);
    v_target0_ = static_cast<int>(views_.size());
    for (uint32_t k = 1; k < F; ++k) add(uint64_t(Vo) * 12, 12, Vo, "ATTRIBUTES", 34962);
    targets_.resize(F - 1);
    if (F > 1) {
      v_times_ = add(uint64_t(F) * 4, 0, F, nullptr, 0);
      v_sparse_idx_ = add(uint64_t(F - 1) * 4, 0, F - 1, nullptr, 0);
      v_sparse_val_ = add(uint64_t(F - 1) * 4, 0, F - 1, nullptr, 0);
    }
    // Where a meshopt view decodes to in the fallback buffer (known now);
    // where a view's bytes are in the BIN data is set as they are written.
    uint64_t raw = 0;
    for (View& v : views_) {
      if (!v.mode) continue;
      v.raw_offset = raw;
      raw += (v.raw_length + 3) / 4 * 4;
    }
    fallback_bytes_ = raw;
    return Status::Ok();
  }

  // The whole glTF JSON. Every number that is known only after the data is
  // written comes in fixed width, so the text has one length throughout.
  std::string Json() const {
    const uint32_t F = reader_.frame_count();
    const bool mo = options_.meshopt;
    std::string j = "{\"asset\":{\"version\":\"2.0\",\"generator\":\"mcw\"}";
    if (mo)
      j += ",\"extensionsUsed\":[\"EXT_meshopt_compression\"],\"extensionsRequired\":[\"EXT_"
           "meshopt_compression\"]";
    j += ",\"scene\":0,\"scenes\":[{\"nodes\":[0]}]";
    j += ",\"nodes\":[{\"name\":" + JsonQuoted(StripExtension(BaseName(reader_.path()))) +
         ",\"mesh\":0}]";
    // Buffers: 0 the BIN data (the .glb's chunk or the .bin), 1 the meshopt fallback.
    j += ",\"buffers\":[{\"byteLength\":" + LateInt(bin_bytes_);
    if (!binary_) j += ",\"uri\":" + JsonQuoted(bin_uri_);
    j += "}";
    if (mo) {
      j += ",{\"byteLength\":" + std::to_string(std::max<uint64_t>(1, fallback_bytes_)) +
           ",\"extensions\":{\"EXT_meshopt_compression\":{\"fallback\":true}}}";
    }
    j += "]";
    j += ",\"bufferViews\":[";
    for (size_t i = 0; i < views_.size(); ++i) {
      const View& v = views_[i];
      j += i ? ",{" : "{";
      if (v.mode) {
        j += "\"buffer\":1,\"byteOffset\":" + std::to_string(v.raw_offset) +
             ",\"byteLength\":" + std::to_string(v.raw_length);
        if (v.target == 34962) j += ",\"byteStride\":" + std::to_string(v.stride);
        j += ",\"extensions\":{\"EXT_meshopt_compression\":{\"buffer\":0,\"byteOffset\":" +
             LateInt(v.offset) + ",\"byteLength\":" + LateInt(v.length) +
             ",\"byteStride\":" + std::to_string(v.stride) +
             ",\"count\":" + std::to_string(v.count) + ",\"mode\":\"" + v.mode + "\"}}";
      } else {
        j += "\"buffer\":0,\"byteOffset\":" + LateInt(v.offset) +
             ",\"byteLength\":" + std::to_string(v.length);
      }
      if (v.target) j += ",\"target\":" + std::to_string(v.target);
      j += "}";
    }
    j += "]";
    // Accessors: base POSITION, NORMAL, TEXCOORD_0, one index accessor per
    // primitive, the targets, the key times, the weights.
    const uint32_t Vo = static_cast<uint32_t>(layout_.source.size());
    std::vector<std::string> acc;
    auto vec = [&](int view, const char* type, const std::string& extra) {
      acc.push_back("{\"bufferView\":" + std::to_string(view) +
                    ",\"componentType\":5126,\"count\":" + std::to_string(Vo) + ",\"type\":\"" +
                    type + "\"" + extra + "}");
      return static_cast<int>(acc.size() - 1);
    };
    const int a_pos = vec(v_pos_, "VEC3", "," + base_.Json());
    const int a_normal = layout_.has_normal ? vec(v_normal_, "VEC3", "") : -1;
    const int a_uv = layout_.has_uv ? vec(v_uv_, "VEC2", "") : -1;
    std::vector<int> a_idx;
    for (const Layout::Part& p : layout_.parts) {
      acc.push_back("{\"bufferView\":" + std::to_string(v_idx_) +
                    ",\"byteOffset\":" + std::to_string(uint64_t(p.first_index) * 4) +
                    ",\"componentType\":5125,\"count\":" + std::to_string(p.count) +
                    ",\"type\":\"SCALAR\"}");
      a_idx.push_back(static_cast<int>(acc.size() - 1));
    }
    const int a_target0 = static_cast<int>(acc.size());
    for (uint32_t k = 1; k < F; ++k)
      vec(v_target0_ + int(k) - 1, "VEC3", "," + targets_[k - 1].Json());
    int a_times = -1, a_weights = -1;
    if (F > 1) {
      char t[64];
      std::snprintf(t, sizeof t, "%.9g", double(float((F - 1) / fps_)));
      acc.push_back("{\"bufferView\":" + std::to_string(v_times_) +
                    ",\"componentType\":5126,\"count\":" + std::to_string(F) +
                    ",\"type\":\"SCALAR\",\"min\":[0],\"max\":[" + t + "]}");
      a_times = static_cast<int>(acc.size() - 1);
      acc.push_back("{\"componentType\":5126,\"count\":" + std::to_string(uint64_t(F) * (F - 1)) +
                    ",\"type\":\"SCALAR\",\"sparse\":{\"count\":" + std::to_string(F - 1) +
                    ",\"indices\":{\"bufferView\":" + std::to_string(v_sparse_idx_) +
                    ",\"componentType\":5125},\"values\":{\"bufferView\":" +
                    std::to_string(v_sparse_val_) + "}}}");
      a_weights = static_cast<int>(acc.size() - 1);
    }
    j += ",\"accessors\":[";
    for (size_t i = 0; i < acc.size(); ++i) j += (i ? "," : "") + acc[i];
    j += "]";
    if (!layout_.materials.empty()) {
      j += ",\"materials\":[";
      for (size_t i = 0; i < layout_.materials.size(); ++i)
        j += std::string(i ? "," : "") + "{\"name\":" + JsonQuoted(layout_.materials[i]) + "}";
      j += "]";
    }
    // The mesh: one primitive per part, each with every target.
    std::string attrs = "\"POSITION\":" + std::to_string(a_pos);
    if (a_normal >= 0) attrs += ",\"NORMAL\":" + std::to_string(a_normal);
    if (a_uv >= 0) attrs += ",\"TEXCOORD_0\":" + std::to_string(a_uv);
    std::string targets;
    for (uint32_t k = 1; k < F; ++k)
      targets += std::string(k > 1 ? "," : "") +
                 "{\"POSITION\":" + std::to_string(a_target0 + int(k) - 1) + "}";
    j += ",\"meshes\":[{\"primitives\":[";
    for (size_t i = 0; i < layout_.parts.size(); ++i) {
      j += std::string(i ? "," : "") + "{\"attributes\":{" + attrs +
           "},\"indices\":" + std::to_string(a_idx[i]) + ",\"mode\":4";
      if (layout_.parts[i].material >= 0)
        j += ",\"material\":" + std::to_string(layout_.parts[i].material);
      if (F > 1) j += ",\"targets\":[" + targets + "]";
      j += "}";
    }
    j += "]";
    if (F > 1) {
      j += ",\"weights\":[";
      for (uint32_t k = 1; k < F; ++k) j += k > 1 ? ",0" : "0";
      j += "]";
    }
    j += "}]";
    if (F > 1) {
      j +=
          ",\"animations\":[{\"name\":\"mcw\",\"samplers\":[{\"input\":" + std::to_string(a_times) +
          ",\"output\":" + std::to_string(a_weights) +
          ",\"interpolation\":\"LINEAR\"}],\"channels\":[{\"sampler\":0,\"target\":{\"node\":0,"
          "\"path\":\"weights\"}}]}]";
    }
    j += "}";
    return j;
  }

  static std::string Padded(std::string s, char pad) {
    while (s.size() % 4) s += pad;
    return s;
  }

  static void Put32(std::string* s, uint32_t v) {
    for (int i = 0; i < 4; ++i) s->push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
  }

  // The 12-byte header, the JSON chunk and the BIN chunk's header, as they stand now.
  std::string GlbHead() const {
    const std::string json = Padded(Json(), ' ');
    std::string h = "glTF";
    Put32(&h, 2);
    Put32(&h, static_cast<uint32_t>(
                  std::min<uint64_t>(0xFFFFFFFFu, 12 + 8 + json.size() + 8 + bin_bytes_)));
    Put32(&h, static_cast<uint32_t>(json.size()));
    h += "JSON" + json;
    Put32(&h, static_cast<uint32_t>(bin_bytes_));
    h += std::string("BIN\0", 4);
    return h;
  }

  Status WriteGlbHead(AtomicFile& out) {
    const std::string h = GlbHead();
    head_bytes_ = h.size();
    return out.Write(h.data(), h.size());
  }

  Status RewriteGlbHead(AtomicFile& out) {
    if (12 + 8 + 8 + uint64_t(Padded(Json(), ' ').size()) + bin_bytes_ > 0xFFFFFFFFu)
      return InvalidArgumentError(path_ +
                                  ": a .glb holds at most 4 GiB (write a .gltf with its .bin)");
    const std::string h = GlbHead();
    if (h.size() != head_bytes_) return InternalError("glTF writer: the JSON changed length");
    return out.Overwrite(0, h.data(), h.size());
  }

  Status WriteGltfJson(AtomicFile& out) {
    const std::string j = Json();
    return out.Write(j.data(), j.size());
  }

  // Writes one view's bytes (compressed when it has a meshopt mode), padded to 4.
  Status Emit(AtomicFile& out, int view, const void* data) {
    View& v = views_[view];
    const unsigned char* p = static_cast<const unsigned char*>(data);
    std::vector<unsigned char> enc;
    size_t n = v.raw_length;
    if (v.mode) {
      if (v.target == 34963) {
        enc.resize(meshopt_encodeIndexBufferBound(v.count, layout_.source.size()));
        n = meshopt_encodeIndexBuffer(enc.data(), enc.size(),
                                      reinterpret_cast<const unsigned int*>(data), v.count);
      } else {
        enc.resize(meshopt_encodeVertexBufferBound(v.count, v.stride));
        n = meshopt_encodeVertexBuffer(enc.data(), enc.size(), data, v.count, v.stride);
      }
      if (n == 0 && v.count > 0) return InternalError(path_ + ": meshopt could not encode a view");
      p = enc.data();
      v.length = n;
    }
    v.offset = bin_bytes_;
    MCW_RETURN_IF_ERROR(out.Write(p, n));
    static const char kZeros[4] = {0, 0, 0, 0};
    const size_t pad = (4 - n % 4) % 4;
    MCW_RETURN_IF_ERROR(out.Write(kZeros, pad));
    bin_bytes_ += n + pad;
    return Status::Ok();
  }

  Status WriteData(AtomicFile& out) {
    const uint32_t F = reader_.frame_count();
    const size_t Vo = layout_.source.size();
    std::vector<float> buf(Vo * 3);
    for (size_t o = 0; o < Vo; ++o) {
      std::memcpy(&buf[3 * o], &frame0_[3 * size_t(layout_.source[o])], 12);
      base_.Add(&buf[3 * o]);
    }
    MCW_RETURN_IF_ERROR(Emit(out, v_pos_, buf.data()));
    const MeshAttributes& a = reader_.attributes();
    if (layout_.has_normal) {
      for (size_t o = 0; o < Vo; ++o) {
        const uint32_t n = layout_.normal[o];
        for (int c = 0; c < 3; ++c)
          buf[3 * o + c] = n != MeshAttributes::kNone && 3 * size_t(n) + 2 < a.normals.size()
                               ? a.normals[3 * size_t(n) + c]
                               : 0.f;
      }
      MCW_RETURN_IF_ERROR(Emit(out, v_normal_, buf.data()));
    }
    if (layout_.has_uv) {
      for (size_t o = 0; o < Vo; ++o) {
        const uint32_t t = layout_.uv[o];
        for (int c = 0; c < 2; ++c)
          buf[2 * o + c] = t != MeshAttributes::kNone && 2 * size_t(t) + 1 < a.uvs.size()
                               ? a.uvs[2 * size_t(t) + c]
                               : 0.f;
      }
      MCW_RETURN_IF_ERROR(Emit(out, v_uv_, buf.data()));
    }
    MCW_RETURN_IF_ERROR(Emit(out, v_idx_, layout_.indices.data()));
    if (F == 1) return Status::Ok();
    MCW_RETURN_IF_ERROR(WriteTargets(out, &buf));
    // Key k at k / fps: the weights are one-hot at target k-1 (sparse).
    std::vector<float> times(F);
    for (uint32_t k = 0; k < F; ++k) times[k] = static_cast<float>(k / fps_);
    MCW_RETURN_IF_ERROR(Emit(out, v_times_, times.data()));
    std::vector<uint32_t> idx(F - 1);
    for (uint32_t k = 1; k < F; ++k) idx[k - 1] = k * (F - 1) + (k - 1);
    MCW_RETURN_IF_ERROR(Emit(out, v_sparse_idx_, idx.data()));
    std::vector<float> ones(F - 1, 1.f);
    return Emit(out, v_sparse_val_, ones.data());
  }

  // Frames 1 .. F-1, read in chunks, each written as its target (frame - frame 0).
  Status WriteTargets(AtomicFile& out, std::vector<float>* delta) {
    const uint32_t V = reader_.vertex_count(), F = reader_.frame_count();
    const size_t Vo = layout_.source.size();
    const uint32_t chunk = std::min(StreamChunkFrames(reader_, options_.frames_per_read), F);
    auto page = PageBuffer::Allocate(size_t(chunk) * V * 3 * sizeof(float));
    if (!page.ok())
      return Status(page.status().code(), reader_.path() + ": " + page.status().message());
    float* frames = static_cast<float*>(page->data());
    for (uint32_t f = 1; f < F; f += chunk) {
      const uint32_t n = std::min(chunk, F - f);
      MCW_RETURN_IF_ERROR(reader_.ReadFrames(f, n, frames));
      for (uint32_t i = 0; i < n; ++i) {
        const float* frame = frames + size_t(i) * V * 3;
        Box& box = targets_[f + i - 1];
        for (size_t o = 0; o < Vo; ++o) {
          const size_t s = 3 * size_t(layout_.source[o]);
          for (int c = 0; c < 3; ++c) (*delta)[3 * o + c] = frame[s + c] - frame0_[s + c];
          box.Add(&(*delta)[3 * o]);
        }
        MCW_RETURN_IF_ERROR(Emit(out, v_target0_ + int(f + i) - 1, delta->data()));
      }
    }
    return Status::Ok();
  }

 private:
  FrameReader& reader_;
  const WriteOptions& options_;
  const std::string path_;  // the output
  const bool binary_;
  const std::string bin_uri_;
  Layout layout_;
  std::vector<float> frame0_;
  double fps_ = 30;
  std::vector<View> views_;
  int v_pos_ = -1, v_normal_ = -1, v_uv_ = -1, v_idx_ = -1, v_target0_ = -1, v_times_ = -1,
      v_sparse_idx_ = -1, v_sparse_val_ = -1;
  Box base_;
  std::vector<Box> targets_;
  uint64_t bin_bytes_ = 0, fallback_bytes_ = 0, head_bytes_ = 0;
};

}  // namespace

Status WriteGltf(FrameReader& reader, const std::string& path, const WriteOptions& options) {
  const bool binary = Extension(path) == ".glb";
  const std::string bin_path = StripExtension(path) + ".bin";
  GltfWriter writer(reader, options, path, binary, BaseName(bin_path));
  MCW_ASSIGN_OR_RETURN(AtomicFile out, AtomicFile::Create(path, options.overwrite));
  if (binary) {
    MCW_RETURN_IF_ERROR(writer.Write(out, nullptr));
    return out.Commit();
  }
  MCW_ASSIGN_OR_RETURN(AtomicFile bin, AtomicFile::Create(bin_path, options.overwrite));
  MCW_RETURN_IF_ERROR(writer.Write(out, &bin));
  MCW_RETURN_IF_ERROR(bin.Commit());
  return out.Commit();
}

}  // namespace mcw
