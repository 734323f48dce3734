// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// OBJ meshes and folders of OBJ frames.
//
// A mesh is read from `v` and `f` statements only: positions in file order
// (vertex order is the animation's identity, so it is never changed) and faces
// as given, polygons included. An OBJ frame folder is one OBJ per frame, ordered
// by a natural sort of the file names (frame_2.obj before frame_10.obj); every
// frame must have the same faces as the first, else the error names the first
// file and line that differ.
#include <dirent.h>
#include <sys/stat.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>

#include "io/file.h"
#include "io/reader_base.h"

namespace mcw {
namespace {

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

const char* SkipSpace(const char* p, const char* end) {
  while (p < end && IsSpace(*p)) ++p;
  return p;
}

// Parses one OBJ text. With `reference` set, faces are not stored but checked
// against it (the first frame of a folder), so a changed face is reported at
// its own line.
Status ParseObjText(const std::string& text, const std::string& path, const Mesh* reference, ObjMesh* out) {
  out->positions.clear();
  out->mesh = Mesh();
  std::vector<uint32_t> corners;
  size_t face_index = 0;
  const char* p = text.data();
  const char* const end = p + text.size();
  size_t line = 0;
  auto where = [&]() { return path + ":" + std::to_string(line); };
  while (p < end) {
    ++line;
    const char* eol = static_cast<const char*>(std::memchr(p, '\n', size_t(end - p)));
    if (!eol) eol = end;
    const char* q = SkipSpace(p, eol);
    if (q + 1 < eol && q[0] == 'v' && IsSpace(q[1])) {
      q += 2;
      float xyz[3];
      for (int k = 0; k < 3; ++k) {
        q = SkipSpace(q, eol);
        // from_chars refuses a leading '+', which some exporters write.
        if (q < eol && *q == '+') ++q;
        std::from_chars_result r = std::from_chars(q, eol, xyz[k]);
        if (r.ec == std::errc::result_out_of_range) return BadInputError(where() + ": coordinate out of float range");
        if (r.ec != std::errc()) return BadInputError(where() + ": `v` needs three numbers");
        if (!std::isfinite(xyz[k])) return BadInputError(where() + ": NaN or infinite coordinate");
        q = r.ptr;
      }
      out->positions.insert(out->positions.end(), xyz, xyz + 3);
    } else if (q + 1 < eol && q[0] == 'f' && IsSpace(q[1])) {
      q += 2;
      corners.clear();
      const int64_t vcount = static_cast<int64_t>(out->positions.size() / 3);
      while (true) {
        q = SkipSpace(q, eol);
        if (q >= eol || *q == '#') break;
        int64_t idx = 0;
        auto [ptr, ec] = std::from_chars(q, eol, idx);
        if (ec != std::errc()) return BadInputError(where() + ": bad face index");
        // Skip the /vt/vn part of this corner; only the position index matters.
        while (ptr < eol && !IsSpace(*ptr)) ++ptr;
        q = ptr;
        if (idx < 0) idx = vcount + idx + 1;  // relative: -1 is the last vertex so far
        if (idx <= 0) return BadInputError(where() + ": face index " + std::to_string(idx) + " out of range");
        if (idx > 0xffffffffLL) return BadInputError(where() + ": face index too large");
        corners.push_back(static_cast<uint32_t>(idx - 1));
      }
      if (corners.size() < 3) return BadInputError(where() + ": face with fewer than 3 corners");
      if (reference) {
        if (face_index >= reference->face_count()) {
          return BadInputError(where() + ": face " + std::to_string(face_index + 1) +
                               " is not in the first frame (frames must share their faces)");
        }
        const uint32_t n = reference->face_size(face_index);
        if (n != corners.size() || !std::equal(corners.begin(), corners.end(), reference->face(face_index))) {
          return BadInputError(where() + ": face " + std::to_string(face_index + 1) +
                               " differs from the first frame's (frames must share their faces)");
        }
      } else {
        out->mesh.AddFace(corners.data(), static_cast<uint32_t>(corners.size()));
      }
      ++face_index;
    }
    p = eol + (eol < end ? 1 : 0);
  }
  out->mesh.vertex_count = static_cast<uint32_t>(out->positions.size() / 3);
  if (reference) {
    if (face_index != reference->face_count()) {
      return BadInputError(where() + ": has " + std::to_string(face_index) + " faces, the first frame has " +
                           std::to_string(reference->face_count()) + " (frames must share their faces)");
    }
    out->mesh.face_offsets = reference->face_offsets;
    out->mesh.face_vertices = reference->face_vertices;
  }
  if (out->mesh.vertex_count == 0) return BadInputError(path + ": no vertices (`v` lines)");
  return ValidateMesh(out->mesh, path);
}

// Natural order: digit runs compare by value, so "f2" < "f10".
bool NaturalLess(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      size_t i0 = i, j0 = j;
      while (i0 < a.size() && a[i0] == '0') ++i0;
      while (j0 < b.size() && b[j0] == '0') ++j0;
      size_t i1 = i0, j1 = j0;
      while (i1 < a.size() && std::isdigit(static_cast<unsigned char>(a[i1]))) ++i1;
      while (j1 < b.size() && std::isdigit(static_cast<unsigned char>(b[j1]))) ++j1;
      if (i1 - i0 != j1 - j0) return (i1 - i0) < (j1 - j0);
      int c = a.compare(i0, i1 - i0, b, j0, j1 - j0);
      if (c != 0) return c < 0;
      i = i1;
      j = j1;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  if (a.size() - i != b.size() - j) return a.size() - i < b.size() - j;
  return a < b;  // equal by value ("01" vs "1"): any fixed order
}

class ObjFramesReader final : public BasicReader {
 public:
  Status Open(const std::string& dir) {
    path_ = dir;
    DIR* d = ::opendir(dir.c_str());
    if (!d) return BadInputError(dir + ": cannot open folder: " + ErrnoMessage(errno));
    std::vector<std::string> names;
    while (dirent* e = ::readdir(d)) {
      std::string name = e->d_name;
      if (name.empty() || name[0] == '.') continue;
      if (Extension(name) != ".obj") continue;
      struct stat st;
      if (::stat(JoinPath(dir, name).c_str(), &st) == 0 && S_ISREG(st.st_mode)) names.push_back(name);
    }
    ::closedir(d);
    if (names.empty()) return BadInputError(dir + ": no frames (no .obj files in the folder)");
    std::sort(names.begin(), names.end(), NaturalLess);
    if (names.size() > 0xffffffffu) return BadInputError(dir + ": too many frames");
    files_ = names;
    ObjMesh first;
    MCW_ASSIGN_OR_RETURN(std::string text, ReadFileToString(JoinPath(dir, files_[0])));
    MCW_RETURN_IF_ERROR(ParseObjText(text, JoinPath(dir, files_[0]), nullptr, &first));
    mesh_ = std::move(first.mesh);
    has_mesh_ = true;
    vertex_count_ = mesh_.vertex_count;
    frame_count_ = static_cast<uint32_t>(files_.size());
    info_.format = SourceFormat::kObjFrames;
    info_.frame_names = files_;
    return Status::Ok();
  }

