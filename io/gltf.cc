// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// glTF 2.0 (.glb / .gltf) baked into a vertex sequence.
//
// One animation clip is sampled at a fixed frame rate: frame k is the pose at
// t = k / fps, for k = 0 .. floor(t_end * fps), t_end the clip's last key
// (within one float32 step: the last key's pose is always a frame).
// At each time the evaluation follows the glTF 2.0 specification:
//   - every animated node gets its translation / rotation / scale / morph
//     weights from its channels (LINEAR: lerp, rotations slerp; STEP: the
//     previous key; CUBICSPLINE: cubic Hermite with the stored tangents
//     scaled by the key interval, rotations renormalised), clamped outside
//     the keys;
//   - a node's global matrix is parent * T * R * S (or its fixed matrix);
//   - morph targets: p = p0 + sum_i w_i * dP_i;
//   - skinning: p' = sum_j w_j * (G(joint_j) * IBM_j) * p, with each vertex's
//     weights divided by their sum as three.js does (some exporters write
//     weights that do not sum to one); an unskinned primitive is placed by its
//     node's global matrix.
// All triangle primitives of all mesh nodes of the scene are merged into one
// mesh, in node then primitive order. With `weld`, vertices whose position is
// bit-identical in every frame (seam duplicates split for UVs or normals)
// become one vertex; faces are renumbered to the first of each group, and
// triangles left with a repeated corner (degenerate in every frame) dropped.
#include <tiny_gltf.h>

#include <nlohmann/json.hpp>

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <unordered_map>

#include "io/file.h"
#include "io/gltf_compressed.h"
#include "io/reader_base.h"

namespace mcw {
namespace {

// A bake of more frames x vertices than this is refused (README, Inputs).
constexpr uint64_t kMaxBakeVertexFrames = uint64_t(1) << 31;

using Eigen::Matrix4d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

enum class Path { kTranslation, kRotation, kScale, kWeights };
enum class Interp { kLinear, kStep, kCubic };

struct Channel {
  int node = -1;
  Path path = Path::kTranslation;
  Interp interp = Interp::kLinear;
  std::vector<float> times;
  std::vector<float> values;  // keys * (cubic ? 3 : 1) * comps
  int comps = 0;
};

struct NodePose {
  Vector3d t{0, 0, 0};
  Quaterniond r{1, 0, 0, 0};
  Vector3d s{1, 1, 1};
  std::vector<double> weights;
};

struct Primitive {
  int node = -1;
  int skin = -1;
  uint32_t count = 0;                      // vertices
  std::vector<float> positions;            // count * 3
  std::vector<std::vector<float>> morphs;  // per target: count * 3 (zeros where absent)
  int influences = 0;                      // joints per vertex (4 per JOINTS_n set)
  std::vector<uint32_t> joints;            // count * influences, indices into the skin's joints
  std::vector<float> weights;              // count * influences, normalised per vertex
};

int ComponentCount(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR:
      return 1;
    case TINYGLTF_TYPE_VEC2:
      return 2;
    case TINYGLTF_TYPE_VEC3:
      return 3;
    case TINYGLTF_TYPE_VEC4:
      return 4;
    case TINYGLTF_TYPE_MAT2:
      return 4;
    case TINYGLTF_TYPE_MAT3:
      return 9;
    case TINYGLTF_TYPE_MAT4:
      return 16;
  }
  return 0;
}

int ComponentBytes(int ct) {
  switch (ct) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return 4;
  }
  return 0;
}

