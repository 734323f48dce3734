// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The sequence model: mesh validation, whole-sequence reads, in-memory reader,
// and the choice of reader by the input's kind.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "io/alembic.h"
#include "io/file.h"
#include "io/io.h"
#include "io/reader_base.h"

namespace mcw {

const char* SourceFormatName(SourceFormat f) {
  switch (f) {
    case SourceFormat::kUnknown:
      return "unknown";
    case SourceFormat::kPc2:
      return "pc2";
    case SourceFormat::kMdd:
      return "mdd";
    case SourceFormat::kObjFrames:
      return "obj-frames";
    case SourceFormat::kGltf:
      return "gltf";
  }
  return "unknown";
}

namespace {

void AppendExact(std::string* out, double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, " %.17g", v);
  *out += buf;
}

}  // namespace

std::string TimeSamplingText(const SourceInfo& info) {
  std::string out;
  if (info.time_step > 0) {
    out = "uniform";
    AppendExact(&out, info.time_step);
    AppendExact(&out, info.time_start);
  } else if (!info.frame_times.empty()) {
    out = "times";
    for (double t : info.frame_times) AppendExact(&out, t);
  }
  return out;
}

bool ParseTimeSamplingText(const std::string& text, uint32_t frames, SourceInfo* info) {
  // The kind word, then finite numbers separated by single spaces.
  const size_t space = text.find(' ');
  const std::string kind = text.substr(0, space);
  if (kind != "uniform" && kind != "times") return false;
  std::vector<double> values;
  const char* p = text.c_str() + (space == std::string::npos ? text.size() : space);
  while (*p == ' ') {
    char* end = nullptr;
    const double v = std::strtod(p + 1, &end);
    if (end == p + 1 || !std::isfinite(v)) return false;
    values.push_back(v);
    p = end;
  }
  if (*p != '\0') return false;
  if (kind == "uniform") {
    if (values.size() != 2 || !(values[0] > 0)) return false;
    info->time_step = values[0];
    info->time_start = values[1];
    info->frame_times.clear();
    return true;
  }
  if (values.size() != frames) return false;
  info->time_step = 0;
  info->time_start = 0;
  info->frame_times = std::move(values);
  return true;
}

Status ValidateMesh(const Mesh& mesh, const std::string& file) {
  if (mesh.face_offsets.empty() || mesh.face_offsets.front() != 0 ||
      mesh.face_offsets.back() != mesh.face_vertices.size()) {
    return InternalError(file + ": malformed face table");
  }
  for (size_t f = 0; f < mesh.face_count(); ++f) {
    uint32_t n = mesh.face_size(f);
    if (n < 3)
      return BadInputError(file + ": face " + std::to_string(f + 1) + " has " + std::to_string(n) +
                           " corners (at least 3 needed)");
    const uint32_t* v = mesh.face(f);
    for (uint32_t k = 0; k < n; ++k) {
      if (v[k] >= mesh.vertex_count) {
        return BadInputError(file + ": face " + std::to_string(f + 1) + " uses vertex " +
                             std::to_string(v[k] + 1) + " but the mesh has " +
                             std::to_string(mesh.vertex_count) + " vertices");
      }
    }
  }
  return Status::Ok();
}

Status BasicReader::CheckRange(uint32_t first, uint32_t count) const {
  if (first > frame_count_ || count > frame_count_ - first) {
    return InvalidArgumentError(path_ + ": frames " + std::to_string(first) + ".." +
                                std::to_string(uint64_t(first) + count) +
                                " asked, the sequence has " + std::to_string(frame_count_));
  }
  return Status::Ok();
}

Status CheckFinite(const std::string& file, uint32_t first_frame, uint32_t vertex_count,
                   const float* xyz, size_t frames) {
  const size_t n = frames * vertex_count * 3;
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(xyz[i])) {
      size_t vi = i / 3;
      return BadInputError(file + ": frame " + std::to_string(first_frame + vi / vertex_count) +
                           ", vertex " + std::to_string(vi % vertex_count) + ": " +
                           (std::isnan(xyz[i]) ? "NaN" : "infinite") + " coordinate");
    }
  }
  return Status::Ok();
}

