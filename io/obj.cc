// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// OBJ meshes and folders of OBJ frames.
//
// A mesh is read from `v` and `f` statements: positions in file order
// (vertex order is the animation's identity, so it is never changed) and faces
// as given, polygons included. Its static attributes come with it
// (MeshAttributes: `vt`, `vn`, each corner's indices into them, and the
// `mtllib`, `o`, `g`, `usemtl`, `s` statements at their face positions);
// every other statement is named in a warning, never dropped silently. An OBJ frame folder is one
// OBJ per frame, ordered by a natural sort of the file names (frame_2.obj before frame_10.obj);
// every frame must have the same faces as the first, else the error names the first file and line
// that differ.
#include <dirent.h>
#include <sys/stat.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <string_view>

#include "io/file.h"
#include "io/reader_base.h"

namespace mcw {
namespace {

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

const char* SkipSpace(const char* p, const char* end) {
  while (p < end && IsSpace(*p)) ++p;
  return p;
}

// The keyword of an OBJ statement: the first word of the line.
std::string_view Keyword(const char* q, const char* eol) {
  const char* k = q;
  while (k < eol && !IsSpace(*k)) ++k;
  return std::string_view(q, size_t(k - q));
}

// The rest of a statement's line after its keyword, without the spaces
// around it (a `\r` of a CRLF file included).
std::string StatementValue(const char* q, const char* eol) {
  q = SkipSpace(q, eol);
  const char* e = eol;
  while (e > q && IsSpace(e[-1])) --e;
  return std::string(q, size_t(e - q));
}

// The named statements a mesh keeps (MeshAttributes::Statement), by keyword.
bool StatementKind(std::string_view keyword, MeshAttributes::Kind* kind) {
  using K = MeshAttributes::Kind;
  if (keyword == "mtllib")
    *kind = K::kMaterialLibrary;
  else if (keyword == "o")
    *kind = K::kObject;
  else if (keyword == "g")
    *kind = K::kGroup;
  else if (keyword == "usemtl")
    *kind = K::kMaterial;
  else if (keyword == "s")
    *kind = K::kSmoothing;
  else
    return false;
  return true;
}

// Reads up to `count` floats of a `vt`/`vn` line into out, at least
// `required` of them (the missing ones are 0). Returns how many were there,
// or -1 for too few or a number that is not finite.
int ParseFloats(const char*& q, const char* eol, float* out, int count, int required) {
  int got = 0;
  for (; got < count; ++got) {
    q = SkipSpace(q, eol);
    if (q >= eol || *q == '#') break;
    if (*q == '+') ++q;
    std::from_chars_result r = std::from_chars(q, eol, out[got]);
    if (r.ec != std::errc() || !std::isfinite(out[got])) return -1;
    q = r.ptr;
  }
  for (int k = got; k < count; ++k) out[k] = 0;
  return got >= required ? got : -1;
}

// One index of a face corner's `vt` or `vn` part: 1-based, or negative
// (relative to the `count` values read so far); kNone when empty.
Status CornerIndex(std::string_view field, int64_t count, const std::string& where,
                   const char* what, uint32_t* out) {
  *out = MeshAttributes::kNone;
  if (field.empty()) return Status::Ok();
  int64_t idx = 0;
  auto [ptr, ec] = std::from_chars(field.data(), field.data() + field.size(), idx);
  if (ec != std::errc() || ptr != field.data() + field.size())
    return BadInputError(where + ": bad " + what + " index");
  if (idx < 0) idx = count + idx + 1;
  if (idx <= 0 || idx > 0xfffffffeLL) {
    return BadInputError(where + ": " + what + " index " + std::to_string(idx) + " out of range");
  }
  *out = static_cast<uint32_t>(idx - 1);
  return Status::Ok();
}

// Statements an OBJ may hold that a mesh does not keep: counted per keyword
// for one warning each (ParseObjText).
struct Unkept {
  std::string keyword;
  size_t count = 0, first_line = 0;
};

void CountUnkept(std::string_view keyword, size_t line, std::vector<Unkept>* unkept) {
  for (Unkept& u : *unkept) {
    if (u.keyword == keyword) {
      ++u.count;
      return;
    }
  }
  unkept->push_back({std::string(keyword), 1, line});
}

// Checks the corners' `vt`/`vn` indices against the tables (an absolute
// index may name a value written after the face), and drops a per-corner
// array that names nothing.
Status FinishCorners(const std::string& path, size_t values, const char* what,
                     std::vector<uint32_t>* corners) {
  bool any = false;
  for (size_t c = 0; c < corners->size(); ++c) {
    const uint32_t i = (*corners)[c];
    if (i == MeshAttributes::kNone) continue;
    if (i >= values) {
      return BadInputError(path + ": a face corner uses " + what + " " + std::to_string(i + 1) +
                           ", the file has " + std::to_string(values));
    }
    any = true;
  }
  if (!any) corners->clear();
  return Status::Ok();
}

// One OBJ text's parse (ParseObjText), statement by statement: the state
// carried from line to line. `reference`, when set, is the mesh the faces
// are checked against instead of stored.
class ObjParser {
 public:
  ObjParser(const std::string& path, const Mesh* reference, ObjMesh* out)
      : path_(path), reference_(reference), out_(out), attr_(out->attributes) {
    out->positions.clear();
    out->mesh = Mesh();
    out->attributes = MeshAttributes();
  }