// One component as a double; normalised integers map to [0,1] or [-1,1] as the spec says.
double LoadComponent(const unsigned char* p, int ct, bool normalized) {
  switch (ct) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      int8_t v;
      std::memcpy(&v, p, 1);
      return normalized ? std::max(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return normalized ? p[0] / 255.0 : p[0];
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? std::max(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? v / 65535.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
  return 0;
}

// Frames of a clip whose last key is at t_end seconds, sampled at fps from 0:
// floor(t_end * fps) + 1, where t_end, a float32, stands for any time within
// one float32 step of it. A key meant to fall on a frame (284 / 30 s stored
// as 9.4666662 s) thus still gets that frame: its last pose is always baked
// (the sample after the last key clamps to it).
double FramesForClip(double t_end, double fps) {
  const float stored = static_cast<float>(t_end);
  const double step = double(std::nextafter(stored, INFINITY)) - double(stored);
  return std::floor(t_end * fps + step * fps + 1e-9) + 1;
}

class GltfReader final : public BasicReader {
 public:
  Status Open(const std::string& path, const OpenOptions& options) {
    path_ = path;
    fps_ = options.fps;
    if (!(fps_ > 0) || fps_ > 10000)
      return InvalidArgumentError(path + ": --fps must be in (0, 10000]");
    MCW_RETURN_IF_ERROR(Load(path));
    MCW_RETURN_IF_ERROR(PrepareScene());
    max_frames_ = options.max_bake_frames;
    MCW_RETURN_IF_ERROR(PrepareClip(options.clip, options.clip_index));
    info_.format = SourceFormat::kGltf;
    info_.frame_rate = fps_;
    raw_vertices_ = vertex_count_;
    has_mesh_ = true;
    if (options.weld) MCW_RETURN_IF_ERROR(Weld());
    BuildAttributes();
    return ValidateMesh(mesh_, path);
  }

  // Lists what the file holds (no scene is prepared, nothing baked).
  Status Inspect(const std::string& path, double fps, GltfContents* out) {
    path_ = path;
    if (!(fps > 0) || fps > 10000)
      return InvalidArgumentError(path + ": --fps must be in (0, 10000]");
    MCW_RETURN_IF_ERROR(Load(path));
    out->binary = Extension(path) == ".glb";
    out->generator = model_.asset.generator;
    out->default_scene = model_.defaultScene;
    out->fps = fps;
    out->extensions_used = model_.extensionsUsed;
    out->extensions_required = model_.extensionsRequired;
    for (const tinygltf::Scene& sc : model_.scenes)
      out->scenes.push_back({sc.name, uint32_t(sc.nodes.size())});
    for (const tinygltf::Mesh& m : model_.meshes) out->meshes.push_back(DescribeMesh(m));
    for (const tinygltf::Skin& sk : model_.skins)
      out->skins.push_back({sk.name, uint32_t(sk.joints.size())});
    for (const tinygltf::Animation& anim : model_.animations) {
      GltfContents::Clip c;
      c.name = anim.name;
      double t1 = 0;
      MCW_RETURN_IF_ERROR(ClipEnd(anim, &t1, &c.channels));
      c.duration_seconds = t1;
      c.frames = c.channels
                     ? static_cast<uint32_t>(std::min<double>(FramesForClip(t1, fps), 0xFFFFFFFFu))
                     : 1;
      out->clips.push_back(std::move(c));
    }
    return Status::Ok();
  }

  Status ReadFrames(uint32_t first, uint32_t count, float* out) override {
    MCW_RETURN_IF_ERROR(CheckRange(first, count));
    std::vector<float> raw(size_t(raw_vertices_) * 3);
    for (uint32_t f = 0; f < count; ++f) {
      float* dst = out + size_t(f) * vertex_count_ * 3;
      if (keep_.empty()) {
        BakeFrame(first + f, dst);
      } else {
        BakeFrame(first + f, raw.data());
        for (uint32_t v = 0; v < vertex_count_; ++v)
          std::memcpy(dst + 3 * v, &raw[3 * size_t(keep_[v])], 12);
      }
    }
    return CheckFinite(path_, first, vertex_count_, out, count);
  }

 private:
  Status Bad(const std::string& what) const {
    return BadInputError(path_ + ": unreadable glTF: " + what);
  }

  Status Load(const std::string& path) {
    if (!PathExists(path)) return BadInputError(path + ": no such file");
    const bool glb = Extension(path) == ".glb";
    MCW_ASSIGN_OR_RETURN(std::string bytes, ReadFileToString(path));
    // Positions are all that is needed: images are never read, and external
    // buffers only when an accessor uses them (the JSON is rewritten so that
    // tinygltf loads neither; a 3 GB texture beside a small mesh costs nothing).
    std::string json_text = glb ? GlbJson(bytes) : bytes;
    bool changed = false;
    CompressedParts compressed;
    if (!json_text.empty()) {
      try {
        nlohmann::json doc = nlohmann::json::parse(json_text, nullptr, /*allow_exceptions=*/false);
        if (!doc.is_discarded() && doc.is_object()) {
          changed = StashCompressed(&doc, &compressed);
          changed = SkipUnneededFiles(&doc, compressed) || changed;
          if (changed)
            json_text = doc.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
        }
      } catch (const std::exception&) {
        changed = false;  // tinygltf reads the file as it is and says what is wrong
      }
      if (!changed && !glb) json_text.clear();
    }
    if (changed && glb) bytes = WithGlbJson(bytes, json_text);
    tinygltf::TinyGLTF loader;
    // No texture is decoded either (embedded images are passed over as they are).
    loader.SetImageLoader([](tinygltf::Image*, const int, std::string*, std::string*, int, int,
                             const unsigned char*, int, void*) { return true; },
                          nullptr);
    std::string err, warn;
    bool ok = false;
    const std::string base = DirName(path);
    try {
      if (glb) {
        ok = loader.LoadBinaryFromMemory(&model_, &err, &warn,
                                         reinterpret_cast<const unsigned char*>(bytes.data()),
                                         static_cast<unsigned int>(bytes.size()), base);
      } else {
        const std::string& text = changed ? json_text : bytes;
        ok = loader.LoadASCIIFromString(&model_, &err, &warn, text.data(),
                                        static_cast<unsigned int>(text.size()), base);
      }
    } catch (const std::exception& e) {
      err = e.what();
      ok = false;
    } catch (...) {
      err = "parser failure";
      ok = false;
    }
    if (!ok) {
      while (!err.empty() && (err.back() == '\n' || err.back() == '\r')) err.pop_back();
      std::replace(err.begin(), err.end(), '\n', ' ');
      return Bad(err.empty() ? "cannot parse" : err);
    }
    // Draco primitives and meshopt views become plain accessors and views.
    return DecodeCompressed(compressed, path_, &model_);
  }

  // The JSON chunk of a .glb ("" when the container is malformed: tinygltf
  // then says what is wrong).
  static std::string GlbJson(const std::string& b) {
    if (b.size() < 20 || b.compare(0, 4, "glTF") != 0) return "";
    uint32_t len = 0, type = 0;
    std::memcpy(&len, b.data() + 12, 4);
    std::memcpy(&type, b.data() + 16, 4);
    if (type != 0x4E4F534Au || len > b.size() - 20) return "";
    return b.substr(20, len);
  }

  // The .glb with its JSON chunk replaced (padded with spaces to 4 bytes).
  static std::string WithGlbJson(const std::string& b, std::string json) {
    uint32_t old_len = 0;
    std::memcpy(&old_len, b.data() + 12, 4);
    while (json.size() % 4) json += ' ';
    std::string out = b.substr(0, 12);
    const uint32_t len = static_cast<uint32_t>(json.size()), type = 0x4E4F534Au;
    out.append(reinterpret_cast<const char*>(&len), 4)
        .append(reinterpret_cast<const char*>(&type), 4) += json;
    out += b.substr(20 + size_t(old_len));
    const uint32_t total = static_cast<uint32_t>(out.size());
    std::memcpy(out.data() + 8, &total, 4);
    return out;
  }

  // Points every image at a one-byte data URI (no file read, no buffer
  // slice) and every external buffer that no accessor (nor compressed
  // geometry) uses at a one-byte data URI. Returns whether anything changed.
  static bool SkipUnneededFiles(nlohmann::json* doc, const CompressedParts& compressed) {
    static const char* kTinyImage = "data:image/png;base64,AA==";
    static const char* kTinyBuffer = "data:application/octet-stream;base64,AA==";
    auto external = [](const nlohmann::json& o) {
      auto it = o.find("uri");
      return it != o.end() && it->is_string() &&
             it->get_ref<const std::string&>().rfind("data:", 0) != 0;
    };
    bool changed = false;
    if (auto images = doc->find("images"); images != doc->end() && images->is_array()) {
      for (nlohmann::json& im : *images) {
        if (!im.is_object() || (!external(im) && !im.contains("bufferView"))) continue;
        im.erase("bufferView");
        im.erase("mimeType");
        im["uri"] = kTinyImage;
        changed = true;
      }
    }
    auto buffers = doc->find("buffers");
    if (buffers == doc->end() || !buffers->is_array()) return changed;
    std::vector<char> used(buffers->size(), 0);
    auto views = doc->find("bufferViews");
    auto use_view = [&](const nlohmann::json& v) {
      if (!v.is_number_integer() || views == doc->end() || !views->is_array()) return;
      const int64_t i = v.get<int64_t>();
      if (i < 0 || size_t(i) >= views->size()) return;
      const nlohmann::json& bv = (*views)[size_t(i)];
      if (!bv.is_object() || !bv.contains("buffer") || !bv["buffer"].is_number_integer()) return;
      const int64_t b = bv["buffer"].get<int64_t>();
      if (b >= 0 && size_t(b) < used.size()) used[size_t(b)] = 1;
    };
    if (auto acc = doc->find("accessors"); acc != doc->end() && acc->is_array()) {
      for (const nlohmann::json& a : *acc) {
        if (!a.is_object()) continue;
        if (a.contains("bufferView")) use_view(a["bufferView"]);
        if (a.contains("sparse") && a["sparse"].is_object()) {
          const nlohmann::json& sp = a["sparse"];
          for (const char* part : {"indices", "values"})
            if (sp.contains(part) && sp[part].is_object() && sp[part].contains("bufferView"))
              use_view(sp[part]["bufferView"]);
        }
      }
    }
    // Compressed geometry: the views Draco reads, the buffers meshopt reads.
    for (int v : CompressedSourceViews(compressed)) use_view(nlohmann::json(v));
    for (int b : CompressedSourceBuffers(compressed))
      if (b >= 0 && size_t(b) < used.size()) used[size_t(b)] = 1;
    for (size_t b = 0; b < buffers->size(); ++b) {
      nlohmann::json& buf = (*buffers)[b];
      if (used[b] || !buf.is_object() || !external(buf)) continue;
      buf["uri"] = kTinyBuffer;
      buf["byteLength"] = 1;
      changed = true;
    }
    return changed;
  }

  // Reads accessor `index` as doubles, `comps` per element.
  Status ReadAccessor(int index, int want_comps, std::vector<double>* out, size_t* count) const {
    if (index < 0 || size_t(index) >= model_.accessors.size())
      return Bad("accessor " + std::to_string(index) + " does not exist");
    const tinygltf::Accessor& a = model_.accessors[index];
    const int comps = ComponentCount(a.type);
    const int cbytes = ComponentBytes(a.componentType);
    const std::string name = "accessor " + std::to_string(index);
    if (comps == 0 || cbytes == 0) return Bad(name + ": unknown type");
    if (want_comps > 0 && comps != want_comps)
      return Bad(name + ": has " + std::to_string(comps) + " components, expected " +
                 std::to_string(want_comps));
    if (a.count > (size_t(1) << 28)) return Bad(name + ": too many elements");
    out->assign(a.count * comps, 0.0);
    *count = a.count;
    if (a.bufferView >= 0) {
      MCW_RETURN_IF_ERROR(ReadView(a.bufferView, a.byteOffset, a.count, comps, a.componentType,
                                   a.normalized, name, out->data(), nullptr));
    }
    if (a.sparse.isSparse) {
      const size_t n = static_cast<size_t>(std::max(a.sparse.count, 0));
      std::vector<double> idx(n), vals(n * comps);
      MCW_RETURN_IF_ERROR(ReadView(a.sparse.indices.bufferView, a.sparse.indices.byteOffset, n, 1,
                                   a.sparse.indices.componentType, false, name + " sparse indices",
                                   idx.data(), nullptr));
      MCW_RETURN_IF_ERROR(ReadView(a.sparse.values.bufferView, a.sparse.values.byteOffset, n, comps,
                                   a.componentType, a.normalized, name + " sparse values",
                                   vals.data(), nullptr));
      for (size_t i = 0; i < n; ++i) {
        if (idx[i] < 0 || idx[i] >= double(a.count))
          return Bad(name + ": sparse index out of range");
        std::copy(vals.begin() + i * comps, vals.begin() + (i + 1) * comps,
                  out->begin() + size_t(idx[i]) * comps);
      }
    }
    return Status::Ok();
  }

  Status ReadView(int view, size_t offset, size_t count, int comps, int ct, bool normalized,
                  const std::string& name, double* out, const void*) const {
    if (view < 0 || size_t(view) >= model_.bufferViews.size())
      return Bad(name + ": bad bufferView");
    const tinygltf::BufferView& bv = model_.bufferViews[view];
    if (bv.buffer < 0 || size_t(bv.buffer) >= model_.buffers.size())
      return Bad(name + ": bad buffer");
    const std::vector<unsigned char>& data = model_.buffers[bv.buffer].data;
    const int cbytes = ComponentBytes(ct);
    if (cbytes == 0) return Bad(name + ": unknown component type");
    const size_t elem = size_t(cbytes) * comps;
    const size_t stride = bv.byteStride ? bv.byteStride : elem;
    if (count == 0) return Status::Ok();
    const size_t need = offset + (count - 1) * stride + elem;
    if (bv.byteOffset > data.size() || bv.byteLength > data.size() - bv.byteOffset ||
        need > bv.byteLength) {
      return Bad(name + ": data runs past its buffer");
    }
    const unsigned char* base = data.data() + bv.byteOffset + offset;
    for (size_t i = 0; i < count; ++i) {
      for (int c = 0; c < comps; ++c)
        out[i * comps + c] = LoadComponent(base + i * stride + c * cbytes, ct, normalized);
    }
    return Status::Ok();
  }

  Status PrepareScene() {
    const size_t N = model_.nodes.size();
    parent_.assign(N, -1);
    for (size_t n = 0; n < N; ++n) {
      for (int c : model_.nodes[n].children) {
        if (c < 0 || size_t(c) >= N || parent_[c] != -1 || size_t(c) == n)
          return Bad("node tree is not a tree");
        parent_[c] = static_cast<int>(n);
      }
    }
    // Reject cycles: with one parent per node, a node in (or under) a cycle
    // is one no walk down from the roots reaches. Linear, no recursion (a
    // chain of 200,000 nested nodes is as cheap as 200,000 roots).
    {
      std::vector<char> reached(N, 0);
      std::vector<int> stack;
      for (size_t n = 0; n < N; ++n)
        if (parent_[n] == -1) stack.push_back(static_cast<int>(n));
      while (!stack.empty()) {
        const int n = stack.back();
        stack.pop_back();
        reached[n] = 1;
        for (int c : model_.nodes[n].children) stack.push_back(c);
      }
      for (size_t n = 0; n < N; ++n)
        if (!reached[n]) return Bad("node tree has a cycle");
    }
    std::vector<int> roots;
    int scene = model_.defaultScene >= 0 ? model_.defaultScene : (model_.scenes.empty() ? -1 : 0);
    if (scene >= 0) {
      if (size_t(scene) >= model_.scenes.size()) return Bad("default scene does not exist");
      roots = model_.scenes[scene].nodes;
    } else {
      for (size_t n = 0; n < N; ++n)
        if (parent_[n] == -1) roots.push_back(static_cast<int>(n));
    }
    rest_.resize(N);
    for (size_t n = 0; n < N; ++n) {
      const tinygltf::Node& node = model_.nodes[n];
      NodePose& p = rest_[n];
      if (node.translation.size() == 3)
        p.t = Vector3d(node.translation[0], node.translation[1], node.translation[2]);
      if (node.rotation.size() == 4)
        p.r = Quaterniond(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2])
                  .normalized();
      if (node.scale.size() == 3) p.s = Vector3d(node.scale[0], node.scale[1], node.scale[2]);
      if (node.mesh >= 0 && size_t(node.mesh) < model_.meshes.size())
        p.weights = model_.meshes[node.mesh].weights;
      if (!node.weights.empty()) p.weights = node.weights;
    }
    // Depth-first over the scene, collecting mesh nodes in order.
    std::vector<int> stack(roots.rbegin(), roots.rend());
    std::vector<char> seen(N, 0);
    while (!stack.empty()) {
      int n = stack.back();
      stack.pop_back();
      if (n < 0 || size_t(n) >= N)
        return Bad("scene names node " + std::to_string(n) + " that does not exist");
      if (seen[n]++) continue;
      const tinygltf::Node& node = model_.nodes[n];
      if (node.mesh >= 0) MCW_RETURN_IF_ERROR(AddMesh(n));
      for (auto it = node.children.rbegin(); it != node.children.rend(); ++it) stack.push_back(*it);
    }
    if (vertex_count_ == 0) return Bad("no triangle mesh in the scene");
    return Status::Ok();
  }

  Status AddMesh(int n) {
    const tinygltf::Node& node = model_.nodes[n];
    if (size_t(node.mesh) >= model_.meshes.size())
      return Bad("node " + std::to_string(n) + " names a missing mesh");
    if (node.skin >= 0 && size_t(node.skin) >= model_.skins.size())
      return Bad("node " + std::to_string(n) + " names a missing skin");
    const tinygltf::Mesh& mesh = model_.meshes[node.mesh];
    for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
      const tinygltf::Primitive& prim = mesh.primitives[pi];
      const std::string where =
          "mesh " + std::to_string(node.mesh) + " primitive " + std::to_string(pi);
      if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
          prim.mode != TINYGLTF_MODE_TRIANGLE_FAN && prim.mode != -1) {
        warnings_.push_back(path_ + ": " + where + " is not made of triangles (mode " +
                            std::to_string(prim.mode) + "): skipped");
        continue;
      }
      auto pos_it = prim.attributes.find("POSITION");
      if (pos_it == prim.attributes.end()) return Bad(where + " has no POSITION");
      Primitive P;
      P.node = n;
      P.skin = node.skin;
      std::vector<double> tmp;
      size_t count = 0;
      MCW_RETURN_IF_ERROR(ReadAccessor(pos_it->second, 3, &tmp, &count));
      if (uint64_t(vertex_count_) + count > (1u << 30)) return Bad("too many vertices");
      P.count = static_cast<uint32_t>(count);
      P.positions.assign(tmp.begin(), tmp.end());
      for (size_t ti = 0; ti < prim.targets.size(); ++ti) {
        std::vector<float> d(size_t(count) * 3, 0.f);
        auto it = prim.targets[ti].find("POSITION");
        if (it != prim.targets[ti].end()) {
          size_t c2 = 0;
          MCW_RETURN_IF_ERROR(ReadAccessor(it->second, 3, &tmp, &c2));
          if (c2 != count)
            return Bad(where + " morph target " + std::to_string(ti) +
                       " has a different vertex count");
          d.assign(tmp.begin(), tmp.end());
        }
        P.morphs.push_back(std::move(d));
      }
      if (P.skin >= 0) MCW_RETURN_IF_ERROR(ReadSkinAttributes(prim, where, &P));
      MCW_RETURN_IF_ERROR(ReadStaticAttributes(prim, where, P.count));
      // Faces: the index accessor, or 0..count-1; strips and fans become triangles.
      std::vector<uint32_t> idx;
      if (prim.indices >= 0) {
        size_t ic = 0;
        MCW_RETURN_IF_ERROR(ReadAccessor(prim.indices, 1, &tmp, &ic));
        idx.resize(ic);
        for (size_t i = 0; i < ic; ++i) {
          if (tmp[i] < 0 || tmp[i] >= double(count))
            return Bad(where + ": index " + std::to_string(tmp[i]) + " out of range");
          idx[i] = static_cast<uint32_t>(tmp[i]);
        }
      } else {
        idx.resize(count);
        for (size_t i = 0; i < count; ++i) idx[i] = static_cast<uint32_t>(i);
      }
      auto add = [&](uint32_t a, uint32_t b, uint32_t c) {
        uint32_t tri[3] = {vertex_count_ + a, vertex_count_ + b, vertex_count_ + c};
        mesh_.AddFace(tri, 3);
      };
      if (prim.mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
        for (size_t i = 2; i < idx.size(); ++i) {
          if (i % 2 == 0)
            add(idx[i - 2], idx[i - 1], idx[i]);
          else
            add(idx[i - 1], idx[i - 2], idx[i]);
        }
      } else if (prim.mode == TINYGLTF_MODE_TRIANGLE_FAN) {
        for (size_t i = 2; i < idx.size(); ++i) add(idx[0], idx[i - 1], idx[i]);
      } else {
        if (idx.size() % 3 != 0) return Bad(where + ": index count is not a multiple of 3");
        for (size_t i = 0; i + 2 < idx.size(); i += 3) add(idx[i], idx[i + 1], idx[i + 2]);
      }
      vertex_count_ += P.count;
      prims_.push_back(std::move(P));
    }
    mesh_.vertex_count = vertex_count_;
    return Status::Ok();
  }

  // TEXCOORD_0 and NORMAL (of the bind pose) of a primitive's `count`
  // vertices, its material's name (from the face it starts at), and the
  // names of what is not kept.
  Status ReadStaticAttributes(const tinygltf::Primitive& prim, const std::string& where,
                              uint32_t count) {
    auto read = [&](const char* name, int comps, std::vector<float>* values,
                    std::vector<char>* has) -> Status {
      auto it = prim.attributes.find(name);
      std::vector<double> tmp;
      size_t n = 0;
      if (it != prim.attributes.end()) {
        MCW_RETURN_IF_ERROR(ReadAccessor(it->second, comps, &tmp, &n));
        if (n != count) return Bad(where + ": " + name + " has a different count than POSITION");
      }
      tmp.resize(size_t(count) * comps, 0.0);
      values->insert(values->end(), tmp.begin(), tmp.end());
      has->insert(has->end(), count, it != prim.attributes.end() ? 1 : 0);
      return Status::Ok();
    };
    MCW_RETURN_IF_ERROR(read("TEXCOORD_0", 2, &uv_raw_, &has_uv_));
    MCW_RETURN_IF_ERROR(read("NORMAL", 3, &normal_raw_, &has_normal_));
    if (prim.material >= 0 && size_t(prim.material) < model_.materials.size()) {
      const std::string& name = model_.materials[prim.material].name;
      materials_.push_back({static_cast<uint32_t>(mesh_.face_count()),
                            name.empty() ? "material" + std::to_string(prim.material) : name});
    }
    for (const auto& [name, accessor] : prim.attributes) {
      const bool kept = name == "POSITION" || name == "TEXCOORD_0" || name == "NORMAL" ||
                        name.rfind("JOINTS_", 0) == 0 || name.rfind("WEIGHTS_", 0) == 0;
      if (!kept) NotKept(name);
    }
    for (const auto& target : prim.targets)
      for (const auto& [name, accessor] : target)
        if (name != "POSITION") NotKept("morph target " + name);
    return Status::Ok();
  }

  void NotKept(const std::string& what) {
    if (std::find(not_kept_.begin(), not_kept_.end(), what) == not_kept_.end())
      not_kept_.push_back(what);
  }

  // The MeshAttributes of the final mesh (after any weld): per corner the
  // UV and normal of its raw vertex; one material statement per primitive
  // that names one. Also the one warning naming what is not kept.
  void BuildAttributes() {
    const std::vector<uint32_t>& corners =
        faces_before_.empty() ? mesh_.face_vertices : corner_raw_;
    auto faces_before = [&](uint32_t raw_face) {
      return faces_before_.empty() ? raw_face : faces_before_[raw_face];
    };
    auto table = [&](const std::vector<float>& raw, const std::vector<char>& has,
                     std::vector<float>* values, std::vector<uint32_t>* per_corner) {
      if (std::find(has.begin(), has.end(), 1) == has.end()) return;
      *values = raw;
      per_corner->resize(corners.size());
      for (size_t c = 0; c < corners.size(); ++c)
        (*per_corner)[c] = has[corners[c]] ? corners[c] : MeshAttributes::kNone;
    };
    table(uv_raw_, has_uv_, &attributes_.uvs, &attributes_.uv_corners);
    table(normal_raw_, has_normal_, &attributes_.normals, &attributes_.normal_corners);
    for (const MaterialStart& m : materials_)
      attributes_.statements.push_back(
          {faces_before(m.raw_face), MeshAttributes::Kind::kMaterial, m.name});
    if (!model_.skins.empty())
      not_kept_.insert(not_kept_.begin(), "skins (baked into the positions)");
    if (!model_.textures.empty())
      not_kept_.push_back("textures and material parameters (only material names)");
    if (not_kept_.empty()) return;
    std::string list;
    for (const std::string& w : not_kept_) list += (list.empty() ? "" : ", ") + w;
    warnings_.push_back(path_ + ": not kept: " + list);
  }

  Status ReadSkinAttributes(const tinygltf::Primitive& prim, const std::string& where,
                            Primitive* P) {
    const tinygltf::Skin& skin = model_.skins[P->skin];
    std::vector<std::vector<double>> js, ws;
    for (int set = 0;; ++set) {
      auto j = prim.attributes.find("JOINTS_" + std::to_string(set));
      auto w = prim.attributes.find("WEIGHTS_" + std::to_string(set));
      if (j == prim.attributes.end() || w == prim.attributes.end()) break;
      std::vector<double> jv, wv;
      size_t jc = 0, wc = 0;
      MCW_RETURN_IF_ERROR(ReadAccessor(j->second, 4, &jv, &jc));
      MCW_RETURN_IF_ERROR(ReadAccessor(w->second, 4, &wv, &wc));
      if (jc != P->count || wc != P->count)
        return Bad(where + ": joint/weight counts differ from the vertex count");
      js.push_back(std::move(jv));
      ws.push_back(std::move(wv));
    }
    if (js.empty()) {
      // A skin without weights: glTF says the skin then does not apply.
      P->skin = -1;
      return Status::Ok();
    }
    P->influences = static_cast<int>(js.size()) * 4;
    P->joints.resize(size_t(P->count) * P->influences);
    P->weights.resize(size_t(P->count) * P->influences);
    for (uint32_t v = 0; v < P->count; ++v) {
      double sum = 0;
      for (size_t s = 0; s < js.size(); ++s)
        for (int k = 0; k < 4; ++k) sum += ws[s][4 * v + k];
      for (size_t s = 0; s < js.size(); ++s) {
        for (int k = 0; k < 4; ++k) {
          const size_t slot = size_t(v) * P->influences + s * 4 + k;
          double j = js[s][4 * v + k], w = ws[s][4 * v + k];
          if (w != 0 && (j < 0 || j >= double(skin.joints.size())))
            return Bad(where + ": joint index out of range");
          P->joints[slot] = w != 0 ? static_cast<uint32_t>(j) : 0;
          // three.js: scale by 1 / (sum of weights); no weights at all -> joint 0 fully.
          P->weights[slot] = sum > 0 ? static_cast<float>(w / sum) : (s == 0 && k == 0 ? 1.f : 0.f);
        }
      }
    }
    for (int j : skin.joints)
      if (j < 0 || size_t(j) >= model_.nodes.size()) return Bad("skin names a missing joint node");
    if (!ibm_.count(P->skin)) {
      std::vector<Matrix4d> m(skin.joints.size(), Matrix4d::Identity());
      if (skin.inverseBindMatrices >= 0) {
        std::vector<double> tmp;
        size_t c = 0;
        MCW_RETURN_IF_ERROR(ReadAccessor(skin.inverseBindMatrices, 16, &tmp, &c));
        if (c < skin.joints.size()) return Bad("skin has fewer inverse bind matrices than joints");
        for (size_t j = 0; j < skin.joints.size(); ++j)
          m[j] = Eigen::Map<const Matrix4d>(&tmp[16 * j]);  // column-major
      }
      ibm_[P->skin] = std::move(m);
    }
    return Status::Ok();
  }

  Status PrepareClip(const std::string& clip, int clip_index) {
    if (model_.animations.empty()) {
      if (!clip.empty() || clip_index >= 0)
        return Bad("no animation named '" + clip + "' (the file has no animations)");
      warnings_.push_back(path_ + ": has no animation: baked as one frame");
      frame_count_ = 1;
      return Status::Ok();
    }
    int ai = 0;
    if (clip_index >= 0) {
      if (size_t(clip_index) >= model_.animations.size())
        return Bad("no animation #" + std::to_string(clip_index) + " (the file has " +
                   std::to_string(model_.animations.size()) + ")");
      ai = clip_index;
    } else if (!clip.empty()) {
      ai = -1;
      std::string names;
      for (size_t i = 0; i < model_.animations.size(); ++i) {
        if (model_.animations[i].name == clip) ai = static_cast<int>(i);
        names += (i ? ", " : "") + model_.animations[i].name;
      }
      if (ai < 0) return Bad("no animation named '" + clip + "' (has: " + names + ")");
    }
    const tinygltf::Animation& anim = model_.animations[ai];
    clip_name_ = anim.name;
    double t0 = INFINITY, t1 = -INFINITY;
    for (const tinygltf::AnimationChannel& ch : anim.channels) {
      if (ch.sampler < 0 || size_t(ch.sampler) >= anim.samplers.size())
        return Bad("channel names a missing sampler");
      if (ch.target_node < 0) continue;  // e.g. a KHR_animation_pointer target: not a node
      if (size_t(ch.target_node) >= model_.nodes.size())
        return Bad("channel targets a missing node");
      const tinygltf::AnimationSampler& s = anim.samplers[ch.sampler];
      Channel c;
      c.node = ch.target_node;
      if (ch.target_path == "translation")
        c.path = Path::kTranslation;
      else if (ch.target_path == "rotation")
        c.path = Path::kRotation;
      else if (ch.target_path == "scale")
        c.path = Path::kScale;
      else if (ch.target_path == "weights")
        c.path = Path::kWeights;
      else
        continue;
      if (s.interpolation == "STEP")
        c.interp = Interp::kStep;
      else if (s.interpolation == "CUBICSPLINE")
        c.interp = Interp::kCubic;
      else
        c.interp = Interp::kLinear;
      std::vector<double> tmp;
      size_t n = 0;
      MCW_RETURN_IF_ERROR(ReadAccessor(s.input, 1, &tmp, &n));
      if (n == 0) return Bad("animation sampler without keys");
      c.times.assign(tmp.begin(), tmp.end());
      for (size_t i = 1; i < n; ++i)
        if (!(c.times[i] >= c.times[i - 1])) return Bad("animation key times are not increasing");
      // glTF key times are seconds from the clip's start: never negative.
      if (!(c.times.front() >= 0) || !std::isfinite(c.times.back()))
        return Bad("animation key times are negative or not finite");
      size_t m = 0;
      MCW_RETURN_IF_ERROR(ReadAccessor(s.output, -1, &tmp, &m));
      const int comps_in_type = ComponentCount(model_.accessors[s.output].type);
      const size_t per_key = c.interp == Interp::kCubic ? 3 : 1;
      const size_t total = m * comps_in_type;
      if (total == 0 || total % (n * per_key) != 0)
        return Bad("animation output size does not match its keys");
      c.comps = static_cast<int>(total / (n * per_key));
      const int want = c.path == Path::kRotation ? 4 : (c.path == Path::kWeights ? -1 : 3);
      if (want > 0 && c.comps != want)
        return Bad("animation output has the wrong size for " + ch.target_path);
      c.values.assign(tmp.begin(), tmp.end());
      t0 = std::min<double>(t0, c.times.front());
      t1 = std::max<double>(t1, c.times.back());
      channels_.push_back(std::move(c));
    }
    if (channels_.empty()) {
      warnings_.push_back(path_ + ": animation '" + clip_name_ +
                          "' moves nothing: baked as one frame");
      frame_count_ = 1;
      return Status::Ok();
    }
    // Clips are sampled from time 0 (as players do), not from their first key.
    (void)t0;
    t_start_ = 0;
    const double frames = FramesForClip(t1, fps_);
    if (frames > max_frames_) {
      char why[160];
      std::snprintf(why, sizeof why,
                    "animation too long to bake: %.0f frames at %g fps (the limit is %u)",
                    std::min(frames, 1e18), fps_, max_frames_);
      return Bad(why);
    }
    // The bake's work is frames x vertices (every frame evaluates every
    // vertex): bounded too, so that a long clip of a big mesh is refused at
    // once rather than baked for hours.
    if (frames * std::max<double>(1, vertex_count_) > double(kMaxBakeVertexFrames)) {
      char why[200];
      std::snprintf(why, sizeof why,
                    "animation too long to bake: %.0f frames x %u vertices at %g fps (the limit is "
                    "%llu vertex-frames)",
                    frames, vertex_count_, fps_,
                    static_cast<unsigned long long>(kMaxBakeVertexFrames));
      return Bad(why);
    }
    frame_count_ = static_cast<uint32_t>(frames);
    return Status::Ok();
  }

  // A mesh's entry in GltfContents: element counts from its accessors.
  GltfContents::MeshEntry DescribeMesh(const tinygltf::Mesh& m) const {
    GltfContents::MeshEntry e;
    e.name = m.name;
    e.primitives = static_cast<uint32_t>(m.primitives.size());
    for (const tinygltf::Primitive& p : m.primitives) {
      auto it = p.attributes.find("POSITION");
      if (it != p.attributes.end() && it->second >= 0 &&
          size_t(it->second) < model_.accessors.size())
        e.vertices +=
            static_cast<uint32_t>(std::min<size_t>(model_.accessors[it->second].count, 1u << 30));
      e.morph_targets = std::max(e.morph_targets, static_cast<uint32_t>(p.targets.size()));
      for (const char* ext : {"KHR_draco_mesh_compression"})
        if (p.extensions.count(ext)) e.compression = ext;
    }
    if (e.compression.empty()) {
      for (int a : PrimitiveAccessors(m)) {
        const int v =
            a >= 0 && size_t(a) < model_.accessors.size() ? model_.accessors[a].bufferView : -1;
        if (v >= 0 && size_t(v) < model_.bufferViews.size() &&
            model_.bufferViews[v].extensions.count("EXT_meshopt_compression"))
          e.compression = "EXT_meshopt_compression";
      }
    }
    return e;
  }

  // Every accessor a mesh's primitives use (attributes, indices, targets).
  static std::vector<int> PrimitiveAccessors(const tinygltf::Mesh& m) {
    std::vector<int> out;
    for (const tinygltf::Primitive& p : m.primitives) {
      for (const auto& [name, a] : p.attributes) out.push_back(a);
      if (p.indices >= 0) out.push_back(p.indices);
      for (const auto& t : p.targets)
        for (const auto& [name, a] : t) out.push_back(a);
    }
    return out;
  }

  // The last key time of a clip's node channels, and how many there are
  // (channels that target no node or an unknown path are not counted).
  Status ClipEnd(const tinygltf::Animation& anim, double* t_end, uint32_t* channels) const {
    *t_end = 0;
    *channels = 0;
    for (const tinygltf::AnimationChannel& ch : anim.channels) {
      if (ch.sampler < 0 || size_t(ch.sampler) >= anim.samplers.size())
        return Bad("channel names a missing sampler");
      if (ch.target_node < 0) continue;
      if (ch.target_path != "translation" && ch.target_path != "rotation" &&
          ch.target_path != "scale" && ch.target_path != "weights")
        continue;
      std::vector<double> times;
      size_t n = 0;
      MCW_RETURN_IF_ERROR(ReadAccessor(anim.samplers[ch.sampler].input, 1, &times, &n));
      if (n == 0) return Bad("animation sampler without keys");
      if (!(times.front() >= 0) || !std::isfinite(times.back()))
        return Bad("animation key times are negative or not finite");
      *t_end = std::max(*t_end, times.back());
      ++*channels;
    }
    return Status::Ok();
  }

  // Evaluates one channel at time t into out (comps values).
  static void Sample(const Channel& c, double t, double* out) {
    const size_t n = c.times.size();
    const int k = c.comps;
    const size_t per_key = c.interp == Interp::kCubic ? 3 : 1;
    auto value = [&](size_t key) {
      return &c.values[(key * per_key + (per_key == 3 ? 1 : 0)) * k];
    };
    if (t <= c.times.front() || n == 1) {
      for (int i = 0; i < k; ++i) out[i] = value(0)[i];
      return;
    }
    if (t >= c.times.back()) {
      for (int i = 0; i < k; ++i) out[i] = value(n - 1)[i];
      return;
    }
    // First key after t (exists: t < last key); keys are compared as doubles.
    const size_t hi =
        static_cast<size_t>(std::upper_bound(c.times.begin(), c.times.end(), t,
                                             [](double a, float b) { return a < double(b); }) -
                            c.times.begin());
    const size_t lo = hi - 1;
    const double td = double(c.times[hi]) - double(c.times[lo]);
    const double s = td > 0 ? (t - c.times[lo]) / td : 0;
    if (c.interp == Interp::kStep) {
      for (int i = 0; i < k; ++i) out[i] = value(lo)[i];
      return;
    }
    if (c.interp == Interp::kCubic) {
      const float* v0 = value(lo);
      const float* b0 = &c.values[(lo * 3 + 2) * k];  // out-tangent of lo
      const float* a1 = &c.values[(hi * 3 + 0) * k];  // in-tangent of hi
      const float* v1 = value(hi);
      const double s2 = s * s, s3 = s2 * s;
      const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2,
                   h11 = s3 - s2;
      for (int i = 0; i < k; ++i)
        out[i] = h00 * v0[i] + h10 * td * b0[i] + h01 * v1[i] + h11 * td * a1[i];
      return;
    }
    const float* v0 = value(lo);
    const float* v1 = value(hi);
    if (c.path == Path::kRotation) {
      Quaterniond q0(v0[3], v0[0], v0[1], v0[2]), q1(v1[3], v1[0], v1[1], v1[2]);
      Quaterniond q = q0.normalized().slerp(s, q1.normalized());
      out[0] = q.x();
      out[1] = q.y();
      out[2] = q.z();
      out[3] = q.w();
      return;
    }
    for (int i = 0; i < k; ++i) out[i] = v0[i] + s * (double(v1[i]) - double(v0[i]));
  }

  // Positions of every raw vertex at frame `frame`.
  void BakeFrame(uint32_t frame, float* out) const {
    const double t = t_start_ + frame / fps_;
    std::vector<NodePose> pose = rest_;
    double buf[64];
    std::vector<double> wbuf;
    for (const Channel& c : channels_) {
      double* dst = buf;
      if (c.comps > 64) {
        wbuf.resize(c.comps);
        dst = wbuf.data();
      }
      Sample(c, t, dst);
      NodePose& p = pose[c.node];
      switch (c.path) {
        case Path::kTranslation:
          p.t = Vector3d(dst[0], dst[1], dst[2]);
          break;
        case Path::kRotation:
          p.r = Quaterniond(dst[3], dst[0], dst[1], dst[2]).normalized();
          break;
        case Path::kScale:
          p.s = Vector3d(dst[0], dst[1], dst[2]);
          break;
        case Path::kWeights:
          p.weights.assign(dst, dst + c.comps);
          break;
      }
    }
    // Global matrices, parents first (memoised walk up the tree).
    const size_t N = model_.nodes.size();
    std::vector<Matrix4d> global(N);
    std::vector<char> done(N, 0);
    auto local = [&](size_t n) {
      const tinygltf::Node& node = model_.nodes[n];
      if (node.matrix.size() == 16) return Matrix4d(Eigen::Map<const Matrix4d>(node.matrix.data()));
      Eigen::Affine3d a = Eigen::Translation3d(pose[n].t) * pose[n].r * Eigen::Scaling(pose[n].s);
      return Matrix4d(a.matrix());
    };
    std::vector<size_t> chain;
    auto get_global = [&](size_t n) -> const Matrix4d& {
      chain.clear();
      for (int p = static_cast<int>(n); p != -1 && !done[p]; p = parent_[p])
        chain.push_back(size_t(p));
      for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
        const int par = parent_[*it];
        global[*it] = par == -1 ? local(*it) : Matrix4d(global[par] * local(*it));
        done[*it] = 1;
      }
      return global[n];
    };
    size_t base = 0;
    std::vector<Matrix4d> joint_mats;
    for (const Primitive& P : prims_) {
      const std::vector<double>& w = pose[P.node].weights;
      if (P.skin >= 0) {
        const tinygltf::Skin& skin = model_.skins[P.skin];
        const std::vector<Matrix4d>& ibm = ibm_.at(P.skin);
        joint_mats.resize(skin.joints.size());
        for (size_t j = 0; j < skin.joints.size(); ++j)
          joint_mats[j] = get_global(skin.joints[j]) * ibm[j];
      }
      const Matrix4d node_m = P.skin >= 0 ? Matrix4d::Identity() : get_global(P.node);
      for (uint32_t v = 0; v < P.count; ++v) {
        Eigen::Vector4d p(P.positions[3 * v], P.positions[3 * v + 1], P.positions[3 * v + 2], 1.0);
        for (size_t ti = 0; ti < P.morphs.size() && ti < w.size(); ++ti) {
          if (w[ti] == 0) continue;
          for (int c = 0; c < 3; ++c) p[c] += w[ti] * P.morphs[ti][3 * v + c];
        }
        Eigen::Vector4d q;
        if (P.skin >= 0) {
          q.setZero();
          for (int k = 0; k < P.influences; ++k) {
            const float wk = P.weights[size_t(v) * P.influences + k];
            if (wk == 0) continue;
            q += wk * (joint_mats[P.joints[size_t(v) * P.influences + k]] * p);
          }
        } else {
          q = node_m * p;
        }
        float* o = out + (base + v) * 3;
        o[0] = static_cast<float>(q[0]);
        o[1] = static_cast<float>(q[1]);
        o[2] = static_cast<float>(q[2]);
      }
      base += P.count;
    }
  }

  // Merges vertices whose positions are bit-identical in every frame.
  Status Weld() {
    const uint32_t V = raw_vertices_;
    std::vector<uint64_t> h1(V, 1469598103934665603ull), h2(V, 0x9e3779b97f4a7c15ull);
    std::vector<float> frame(size_t(V) * 3);
    for (uint32_t f = 0; f < frame_count_; ++f) {
      BakeFrame(f, frame.data());
      for (uint32_t v = 0; v < V; ++v) {
        for (int c = 0; c < 3; ++c) {
          uint32_t bits;
          std::memcpy(&bits, &frame[3 * size_t(v) + c], 4);
          h1[v] = (h1[v] ^ bits) * 1099511628211ull;
          h2[v] = (h2[v] + bits + 0x632be59bd9b4e019ull) * 0xff51afd7ed558ccdull;
          h2[v] ^= h2[v] >> 29;
        }
      }
    }
    struct PairHash {
      size_t operator()(const std::pair<uint64_t, uint64_t>& p) const {
        return p.first ^ (p.second * 31);
      }
    };
    std::unordered_map<std::pair<uint64_t, uint64_t>, uint32_t, PairHash> first;
    std::vector<uint32_t> rep(V);
    for (uint32_t v = 0; v < V; ++v)
      rep[v] = first.emplace(std::make_pair(h1[v], h2[v]), v).first->second;
    // Verify: a hash match is only a candidate; any bit difference keeps the vertex apart.
    for (uint32_t f = 0; f < frame_count_; ++f) {
      BakeFrame(f, frame.data());
      for (uint32_t v = 0; v < V; ++v) {
        if (rep[v] != v && std::memcmp(&frame[3 * size_t(v)], &frame[3 * size_t(rep[v])], 12) != 0)
          rep[v] = v;
      }
    }
    std::vector<uint32_t> new_index(V, 0);
    keep_.clear();
    for (uint32_t v = 0; v < V; ++v) {
      if (rep[v] == v) {
        new_index[v] = static_cast<uint32_t>(keep_.size());
        keep_.push_back(v);
      }
    }
    for (uint32_t v = 0; v < V; ++v) new_index[v] = new_index[rep[v]];
    // Renumber the faces; a triangle whose corners collapsed onto each other
    // is degenerate in every frame and is dropped.
    // The corners kept remember their raw vertex (its UV and normal).
    Mesh welded;
    size_t dropped = 0;
    std::vector<uint32_t> raw_corners;
    faces_before_.assign(mesh_.face_count() + 1, 0);
    for (size_t f = 0; f < mesh_.face_count(); ++f) {
      faces_before_[f] = static_cast<uint32_t>(welded.face_count());
      uint32_t c[3] = {new_index[mesh_.face(f)[0]], new_index[mesh_.face(f)[1]],
                       new_index[mesh_.face(f)[2]]};
      if (c[0] == c[1] || c[1] == c[2] || c[0] == c[2]) {
        ++dropped;
        continue;
      }
      welded.AddFace(c, 3);
      raw_corners.insert(raw_corners.end(), mesh_.face(f), mesh_.face(f) + 3);
    }
    faces_before_.back() = static_cast<uint32_t>(welded.face_count());
    corner_raw_ = std::move(raw_corners);
    if (dropped)
      warnings_.push_back(path_ + ": --weld dropped " + std::to_string(dropped) +
                          " degenerate triangles");
    mesh_ = std::move(welded);
    vertex_count_ = static_cast<uint32_t>(keep_.size());
    mesh_.vertex_count = vertex_count_;
    return Status::Ok();
  }

  tinygltf::Model model_;
  double fps_ = 30;
  uint32_t max_frames_ = 1'000'000;
  double t_start_ = 0;
  std::string clip_name_;
  std::vector<int> parent_;
  std::vector<NodePose> rest_;
  std::vector<Primitive> prims_;
  std::unordered_map<int, std::vector<Matrix4d>> ibm_;
  std::vector<Channel> channels_;
  uint32_t raw_vertices_ = 0;
  std::vector<uint32_t> keep_;  // welded: raw index of each kept vertex
  // Static attributes, per raw vertex (zeros where has_* is 0), and the
  // material of each primitive from the (raw) face it starts at.
  std::vector<float> uv_raw_, normal_raw_;
  std::vector<char> has_uv_, has_normal_;
  struct MaterialStart {
    uint32_t raw_face = 0;
    std::string name;
  };
  std::vector<MaterialStart> materials_;
  std::vector<std::string>
      not_kept_;  // what the file has that the sequence does not keep, for one warning
  // After a weld: each corner's raw vertex, and faces kept before raw face f.
  std::vector<uint32_t> corner_raw_;
  std::vector<uint32_t> faces_before_;
};

}  // namespace

std::string ClipFileName(const std::string& clip, size_t index) {
  std::string out;
  for (char c : clip) {
    const bool ok = std::isalnum(uint8_t(c)) || c == '-' || c == '_' || (c == '.' && !out.empty());
    out += ok ? c : '_';
    if (out.size() >= 64) break;
  }
  if (out.empty() || out.find_first_not_of('_') == std::string::npos)
    out = "clip" + std::to_string(index);
  return out;
}

StatusOr<GltfContents> InspectGltf(const std::string& path, double fps) {
  GltfReader r;
  GltfContents out;
  MCW_RETURN_IF_ERROR(r.Inspect(path, fps, &out));
  return out;
}

StatusOr<std::unique_ptr<FrameReader>> OpenGltf(const std::string& path,
                                                const OpenOptions& options) {
  auto r = std::make_unique<GltfReader>();
  MCW_RETURN_IF_ERROR(r->Open(path, options));
  return std::unique_ptr<FrameReader>(std::move(r));
}

}  // namespace mcw
