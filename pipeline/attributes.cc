// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The ATTR chunk (see attributes.h and docs/format.md, section 5.4).
//
// A value table is coded coordinate by coordinate as the difference from
// the previous value's same coordinate, with one adaptive signed model per
// coordinate: of the float32 bit patterns mapped to ordered integers
// (lossless), or of the grid integers (quantized). A per-corner index is
// coded as "no value", "the value this vertex had at its last corner", or
// the difference from the next value not used yet, which is what exporters
// write for a new corner.
#include "pipeline/attributes.h"

#include <algorithm>
#include <bit>
#include <cmath>

#include "pipeline/bytes.h"
#include "pipeline/entropy/range_coder.h"

namespace mcw {
namespace {

using entropy::BitModel;
using entropy::RangeDecoder;
using entropy::RangeEncoder;
using entropy::SIntModel;

constexpr uint8_t kFlagUvs = 1, kFlagNormals = 2;
constexpr uint32_t kMaxValues = 1u << 26;
// A decoded coordinate costs a range stream at least 0.0029 bit (the
// models' most skewed probability), so a table of N values of D >= 2
// coordinates needs more than N / 1356 bytes: a larger N is corrupt.
constexpr uint64_t kMaxValuesPerStreamByte = 2048;
constexpr size_t kMaxOverrun = 4;
constexpr uint32_t kStatementKinds = 5;

// Float32 bit patterns as integers in the floats' order (a self-inverse
// map): close floats of one sign get close integers.
int32_t OrderedBits(uint32_t b) {
  return static_cast<int32_t>(b & 0x80000000u ? b ^ 0x7FFFFFFFu : b);
}
uint32_t Wrap(uint32_t a, int32_t d) { return a + static_cast<uint32_t>(d); }

struct TableCode {
  uint32_t bits = 0;
  double origin[3] = {0, 0, 0}, step[3] = {0, 0, 0};
};

// The grid of a quantized table: its box, 2^bits - 1 steps per coordinate.
TableCode ChooseTableGrid(const std::vector<float>& values, size_t dims, uint32_t bits) {
  TableCode t;
  t.bits = bits;
  if (bits == 0 || values.empty()) return t;
  const double levels = double((uint64_t(1) << bits) - 1);
  for (size_t d = 0; d < dims; ++d) {
    double lo = values[d], hi = values[d];
    for (size_t i = d; i < values.size(); i += dims) {
      lo = std::min<double>(lo, values[i]);
      hi = std::max<double>(hi, values[i]);
    }
    t.origin[d] = lo;
    t.step[d] = (hi - lo) / levels;
  }
  return t;
}

// The integer a coordinate is coded as (its ordered bits, or its grid index).
int32_t CodedValue(const TableCode& t, size_t d, float x) {
  if (t.bits == 0) return OrderedBits(std::bit_cast<uint32_t>(x));
  if (!(t.step[d] > 0)) return 0;
  const double q = std::nearbyint((double(x) - t.origin[d]) / t.step[d]);
  return static_cast<int32_t>(std::clamp(q, 0.0, double((uint64_t(1) << t.bits) - 1)));
}

float DecodedValue(const TableCode& t, size_t d, int32_t v) {
  if (t.bits == 0)
    return std::bit_cast<float>(static_cast<uint32_t>(OrderedBits(static_cast<uint32_t>(v))));
  return static_cast<float>(t.origin[d] + double(v) * t.step[d]);
}

std::vector<uint8_t> EncodeValues(const std::vector<float>& values, size_t dims,
                                  const TableCode& t) {
  RangeEncoder rc;
  SIntModel models[3];
  uint32_t prev[3] = {0, 0, 0};
  for (size_t i = 0; i < values.size(); i += dims) {
    for (size_t d = 0; d < dims; ++d) {
      const uint32_t v = static_cast<uint32_t>(CodedValue(t, d, values[i + d]));
      models[d].Encode(rc, static_cast<int32_t>(v - prev[d]));
      prev[d] = v;
    }
  }
  return rc.Finish();
}

std::vector<uint8_t> EncodeCorners(const Mesh& mesh, const std::vector<uint32_t>& corners) {
  RangeEncoder rc;
  BitModel none, same;
  SIntModel delta;
  std::vector<uint32_t> last(mesh.vertex_count, MeshAttributes::kNone);
  int64_t next_new = 0;
  for (size_t c = 0; c < corners.size(); ++c) {
    const uint32_t idx = corners[c], v = mesh.face_vertices[c];
    rc.Encode(none, idx == MeshAttributes::kNone);
    if (idx == MeshAttributes::kNone) continue;
    const bool is_same = last[v] == idx;
    if (last[v] != MeshAttributes::kNone) rc.Encode(same, is_same);
    if (!is_same) delta.Encode(rc, static_cast<int32_t>(int64_t(idx) - next_new));
    last[v] = idx;
    next_new = std::max<int64_t>(next_new, int64_t(idx) + 1);
  }
  return rc.Finish();
}

void WriteTable(ByteWriter* w, const Mesh& mesh, const std::vector<float>& values,
                const std::vector<uint32_t>& corners, size_t dims, uint32_t bits,
                AttributeTableInfo* info) {
  const TableCode t = ChooseTableGrid(values, dims, bits);
  w->Var(values.size() / dims);
  w->U8(static_cast<uint8_t>(t.bits));
  if (t.bits > 0) {
    for (size_t d = 0; d < dims; ++d) w->F64(t.origin[d]);
    for (size_t d = 0; d < dims; ++d) w->F64(t.step[d]);
  }
  w->Blob(EncodeValues(values, dims, t));
  w->Blob(corners.empty() ? std::vector<uint8_t>() : EncodeCorners(mesh, corners));
  info->values = static_cast<uint32_t>(values.size() / dims);
  info->corners = static_cast<uint32_t>(std::count_if(
      corners.begin(), corners.end(), [](uint32_t i) { return i != MeshAttributes::kNone; }));
  info->bits = t.bits;
  std::copy(t.origin, t.origin + 3, info->origin);
  std::copy(t.step, t.step + 3, info->step);
}

Status ReadTable(ByteReader* r, const Mesh& mesh, size_t dims, const char* what,
                 std::vector<float>* values, std::vector<uint32_t>* corners,
                 AttributeTableInfo* info) {
  const std::string name = std::string("attributes: ") + what;
  const uint64_t n = r->Var();
  TableCode t;
  t.bits = r->U8();
  if (!r->ok()) return CorruptError(name + " table is cut off");
  if (n == 0 || n > kMaxValues)
    return CorruptError(name + ": " + std::to_string(n) + " values (1 .. 2^26 allowed)");
  if (t.bits > kMaxAttributeBits)
    return CorruptError(name + ": " + std::to_string(t.bits) + " bits (0 .. 24 allowed)");
  if (t.bits > 0) {
    for (size_t d = 0; d < dims; ++d) t.origin[d] = r->F64();
    for (size_t d = 0; d < dims; ++d) t.step[d] = r->F64();
    for (size_t d = 0; d < dims; ++d) {
      if (!std::isfinite(t.origin[d]) || !std::isfinite(t.step[d]) || !(t.step[d] >= 0)) {
        return CorruptError(name + ": grid origin or step is not a finite number (step >= 0)");
      }
    }
  }
  const uint8_t *vdata = nullptr, *cdata = nullptr;
  size_t vsize = 0, csize = 0;
  if (!r->Blob(&vdata, &vsize) || !r->Blob(&cdata, &csize))
    return CorruptError(name + " table is cut off");
  if (n > kMaxValuesPerStreamByte * vsize) {
    return CorruptError(name + ": " + std::to_string(n) + " values cannot be in a stream of " +
                        std::to_string(vsize) + " bytes");
  }
  // Values.
  const uint32_t max_q = t.bits > 0 ? uint32_t((uint64_t(1) << t.bits) - 1) : 0;
  values->resize(n * dims);
  {
    RangeDecoder rd(vdata, vsize);
    SIntModel models[3];
    uint32_t prev[3] = {0, 0, 0};
    for (uint64_t i = 0; i < n; ++i) {
      for (size_t d = 0; d < dims; ++d) {
        prev[d] = Wrap(prev[d], models[d].Decode(rd));
        if (t.bits > 0 && prev[d] > max_q) {
          return CorruptError(name + ": value " + std::to_string(i) + " is off its grid");
        }
        (*values)[i * dims + d] = DecodedValue(t, d, static_cast<int32_t>(prev[d]));
      }
      if (rd.overrun() > kMaxOverrun) return CorruptError(name + ": value stream ends early");
    }
  }
  // Corners.
  corners->clear();
  uint32_t valued = 0;
  if (csize > 0) {
    const size_t C = mesh.face_vertices.size();
    corners->resize(C);
    RangeDecoder rd(cdata, csize);
    BitModel none, same;
    SIntModel delta;
    std::vector<uint32_t> last(mesh.vertex_count, MeshAttributes::kNone);
    int64_t next_new = 0;
    for (size_t c = 0; c < C; ++c) {
      const uint32_t v = mesh.face_vertices[c];
      if (rd.Decode(none)) {
        (*corners)[c] = MeshAttributes::kNone;
      } else {
        int64_t idx = 0;
        if (last[v] != MeshAttributes::kNone && rd.Decode(same)) {
          idx = last[v];
        } else {
          idx = next_new + delta.Decode(rd);
          if (idx < 0 || uint64_t(idx) >= n) {
            return CorruptError(name + ": corner " + std::to_string(c) + " uses value " +
                                std::to_string(idx) + " of " + std::to_string(n) +
                                " (index out of range)");
          }
        }
        (*corners)[c] = static_cast<uint32_t>(idx);
        last[v] = static_cast<uint32_t>(idx);
        next_new = std::max<int64_t>(next_new, idx + 1);
        ++valued;
      }
      if (rd.overrun() > kMaxOverrun) return CorruptError(name + ": corner stream ends early");
    }
  }
  info->values = static_cast<uint32_t>(n);
  info->corners = valued;
  info->bits = t.bits;
  std::copy(t.origin, t.origin + 3, info->origin);
  std::copy(t.step, t.step + 3, info->step);
  return Status::Ok();
}

Status ValidateCorners(const std::vector<uint32_t>& corners, size_t values, size_t corner_count,
                       const char* what, const std::string& name) {
  if (!corners.empty() && corners.size() != corner_count) {
    return InvalidArgumentError(name + ": " + std::to_string(corners.size()) + " " + what +
                                " corners for a mesh of " + std::to_string(corner_count));
  }
  for (uint32_t i : corners) {
    if (i != MeshAttributes::kNone && i >= values) {
      return InvalidArgumentError(name + ": a corner uses " + what + " " + std::to_string(i) +
                                  " of " + std::to_string(values));
    }
  }
  if (!corners.empty() && values == 0)
    return InvalidArgumentError(name + ": " + what + " corners without values");
  return Status::Ok();
}

}  // namespace

Status ValidateAttributes(const Mesh& mesh, const MeshAttributes& a, const std::string& name) {
  if (a.uvs.size() % 2 != 0 || a.normals.size() % 3 != 0) {
    return InvalidArgumentError(name + ": attribute tables of incomplete values");
  }
  if (a.uvs.size() / 2 > kMaxValues || a.normals.size() / 3 > kMaxValues) {
    return InvalidArgumentError(name + ": more than 2^26 UVs or normals");
  }
  MCW_RETURN_IF_ERROR(
      ValidateCorners(a.uv_corners, a.uvs.size() / 2, mesh.face_vertices.size(), "UV", name));
  MCW_RETURN_IF_ERROR(ValidateCorners(a.normal_corners, a.normals.size() / 3,
                                      mesh.face_vertices.size(), "normal", name));
  uint32_t before = 0;
  for (const MeshAttributes::Statement& s : a.statements) {
    if (s.before_face < before || s.before_face > mesh.face_count() ||
        uint32_t(s.kind) >= kStatementKinds) {
      return InvalidArgumentError(name + ": statements out of face order or of an unknown kind");
    }
    before = s.before_face;
  }
  return Status::Ok();
}

std::vector<uint8_t> SerializeAttributes(const Mesh& mesh, const MeshAttributes& a, uint32_t bits,
                                         AttributesLayout* layout) {
  AttributesLayout local;
  AttributesLayout& l = layout ? *layout : local;
  l = AttributesLayout();
  ByteWriter w;
  w.U8(static_cast<uint8_t>((a.uvs.empty() ? 0 : kFlagUvs) |
                            (a.normals.empty() ? 0 : kFlagNormals)));
  w.Var(a.statements.size());
  for (const MeshAttributes::Statement& s : a.statements) {
    w.Var(s.before_face);
    w.U8(static_cast<uint8_t>(s.kind));
    w.Str(s.value);
  }
  l.statements = static_cast<uint32_t>(a.statements.size());
  if (!a.uvs.empty()) WriteTable(&w, mesh, a.uvs, a.uv_corners, 2, bits, &l.uvs);
  if (!a.normals.empty()) WriteTable(&w, mesh, a.normals, a.normal_corners, 3, bits, &l.normals);
  return std::move(w.data());
}

Status ParseAttributes(const uint8_t* data, size_t size, const Mesh& mesh, MeshAttributes* a,
                       AttributesLayout* layout) {
  *a = MeshAttributes();
  *layout = AttributesLayout();
  ByteReader r(data, size);
  const uint8_t flags = r.U8();
  const uint64_t count = r.Var();
  if (!r.ok()) return CorruptError("attributes: chunk is cut off");
  if (flags & ~(kFlagUvs | kFlagNormals))
    return CorruptError("attributes: unknown flags " + std::to_string(flags));
  if (count > r.remaining() / 3)
    return CorruptError("attributes: " + std::to_string(count) + " statements cannot fit");
  uint64_t before = 0;
  for (uint64_t i = 0; i < count; ++i) {
    MeshAttributes::Statement s;
    const uint64_t face = r.Var();
    const uint8_t kind = r.U8();
    const uint8_t* v = nullptr;
    size_t vn = 0;
    if (!r.Blob(&v, &vn))
      return CorruptError("attributes: statement " + std::to_string(i) + " is cut off");
    if (kind >= kStatementKinds)
      return CorruptError("attributes: statement " + std::to_string(i) + " of unknown kind");
    if (face < before || face > mesh.face_count()) {
      return CorruptError("attributes: statement " + std::to_string(i) + " before face " +
                          std::to_string(face) + " (out of order or past the last face)");
    }
    before = face;
    s.before_face = static_cast<uint32_t>(face);
    s.kind = static_cast<MeshAttributes::Kind>(kind);
    s.value.assign(reinterpret_cast<const char*>(v), vn);
    a->statements.push_back(std::move(s));
  }
  layout->statements = static_cast<uint32_t>(count);
  if (flags & kFlagUvs)
    MCW_RETURN_IF_ERROR(ReadTable(&r, mesh, 2, "UV", &a->uvs, &a->uv_corners, &layout->uvs));
  if (flags & kFlagNormals) {
    MCW_RETURN_IF_ERROR(
        ReadTable(&r, mesh, 3, "normal", &a->normals, &a->normal_corners, &layout->normals));
  }
  if (!r.ok() || r.remaining() != 0) return CorruptError("attributes: bytes after the last table");
  return Status::Ok();
}

}  // namespace mcw