  // The line [p, eol), the next one of the text.
  Status Line(const char* p, const char* eol);
  // After the last line: the counts checked, the per-corner arrays closed,
  // the unkept statements named in `warnings` (when given), the mesh checked.
  Status Finish(std::vector<std::string>* warnings);

 private:
  std::string Where() const { return path_ + ":" + std::to_string(line_); }
  Status Vertex(const char* q, const char* eol);
  Status Uv(const char* q, const char* eol);
  Status Normal(const char* q, const char* eol);
  Status Face(const char* q, const char* eol);
  // One face corner: v, v/vt, v//vn or v/vt/vn.
  Status Corner(std::string_view token);
  // The corner's `vt`/`vn` indices (kNone: none) into the per-corner arrays.
  void AddCornerAttributes(uint32_t uv, uint32_t normal);
  // The face just read: stored, or checked against the reference's.
  Status KeepOrCheckFace();
  Status CloseCornerArrays();
  void Warn(std::vector<std::string>* warnings) const;

  const std::string& path_;
  const Mesh* const reference_;
  ObjMesh* const out_;
  MeshAttributes& attr_;
  size_t line_ = 0;
  std::vector<uint32_t> corners_;  // the current face's
  std::vector<Unkept> unkept_;
  size_t face_index_ = 0, nonzero_w_ = 0, nonzero_w_line_ = 0;
  bool has_uv_corners_ = false, has_normal_corners_ = false;
  size_t corners_before_ = 0;  // corners of the faces before this one
};

Status ObjParser::Line(const char* p, const char* eol) {
  ++line_;
  const char* q = SkipSpace(p, eol);
  const std::string_view keyword = Keyword(q, eol);
  q += keyword.size();
  MeshAttributes::Kind kind;
  if (keyword == "v") return Vertex(q, eol);
  if (keyword == "vt") return Uv(q, eol);
  if (keyword == "vn") return Normal(q, eol);
  if (keyword == "f") return Face(q, eol);
  if (StatementKind(keyword, &kind)) {
    attr_.statements.push_back({static_cast<uint32_t>(face_index_), kind, StatementValue(q, eol)});
  } else if (!keyword.empty() && keyword[0] != '#') {
    CountUnkept(keyword, line_, &unkept_);
  }
  return Status::Ok();
}

Status ObjParser::Vertex(const char* q, const char* eol) {
  float xyz[3];
  for (int k = 0; k < 3; ++k) {
    q = SkipSpace(q, eol);
    // from_chars refuses a leading '+', which some exporters write.
    if (q < eol && *q == '+') ++q;
    std::from_chars_result r = std::from_chars(q, eol, xyz[k]);
    if (r.ec == std::errc::result_out_of_range)
      return BadInputError(Where() + ": coordinate out of float range");
    if (r.ec != std::errc()) return BadInputError(Where() + ": `v` needs three numbers");
    if (!std::isfinite(xyz[k])) return BadInputError(Where() + ": NaN or infinite coordinate");
    q = r.ptr;
  }
  out_->positions.insert(out_->positions.end(), xyz, xyz + 3);
  return Status::Ok();
}

Status ObjParser::Uv(const char* q, const char* eol) {
  float uvw[3];
  if (ParseFloats(q, eol, uvw, 3, 1) < 0)
    return BadInputError(Where() + ": `vt` needs one to three finite numbers");
  if (uvw[2] != 0 && nonzero_w_++ == 0) nonzero_w_line_ = line_;
  attr_.uvs.insert(attr_.uvs.end(), uvw, uvw + 2);
  return Status::Ok();
}

Status ObjParser::Normal(const char* q, const char* eol) {
  float xyz[3];
  if (ParseFloats(q, eol, xyz, 3, 3) < 0)
    return BadInputError(Where() + ": `vn` needs three finite numbers");
  attr_.normals.insert(attr_.normals.end(), xyz, xyz + 3);
  return Status::Ok();
}

Status ObjParser::Face(const char* q, const char* eol) {
  corners_.clear();
  while (true) {
    q = SkipSpace(q, eol);
    if (q >= eol || *q == '#') break;
    const char* token_end = q;
    while (token_end < eol && !IsSpace(*token_end)) ++token_end;
    MCW_RETURN_IF_ERROR(Corner(std::string_view(q, size_t(token_end - q))));
    q = token_end;
  }
  if (corners_.size() < 3) return BadInputError(Where() + ": face with fewer than 3 corners");
  MCW_RETURN_IF_ERROR(KeepOrCheckFace());
  corners_before_ += corners_.size();
  ++face_index_;
  return Status::Ok();
}

Status ObjParser::Corner(std::string_view token) {
  const size_t s1 = token.find('/');
  const size_t s2 = s1 == std::string_view::npos ? s1 : token.find('/', s1 + 1);
  const char* const v_end = token.data() + std::min(token.size(), s1);
  int64_t idx = 0;
  auto [ptr, ec] = std::from_chars(token.data(), v_end, idx);
  if (ec != std::errc() || ptr != v_end) return BadInputError(Where() + ": bad face index");
  uint32_t uv = MeshAttributes::kNone, normal = MeshAttributes::kNone;
  if (s1 != std::string_view::npos) {
    const int64_t uv_count = static_cast<int64_t>(attr_.uvs.size() / 2);
    const int64_t normal_count = static_cast<int64_t>(attr_.normals.size() / 3);
    const std::string_view vt_field =
        token.substr(s1 + 1, s2 == std::string_view::npos ? token.npos : s2 - s1 - 1);
    MCW_RETURN_IF_ERROR(CornerIndex(vt_field, uv_count, Where(), "`vt`", &uv));
    if (s2 != std::string_view::npos) {
      MCW_RETURN_IF_ERROR(
          CornerIndex(token.substr(s2 + 1), normal_count, Where(), "`vn`", &normal));
    }
  }
  const int64_t vcount = static_cast<int64_t>(out_->positions.size() / 3);
  if (idx < 0) idx = vcount + idx + 1;  // relative: -1 is the last vertex so far
  if (idx <= 0)
    return BadInputError(Where() + ": face index " + std::to_string(idx) + " out of range");
  if (idx > 0xffffffffLL) return BadInputError(Where() + ": face index too large");
  corners_.push_back(static_cast<uint32_t>(idx - 1));
  AddCornerAttributes(uv, normal);
  return Status::Ok();
}

void ObjParser::AddCornerAttributes(uint32_t uv, uint32_t normal) {
  // Per-corner arrays start at the first corner with a value (the corners
  // before it get kNone).
  const size_t corner = corners_before_ + corners_.size() - 1;
  if (uv != MeshAttributes::kNone && !has_uv_corners_) {
    has_uv_corners_ = true;
    attr_.uv_corners.assign(corner, MeshAttributes::kNone);
  }
  if (normal != MeshAttributes::kNone && !has_normal_corners_) {
    has_normal_corners_ = true;
    attr_.normal_corners.assign(corner, MeshAttributes::kNone);
  }
  if (has_uv_corners_) attr_.uv_corners.push_back(uv);
  if (has_normal_corners_) attr_.normal_corners.push_back(normal);
}

Status ObjParser::KeepOrCheckFace() {
  if (!reference_) {
    out_->mesh.AddFace(corners_.data(), static_cast<uint32_t>(corners_.size()));
    return Status::Ok();
  }
  if (face_index_ >= reference_->face_count()) {
    return BadInputError(Where() + ": face " + std::to_string(face_index_ + 1) +
                         " is not in the first frame (frames must share their faces)");
  }
  const uint32_t n = reference_->face_size(face_index_);
  if (n != corners_.size() ||
      !std::equal(corners_.begin(), corners_.end(), reference_->face(face_index_))) {
    return BadInputError(Where() + ": face " + std::to_string(face_index_ + 1) +
                         " differs from the first frame's (frames must share their faces)");
  }
  return Status::Ok();
}

Status ObjParser::Finish(std::vector<std::string>* warnings) {
  out_->mesh.vertex_count = static_cast<uint32_t>(out_->positions.size() / 3);
  if (reference_ && face_index_ != reference_->face_count()) {
    return BadInputError(Where() + ": has " + std::to_string(face_index_) +
                         " faces, the first frame has " + std::to_string(reference_->face_count()) +
                         " (frames must share their faces)");
  }
  if (out_->mesh.vertex_count == 0) return BadInputError(path_ + ": no vertices (`v` lines)");
  MCW_RETURN_IF_ERROR(CloseCornerArrays());
  if (warnings) Warn(warnings);
  if (reference_) {
    out_->mesh.face_offsets = reference_->face_offsets;
    out_->mesh.face_vertices = reference_->face_vertices;
  }
  return ValidateMesh(out_->mesh, path_);
}

// Per-corner arrays cover every corner (corners after the last valued one
// get kNone), and name values the file has.
Status ObjParser::CloseCornerArrays() {
  const size_t corner_count = corners_before_;
  if (!attr_.uv_corners.empty()) attr_.uv_corners.resize(corner_count, MeshAttributes::kNone);
  if (!attr_.normal_corners.empty())
    attr_.normal_corners.resize(corner_count, MeshAttributes::kNone);
  MCW_RETURN_IF_ERROR(FinishCorners(path_, attr_.uvs.size() / 2, "`vt`", &attr_.uv_corners));
  return FinishCorners(path_, attr_.normals.size() / 3, "`vn`", &attr_.normal_corners);
}

void ObjParser::Warn(std::vector<std::string>* warnings) const {
  if (nonzero_w_ > 0) {
    warnings->push_back(path_ + ": " + std::to_string(nonzero_w_) +
                        " `vt` with a third coordinate w other than 0 " + "(first at line " +
                        std::to_string(nonzero_w_line_) + "): w is not kept");
  }
  for (const Unkept& u : unkept_) {
    warnings->push_back(path_ + ": " + std::to_string(u.count) + " `" + u.keyword + "` statement" +
                        (u.count == 1 ? "" : "s") + " (first at line " +
                        std::to_string(u.first_line) +
                        ") not kept: only v, vt, vn, f, mtllib, o, g, usemtl and s are");
  }
}

// Parses one OBJ text: positions, faces and the static attributes (`vt`,
// `vn`, the corners' indices into them, `mtllib`/`o`/`g`/`usemtl`/`s`). With
// `reference` set, faces are not stored but checked against it (the first
// frame of a folder), so a changed face is reported at its own line. Every
// other statement is counted into one warning per keyword (`warnings`, when
// given); comments and blank lines are not data and are not reported.
Status ParseObjText(const std::string& text, const std::string& path, const Mesh* reference,
                    ObjMesh* out, std::vector<std::string>* warnings) {
  ObjParser parser(path, reference, out);
  const char* p = text.data();
  const char* const end = p + text.size();
  while (p < end) {
    const char* eol = static_cast<const char*>(std::memchr(p, '\n', size_t(end - p)));
    if (!eol) eol = end;
    MCW_RETURN_IF_ERROR(parser.Line(p, eol));
    p = eol + (eol < end ? 1 : 0);
  }
  return parser.Finish(warnings);
}

// Natural order: digit runs compare by value, so "f2" < "f10".
bool NaturalLess(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) &&
        std::isdigit(static_cast<unsigned char>(b[j]))) {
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
      if (::stat(JoinPath(dir, name).c_str(), &st) == 0 && S_ISREG(st.st_mode))
        names.push_back(name);
    }
    ::closedir(d);
    if (names.empty()) return BadInputError(dir + ": no frames (no .obj files in the folder)");
    std::sort(names.begin(), names.end(), NaturalLess);
    if (names.size() > 0xffffffffu) return BadInputError(dir + ": too many frames");
    files_ = names;
    ObjMesh first;
    MCW_ASSIGN_OR_RETURN(std::string text, ReadFileToString(JoinPath(dir, files_[0])));
    MCW_RETURN_IF_ERROR(ParseObjText(text, JoinPath(dir, files_[0]), nullptr, &first, &warnings_));
    mesh_ = std::move(first.mesh);
    attributes_ = std::move(first.attributes);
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
      MCW_RETURN_IF_ERROR(ParseObjText(text, file, &mesh_, &frame, nullptr));
      if (frame.mesh.vertex_count != vertex_count_) {
        return BadInputError(file + ": has " + std::to_string(frame.mesh.vertex_count) +
                             " vertices, " + files_[0] + " has " + std::to_string(vertex_count_));
      }
      CheckSameAttributes(f, frame.attributes);
      std::copy(frame.positions.begin(), frame.positions.end(),
                out + size_t(f - first) * vertex_count_ * 3);
    }
    return Status::Ok();
  }

 private:
  // The first frame's attributes are the sequence's: a later frame whose
  // tables or statements differ in count is named in a warning, once.
  void CheckSameAttributes(uint32_t f, const MeshAttributes& a) {
    if (attributes_differ_warned_) return;
    const MeshAttributes& k = attributes_;
    if (a.uvs.size() == k.uvs.size() && a.normals.size() == k.normals.size() &&
        a.uv_corners.size() == k.uv_corners.size() &&
        a.normal_corners.size() == k.normal_corners.size() &&
        a.statements.size() == k.statements.size()) {
      return;
    }
    attributes_differ_warned_ = true;
    warnings_.push_back(
        JoinPath(path_, files_[f]) + ": its vt/vn/statement counts (" +
        std::to_string(a.uvs.size() / 2) + "/" + std::to_string(a.normals.size() / 3) + "/" +
        std::to_string(a.statements.size()) + ") differ from " + files_[0] + "'s (" +
        std::to_string(k.uvs.size() / 2) + "/" + std::to_string(k.normals.size() / 3) + "/" +
        std::to_string(k.statements.size()) + "): only the first frame's attributes are kept");
  }

  std::vector<std::string> files_;
  bool attributes_differ_warned_ = false;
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
  MCW_RETURN_IF_ERROR(ParseObjText(text, path, nullptr, &m, &m.warnings));
  return m;
}