Status AttachMesh(const std::string& cache_path, uint32_t vertex_count, const OpenOptions& options,
                  Mesh* mesh, bool* has_mesh, MeshAttributes* attributes,
                  std::vector<std::string>* warnings) {
  std::string mesh_path = options.mesh_path;
  if (mesh_path.empty()) {
    mesh_path = FindSibling(StripExtension(cache_path), ".obj");
  }
  if (mesh_path.empty()) {
    *has_mesh = false;
    if (options.require_mesh) {
      return InvalidArgumentError(cache_path + ": no mesh: give --mesh MESH.obj (or put " +
                                  BaseName(StripExtension(cache_path)) + ".obj beside it)");
    }
    return Status::Ok();
  }
  MCW_ASSIGN_OR_RETURN(ObjMesh obj, ReadObj(mesh_path));
  if (obj.mesh.vertex_count != vertex_count) {
    return BadInputError(mesh_path + ": mesh has " + std::to_string(obj.mesh.vertex_count) +
                         " vertices but " + cache_path + " has " + std::to_string(vertex_count));
  }
  *mesh = std::move(obj.mesh);
  *has_mesh = true;
  *attributes = std::move(obj.attributes);
  warnings->insert(warnings->end(), obj.warnings.begin(), obj.warnings.end());
  return Status::Ok();
}

StatusOr<Sequence> ReadAll(FrameReader& reader) {
  Sequence s;
  s.mesh = reader.mesh();
  s.has_mesh = reader.has_mesh();
  s.attributes = reader.attributes();
  s.info = reader.info();
  s.vertex_count = reader.vertex_count();
  s.frame_count = reader.frame_count();
  s.positions.resize(size_t(s.frame_count) * s.vertex_count * 3);
  MCW_RETURN_IF_ERROR(reader.ReadFrames(0, s.frame_count, s.positions.data()));
  return s;
}

namespace {

class MemoryReader final : public BasicReader {
 public:
  MemoryReader(const Sequence& s, std::string name) : seq_(s) {
    path_ = std::move(name);
    vertex_count_ = s.vertex_count;
    frame_count_ = s.frame_count;
    has_mesh_ = s.has_mesh;
    mesh_ = s.mesh;
    attributes_ = s.attributes;
    info_ = s.info;
  }
  Status ReadFrames(uint32_t first, uint32_t count, float* out) override {
    MCW_RETURN_IF_ERROR(CheckRange(first, count));
    std::memcpy(out, seq_.frame(first), sizeof(float) * size_t(count) * vertex_count_ * 3);
    return Status::Ok();
  }

 private:
  const Sequence& seq_;
};

}  // namespace

std::unique_ptr<FrameReader> MakeMemoryReader(const Sequence& sequence, std::string name) {
  return std::make_unique<MemoryReader>(sequence, std::move(name));
}

StatusOr<std::unique_ptr<FrameReader>> OpenSequence(const std::string& path,
                                                    const OpenOptions& options) {
  if (IsDirectory(path)) return OpenObjFrames(path);
  std::string ext = Extension(path);
  if (ext == ".pc2") return OpenPc2(path, options);
  if (ext == ".mdd") return OpenMdd(path, options);
  if (ext == ".glb" || ext == ".gltf") return OpenGltf(path, options);
  if (ext == ".abc") return OpenAlembic(path, options, AlembicOptions{options.clip, false});
  if (!PathExists(path)) return BadInputError(path + ": no such file or folder");
  return InvalidArgumentError(
      path + ": unknown input kind '" + ext +
      "' (expected .pc2, .mdd, .glb, .gltf, .abc or a folder of OBJ frames)");
}

StatusOr<OutputKind> OutputKindForPath(const std::string& path) {
  if (path.empty()) return InvalidArgumentError("empty output path");
  if (path.back() == '/' || IsDirectory(path)) return OutputKind::kObjFrames;
  std::string ext = Extension(path);
  if (ext == ".pc2") return OutputKind::kPc2;
  if (ext == ".mdd") return OutputKind::kMdd;
  if (ext == ".glb") return OutputKind::kGlb;
  if (ext == ".gltf") return OutputKind::kGltf;
  if (ext.empty()) return OutputKind::kObjFrames;
  return InvalidArgumentError(path + ": unknown output kind '" + ext +
                              "' (expected .pc2, .mdd, .glb, .gltf or a folder/)");
}

}  // namespace mcw