  Status ReadFrames(uint32_t first, uint32_t count, float* out) override {
    MCW_RETURN_IF_ERROR(CheckRange(first, count));
    ObjMesh frame;
    for (uint32_t f = first; f < first + count; ++f) {
      const std::string file = JoinPath(path_, files_[f]);
      MCW_ASSIGN_OR_RETURN(std::string text, ReadFileToString(file));
      MCW_RETURN_IF_ERROR(ParseObjText(text, file, &mesh_, &frame));
      if (frame.mesh.vertex_count != vertex_count_) {
        return BadInputError(file + ": has " + std::to_string(frame.mesh.vertex_count) + " vertices, " + files_[0] +
                             " has " + std::to_string(vertex_count_));
      }
      std::copy(frame.positions.begin(), frame.positions.end(), out + size_t(f - first) * vertex_count_ * 3);
    }
    return Status::Ok();
  }

 private:
  std::vector<std::string> files_;
};

void AppendFloat(std::string* s, float v) {
  char buf[32];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
  s->append(buf, ptr);
}

}  // namespace

StatusOr<ObjMesh> ReadObj(const std::string& path) {
  MCW_ASSIGN_OR_RETURN(std::string text, ReadFileToString(path));
  ObjMesh m;
  MCW_RETURN_IF_ERROR(ParseObjText(text, path, nullptr, &m));
  return m;
}

StatusOr<std::unique_ptr<FrameReader>> OpenObjFrames(const std::string& dir) {
  auto r = std::make_unique<ObjFramesReader>();
  MCW_RETURN_IF_ERROR(r->Open(dir));
  return std::unique_ptr<FrameReader>(std::move(r));
}

std::string FormatObj(const Mesh& mesh, const float* positions, bool with_faces) {
  std::string s;
  s.reserve(size_t(mesh.vertex_count) * 36 + mesh.face_vertices.size() * 8);
  s += "# written by mcw\n";
  for (uint32_t v = 0; v < mesh.vertex_count; ++v) {
    s += "v ";
    AppendFloat(&s, positions[3 * v]);
    s += ' ';
    AppendFloat(&s, positions[3 * v + 1]);
    s += ' ';
    AppendFloat(&s, positions[3 * v + 2]);
    s += '\n';
  }
  if (with_faces) {
    char buf[16];
    for (size_t f = 0; f < mesh.face_count(); ++f) {
      s += 'f';
      const uint32_t* c = mesh.face(f);
      for (uint32_t k = 0; k < mesh.face_size(f); ++k) {
        s += ' ';
        auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, c[k] + 1);
        s.append(buf, ptr);
      }
      s += '\n';
    }
  }
  return s;
}

Status WriteObj(const std::string& path, const Mesh& mesh, const float* positions, bool overwrite) {
  MCW_ASSIGN_OR_RETURN(AtomicFile out, AtomicFile::Create(path, overwrite));
  std::string text = FormatObj(mesh, positions, true);
  MCW_RETURN_IF_ERROR(out.Write(text.data(), text.size()));
  return out.Commit();
}

Status WriteObjFrames(FrameReader& reader, AtomicDir& out) {
  if (!reader.has_mesh()) {
    return InvalidArgumentError(reader.path() + ": OBJ frames need faces: give the mesh with --mesh MESH.obj");
  }
  const uint32_t V = reader.vertex_count(), F = reader.frame_count();
  const SourceInfo& info = reader.info();
  const bool keep_names = info.frame_names.size() == F;
  // Zero-padded numbers wide enough for every frame, from 1 as DCC tools do.
  const int width = std::max<int>(4, static_cast<int>(std::to_string(F).size()));
  std::vector<float> frame(size_t(V) * 3);
  for (uint32_t f = 0; f < F; ++f) {
    MCW_RETURN_IF_ERROR(reader.ReadFrames(f, 1, frame.data()));
    std::string name;
    if (keep_names) {
      name = info.frame_names[f];
    } else {
      std::string num = std::to_string(f + 1);
      name = std::string(width - std::min<int>(width, num.size()), '0') + num + ".obj";
    }
    MCW_RETURN_IF_ERROR(out.WriteFile(name, FormatObj(reader.mesh(), frame.data(), true)));
  }
  return Status::Ok();
}

}  // namespace mcw