StatusOr<std::unique_ptr<FrameReader>> OpenObjFrames(const std::string& dir) {
  auto r = std::make_unique<ObjFramesReader>();
  MCW_RETURN_IF_ERROR(r->Open(dir));
  return std::unique_ptr<FrameReader>(std::move(r));
}

void AppendIndex(std::string* s, uint32_t i) {
  char buf[16];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, i + 1);
  s->append(buf, ptr);
}

void AppendTable(std::string* s, const char* keyword, const std::vector<float>& values,
                 size_t width) {
  for (size_t i = 0; i + width <= values.size(); i += width) {
    *s += keyword;
    for (size_t k = 0; k < width; ++k) {
      *s += ' ';
      AppendFloat(s, values[i + k]);
    }
    *s += '\n';
  }
}

// `KEYWORD VALUE`, on one line: a line break inside a value (a glTF
// material name may hold one) is written as a space.
void AppendStatement(std::string* s, const MeshAttributes::Statement& st) {
  static constexpr const char* kKeyword[] = {"mtllib", "o", "g", "usemtl", "s"};
  const size_t k = static_cast<size_t>(st.kind);
  *s += k < 5 ? kKeyword[k] : "#";
  if (!st.value.empty()) {
    *s += ' ';
    for (char c : st.value) *s += (c == '\n' || c == '\r') ? ' ' : c;
  }
  *s += '\n';
}

std::string FormatObj(const Mesh& mesh, const MeshAttributes* attributes, const float* positions,
                      bool with_faces) {
  static const MeshAttributes kNone;
  const MeshAttributes& a = attributes ? *attributes : kNone;
  std::string s;
  s.reserve(size_t(mesh.vertex_count) * 36 + mesh.face_vertices.size() * 8 + a.uvs.size() * 12 +
            a.normals.size() * 12);
  s += "# written by mcw\n";
  // The statements before the first face that lead the file as exporters
  // write them (`mtllib`, `o`) come before the tables; the rest at their
  // face positions. Either way they keep their order.
  size_t next = 0;
  while (next < a.statements.size() && a.statements[next].before_face == 0 &&
         (a.statements[next].kind == MeshAttributes::Kind::kMaterialLibrary ||
          a.statements[next].kind == MeshAttributes::Kind::kObject)) {
    AppendStatement(&s, a.statements[next++]);
  }
  for (uint32_t v = 0; v < mesh.vertex_count; ++v) {
    s += "v ";
    AppendFloat(&s, positions[3 * v]);
    s += ' ';
    AppendFloat(&s, positions[3 * v + 1]);
    s += ' ';
    AppendFloat(&s, positions[3 * v + 2]);
    s += '\n';
  }
  AppendTable(&s, "vt", a.uvs, 2);
  AppendTable(&s, "vn", a.normals, 3);
  if (with_faces) {
    const bool uvs = a.uv_corners.size() == mesh.face_vertices.size();
    const bool normals = a.normal_corners.size() == mesh.face_vertices.size();
    for (size_t f = 0; f < mesh.face_count(); ++f) {
      while (next < a.statements.size() && a.statements[next].before_face <= f)
        AppendStatement(&s, a.statements[next++]);
      s += 'f';
      const uint32_t* c = mesh.face(f);
      for (uint32_t k = 0; k < mesh.face_size(f); ++k) {
        const size_t corner = mesh.face_offsets[f] + k;
        const uint32_t uv = uvs ? a.uv_corners[corner] : MeshAttributes::kNone;
        const uint32_t normal = normals ? a.normal_corners[corner] : MeshAttributes::kNone;
        s += ' ';
        AppendIndex(&s, c[k]);
        if (uv != MeshAttributes::kNone || normal != MeshAttributes::kNone) s += '/';
        if (uv != MeshAttributes::kNone) AppendIndex(&s, uv);
        if (normal != MeshAttributes::kNone) {
          s += '/';
          AppendIndex(&s, normal);
        }
      }
      s += '\n';
    }
  }
  while (next < a.statements.size()) AppendStatement(&s, a.statements[next++]);
  return s;
}

Status WriteObj(const std::string& path, const Mesh& mesh, const float* positions, bool overwrite,
                const MeshAttributes* attributes) {
  MCW_ASSIGN_OR_RETURN(AtomicFile out, AtomicFile::Create(path, overwrite));
  std::string text = FormatObj(mesh, attributes, positions, true);
  MCW_RETURN_IF_ERROR(out.Write(text.data(), text.size()));
  return out.Commit();
}

Status WriteObjFrames(FrameReader& reader, AtomicDir& out) {
  if (!reader.has_mesh()) {
    return InvalidArgumentError(reader.path() +
                                ": OBJ frames need faces: give the mesh with --mesh MESH.obj");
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
    MCW_RETURN_IF_ERROR(
        out.WriteFile(name, FormatObj(reader.mesh(), &reader.attributes(), frame.data(), true)));
  }
  return Status::Ok();
}

}  // namespace mcw
