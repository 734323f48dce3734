// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The attributes chunks (see attributes.h and docs/format.md, 5.4 and 5.5).
//
// Coding 0 (ATTR, read only since format 1.2; coding 1 is further down). A
// value table is coded coordinate by coordinate as the difference from the
// previous value's same coordinate, with one adaptive signed model per
// coordinate: of the float32 bit patterns mapped to ordered integers
// (lossless), or of the grid integers (quantized). A per-corner index is
// coded as "no value", "the value this vertex had at its last corner", or
// the difference from the next value not used yet, which is what exporters
// write for a new corner.
#include "pipeline/entropy/attributes.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <string>
#include <type_traits>
#include <unordered_map>

#include "pipeline/format/bytes.h"
#include "pipeline/entropy/range_coder.h"

namespace mcw {
namespace {

using entropy::BitModel;
using entropy::kDecodes;
using entropy::RangeDecoder;
using entropy::RangeEncoder;
using entropy::SIntModel;
using entropy::UIntModel;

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

// Coding 0 (chunk ATTR, format 1.1), written once for both directions as a
// template over the coder (as coding 1 below): the encoder passes the true
// values and indices, the decoder fills them in (pre-sized) and checks them.
template <class Coder, class T>
using TableRef = std::conditional_t<kDecodes<Coder>, std::vector<T>&, const std::vector<T>&>;

// The values: per coordinate, the difference of its coded integer (its grid
// index, or its ordered bits) from the previous value's.
template <class Coder>
Status CodeValues(Coder& rc, const TableCode& t, size_t dims, const std::string& name,
                  TableRef<Coder, float> values) {
  const uint32_t max_q = t.bits > 0 ? uint32_t((uint64_t(1) << t.bits) - 1) : 0;
  SIntModel models[3];
  uint32_t prev[3] = {0, 0, 0};
  for (size_t i = 0; i < values.size(); i += dims) {
    for (size_t d = 0; d < dims; ++d) {
      uint32_t in = 0;  // decoding: a placeholder
      if constexpr (!kDecodes<Coder>) in = static_cast<uint32_t>(CodedValue(t, d, values[i + d]));
      prev[d] = Wrap(prev[d], models[d].Code(rc, static_cast<int32_t>(in - prev[d])));
      if constexpr (kDecodes<Coder>) {
        if (t.bits > 0 && prev[d] > max_q) {
          return CorruptError(name + ": value " + std::to_string(i / dims) + " is off its grid");
        }
        values[i + d] = DecodedValue(t, d, static_cast<int32_t>(prev[d]));
      }
    }
    if constexpr (kDecodes<Coder>)
      if (rc.overrun() > kMaxOverrun) return CorruptError(name + ": value stream ends early");
  }
  return Status::Ok();
}

// The corner indices: per corner "none", else "the vertex's last index" (when
// it has one), else the index as a difference from the next unused one.
template <class Coder>
Status CodeCorners(Coder& rc, const Mesh& mesh, uint64_t n, const std::string& name,
                   TableRef<Coder, uint32_t> corners) {
  BitModel none, same;
  SIntModel delta;
  std::vector<uint32_t> last(mesh.vertex_count, MeshAttributes::kNone);
  int64_t next_new = 0;
  for (size_t c = 0; c < corners.size(); ++c) {
    const uint32_t v = mesh.face_vertices[c];
    const uint32_t in = corners[c];  // decoding: a placeholder
    if (rc.Code(none, in == MeshAttributes::kNone)) {
      if constexpr (kDecodes<Coder>) corners[c] = MeshAttributes::kNone;
    } else {
      int64_t idx = 0;
      if (last[v] != MeshAttributes::kNone && rc.Code(same, last[v] == in)) {
        idx = last[v];
      } else {
        idx = next_new + delta.Code(rc, static_cast<int32_t>(int64_t(in) - next_new));
        if constexpr (kDecodes<Coder>) {
          if (idx < 0 || uint64_t(idx) >= n) {
            return CorruptError(name + ": corner " + std::to_string(c) + " uses value " +
                                std::to_string(idx) + " of " + std::to_string(n) +
                                " (index out of range)");
          }
        }
      }
      if constexpr (kDecodes<Coder>) corners[c] = static_cast<uint32_t>(idx);
      last[v] = static_cast<uint32_t>(idx);
      next_new = std::max<int64_t>(next_new, idx + 1);
    }
    if constexpr (kDecodes<Coder>)
      if (rc.overrun() > kMaxOverrun) return CorruptError(name + ": corner stream ends early");
  }
  return Status::Ok();
}

// A table's N, bits and grid (both codings).
TableCode WriteTableHead(ByteWriter* w, const std::vector<float>& values, size_t dims,
                         uint32_t bits) {
  const TableCode t = ChooseTableGrid(values, dims, bits);
  w->Var(values.size() / dims);
  w->U8(static_cast<uint8_t>(t.bits));
  if (t.bits > 0) {
    for (size_t d = 0; d < dims; ++d) w->F64(t.origin[d]);
    for (size_t d = 0; d < dims; ++d) w->F64(t.step[d]);
  }
  return t;
}

Status ReadTableHead(ByteReader* r, size_t dims, const std::string& name, uint64_t* count,
                     TableCode* code) {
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
  *count = n;
  *code = t;
  return Status::Ok();
}

void FillTableInfo(const TableCode& t, uint64_t n, const std::vector<uint32_t>& corners,
                   AttributeTableInfo* info) {
  info->values = static_cast<uint32_t>(n);
  info->corners = static_cast<uint32_t>(std::count_if(
      corners.begin(), corners.end(), [](uint32_t i) { return i != MeshAttributes::kNone; }));
  info->bits = t.bits;
  std::copy(t.origin, t.origin + 3, info->origin);
  std::copy(t.step, t.step + 3, info->step);
}

void WriteTable(ByteWriter* w, const Mesh& mesh, const std::vector<float>& values,
                const std::vector<uint32_t>& corners, size_t dims, uint32_t bits,
                AttributeTableInfo* info) {
  const TableCode t = WriteTableHead(w, values, dims, bits);
  // The encoder's side of each syntax reports nothing (only decoding checks).
  RangeEncoder values_rc;
  (void)CodeValues(values_rc, t, dims, std::string(), values);
  w->Blob(values_rc.Finish());
  if (corners.empty()) {
    w->Blob(std::vector<uint8_t>());
  } else {
    RangeEncoder corners_rc;
    (void)CodeCorners(corners_rc, mesh, values.size() / dims, std::string(), corners);
    w->Blob(corners_rc.Finish());
  }
  FillTableInfo(t, values.size() / dims, corners, info);
}

Status ReadTable(ByteReader* r, const Mesh& mesh, size_t dims, const char* what,
                 std::vector<float>* values, std::vector<uint32_t>* corners,
                 AttributeTableInfo* info) {
  const std::string name = std::string("attributes: ") + what;
  TableCode t;
  uint64_t n = 0;
  MCW_RETURN_IF_ERROR(ReadTableHead(r, dims, name, &n, &t));
  const uint8_t *vdata = nullptr, *cdata = nullptr;
  size_t vsize = 0, csize = 0;
  if (!r->Blob(&vdata, &vsize) || !r->Blob(&cdata, &csize))
    return CorruptError(name + " table is cut off");
  if (n > kMaxValuesPerStreamByte * vsize) {
    return CorruptError(name + ": " + std::to_string(n) + " values cannot be in a stream of " +
                        std::to_string(vsize) + " bytes");
  }
  values->resize(n * dims);
  {
    RangeDecoder rd(vdata, vsize);
    MCW_RETURN_IF_ERROR(CodeValues(rd, t, dims, name, *values));
  }
  corners->clear();
  if (csize > 0) {
    corners->resize(mesh.face_vertices.size());
    RangeDecoder rd(cdata, csize);
    MCW_RETURN_IF_ERROR(CodeCorners(rd, mesh, n, name, *corners));
  }
  FillTableInfo(t, n, *corners, info);
  return Status::Ok();
}

// ---------------------------------------------------------------------------
// Coding 1 (chunk ATR2, format 1.2): values predicted in traversal order.
//
// Each syntax below is written once for both directions, as a template over
// the coder (entropy::RangeEncoder or RangeDecoder): the encoder passes the
// true value and gets it back, the decoder passes a placeholder and gets the
// decoded one. Only the decoder checks what it decodes (kDecodes, range_coder.h).

constexpr size_t kMaxVertexIndices = 16;  // indices remembered per vertex (corners)
constexpr size_t kMaxVertexValues = 4;    // values remembered per vertex (value candidates)
constexpr size_t kMaxCandidates = 8;      // value candidates per coded value
constexpr uint8_t kCornersCoded = 0, kCornersOfUvs = 1;

// Moves `idx` to the front of `list` (most recent first), inserting it when
// absent and dropping the last entry past `cap`.
void UseIndex(std::vector<uint32_t>* list, uint32_t idx, size_t cap) {
  auto it = std::find(list->begin(), list->end(), idx);
  if (it == list->end()) {
    if (list->size() < cap) list->push_back(idx);
    it = list->end() - 1;
  }
  std::rotate(list->begin(), it, it + 1);
  (*list)[0] = idx;
}

// The corner indices of one table (coding 1): per corner, "no value", one of
// the indices its vertex had at earlier corners (most recent first), the
// vertex's own index (a glTF source: one value per vertex), or the
// difference from the next index not used yet. `corners` holds the encoder's
// indices, or C placeholders that the decoder overwrites.
template <class Coder>
Status CodeCornerIndices(Coder& rc, const Mesh& mesh, uint64_t n, const std::string& name,
                         std::vector<uint32_t>* corners) {
  BitModel none, hit, own;
  UIntModel which;
  SIntModel delta;
  std::vector<std::vector<uint32_t>> seen(mesh.vertex_count);
  int64_t next_new = 0;
  for (size_t k = 0; k < corners->size(); ++k) {
    uint32_t& idx = (*corners)[k];
    if (rc.Code(none, idx == MeshAttributes::kNone)) {
      idx = MeshAttributes::kNone;
    } else {
      const uint32_t vertex = mesh.face_vertices[k];
      std::vector<uint32_t>& list = seen[vertex];
      const size_t at =
          kDecodes<Coder> ? 0 : size_t(std::find(list.begin(), list.end(), idx) - list.begin());
      if (!list.empty() && rc.Code(hit, at < list.size())) {
        const uint32_t i = list.size() > 1 ? which.Code(rc, uint32_t(at)) : 0;
        if (kDecodes<Coder> && i >= list.size()) {
          return CorruptError(name + ": corner " + std::to_string(k) + " names index " +
                              std::to_string(i) + " of its vertex's " +
                              std::to_string(list.size()));
        }
        idx = list[i];
      } else if (vertex < n && rc.Code(own, idx == vertex)) {
        idx = vertex;
      } else {
        const int64_t v = next_new + delta.Code(rc, static_cast<int32_t>(int64_t(idx) - next_new));
        if (kDecodes<Coder> && (v < 0 || uint64_t(v) >= n)) {
          return CorruptError(name + ": corner " + std::to_string(k) + " uses value " +
                              std::to_string(v) + " of " + std::to_string(n) +
                              " (index out of range)");
        }
        idx = static_cast<uint32_t>(v);
      }
      UseIndex(&list, idx, kMaxVertexIndices);
      next_new = std::max<int64_t>(next_new, int64_t(idx) + 1);
    }
    if constexpr (kDecodes<Coder>) {
      if (rc.overrun() > kMaxOverrun) return CorruptError(name + ": corner stream ends early");
    }
  }
  return Status::Ok();
}

// The models of a value stream (coding 1).
struct ValueModels {
  BitModel copy, near;
  UIntModel which;
  SIntModel far;
  SIntModel coord[3];
  BitModel axis[2], sign;
  SIntModel magnitude;
};

// The magnitude a unit normal's third coordinate has given the other two:
// sqrt(1 - a^2 - b^2) in f64 (each operation rounded to nearest), then
// rounded to f32; 0 when that is not a positive number.
uint32_t DerivedMagnitudeBits(uint32_t a_bits, uint32_t b_bits) {
  const double a = std::bit_cast<float>(a_bits), b = std::bit_cast<float>(b_bits);
  const double aa = a * a, bb = b * b;
  const double sum = aa + bb;
  const double s = 1.0 - sum;
  return s > 0 ? std::bit_cast<uint32_t>(static_cast<float>(std::sqrt(s))) : 0u;
}

// The coordinate that a lossless normal derives: the largest in magnitude
// (the first of equals), which makes the derived magnitude exact to an ulp
// or two for a unit normal. Any choice decodes; this one codes smallest.
int LargestAxis(const uint32_t* code) {
  int a = 0;
  float best = -1;
  for (int d = 0; d < 3; ++d) {
    const float x = std::fabs(std::bit_cast<float>(static_cast<uint32_t>(OrderedBits(code[d]))));
    if (x > best) {
      best = x;
      a = d;
    }
  }
  return a;
}

// One value that is not a copy: each coordinate's code minus the
// prediction's; a lossless normal codes two coordinates so, then the third's
// sign and its magnitude's bits minus those the other two imply.
template <class Coder>
Status CodeNewValue(Coder& rc, ValueModels& m, const uint32_t* pred, size_t dims,
                    const TableCode& t, const std::string& name, uint32_t* code) {
  const uint32_t max_q = t.bits > 0 ? uint32_t((uint64_t(1) << t.bits) - 1) : 0;
  int derived = -1;
  if (dims == 3 && t.bits == 0) {
    const int a = kDecodes<Coder> ? 0 : LargestAxis(code);
    derived = rc.Code(m.axis[0], a != 0) ? 1 + rc.Code(m.axis[1], a == 2) : 0;
  }
  for (size_t d = 0; d < dims; ++d) {
    if (int(d) == derived) continue;
    code[d] = Wrap(pred[d], m.coord[d].Code(rc, static_cast<int32_t>(code[d] - pred[d])));
    if (kDecodes<Coder> && t.bits > 0 && code[d] > max_q)
      return CorruptError(name + ": a value is off its grid");
  }
  if (derived < 0) return Status::Ok();
  const int b = derived == 0 ? 1 : 0, c = derived == 2 ? 1 : 2;
  const uint32_t implied = DerivedMagnitudeBits(static_cast<uint32_t>(OrderedBits(code[b])),
                                                static_cast<uint32_t>(OrderedBits(code[c])));
  const uint32_t raw = static_cast<uint32_t>(OrderedBits(code[derived]));
  const uint32_t sign = static_cast<uint32_t>(rc.Code(m.sign, int(raw >> 31)));
  const uint32_t mag =
      Wrap(implied, m.magnitude.Code(rc, static_cast<int32_t>((raw & 0x7FFFFFFFu) - implied)));
  if (kDecodes<Coder> && mag > 0x7FFFFFFFu)
    return CorruptError(name + ": a normal's derived coordinate is out of range");
  code[derived] = static_cast<uint32_t>(OrderedBits((sign << 31) | mag));
  return Status::Ok();
}

// A value table's codes (ordered float bits or grid integers, `dims` per
// value), coded in the order the corners first use them, then the unused
// ones in index order. Each is a copy of a value coded before (one of a few
// candidates: the value after the last copy's source, those of the face's
// other corners, those the vertex had; or any, by position) or new,
// predicted from the first face corner's value, else the previous value.
template <class Coder>
Status CodeValueTable(Coder& rc, const Mesh& mesh, const std::vector<uint32_t>& corners,
                      size_t dims, const TableCode& t, uint64_t n, const std::string& name,
                      std::vector<uint32_t>* codes) {
  ValueModels m;
  std::vector<uint32_t> position(n, MeshAttributes::kNone);  // value -> coding position
  std::vector<uint32_t> order;                               // coding position -> value
  order.reserve(n);
  std::vector<std::vector<uint32_t>> at_vertex(corners.empty() ? 0 : mesh.vertex_count);
  std::unordered_map<std::string, uint32_t> first;  // encoder: value bits -> first position
  int64_t last_source = -1;
  auto value_key = [&](uint32_t idx) {
    return std::string(reinterpret_cast<const char*>(codes->data() + idx * dims),
                       dims * sizeof(uint32_t));
  };
  auto same = [&](uint32_t a, uint32_t b) {
    return std::equal(codes->begin() + a * dims, codes->begin() + (a + 1) * dims,
                      codes->begin() + b * dims);
  };
  // Codes value `idx`; `k` is the corner that first uses it (or C: none).
  auto code_value = [&](uint32_t idx, size_t k, size_t face_begin, size_t face_end) -> Status {
    const uint32_t p = static_cast<uint32_t>(order.size());
    // Candidates, in this order, at most kMaxCandidates.
    uint32_t cand[kMaxCandidates];
    size_t nc = 0, face_first = kMaxCandidates;
    auto add = [&](uint32_t pos) {
      if (nc < kMaxCandidates) cand[nc++] = pos;
    };
    if (last_source + 1 < int64_t(p)) add(static_cast<uint32_t>(last_source + 1));
    for (size_t j = face_begin; j < face_end; ++j) {
      const uint32_t o = corners[j];
      if (j == k || o == MeshAttributes::kNone || position[o] == MeshAttributes::kNone) continue;
      if (face_first == kMaxCandidates && nc < kMaxCandidates) face_first = nc;
      add(position[o]);
    }
    if (k < corners.size())
      for (uint32_t o : at_vertex[mesh.face_vertices[k]]) add(position[o]);
    // Encoder: the first candidate equal to the value, else any earlier equal value.
    size_t hit = nc;
    int64_t source = -1;
    if constexpr (!kDecodes<Coder>) {
      for (size_t i = 0; i < nc && hit == nc; ++i)
        if (same(order[cand[i]], idx)) hit = i;
      if (hit < nc) {
        source = cand[hit];
      } else if (auto it = first.find(value_key(idx)); it != first.end()) {
        source = it->second;
      }
    }
    if (rc.Code(m.copy, source >= 0)) {
      if (nc > 0 && rc.Code(m.near, hit < nc)) {
        const uint32_t i = nc > 1 ? m.which.Code(rc, uint32_t(hit)) : 0;
        if (kDecodes<Coder> && i >= nc)
          return CorruptError(name + ": value " + std::to_string(idx) + " copies candidate " +
                              std::to_string(i) + " of " + std::to_string(nc));
        source = cand[i];
      } else {
        source = last_source + 1 + m.far.Code(rc, static_cast<int32_t>(source - (last_source + 1)));
        if (kDecodes<Coder> && (source < 0 || source >= int64_t(p)))
          return CorruptError(name + ": value " + std::to_string(idx) + " copies position " +
                              std::to_string(source) + " of " + std::to_string(p));
      }
      const uint32_t from = order[size_t(source)];
      std::copy(codes->begin() + from * dims, codes->begin() + (from + 1) * dims,
                codes->begin() + idx * dims);
      last_source = source;
    } else {
      uint32_t pred[3] = {0, 0, 0};
      const int64_t base = face_first < nc ? int64_t(cand[face_first]) : int64_t(p) - 1;
      if (base >= 0)
        std::copy(codes->begin() + order[size_t(base)] * dims,
                  codes->begin() + (order[size_t(base)] + 1) * dims, pred);
      MCW_RETURN_IF_ERROR(CodeNewValue(rc, m, pred, dims, t, name, codes->data() + idx * dims));
      if constexpr (!kDecodes<Coder>) first.emplace(value_key(idx), p);
    }
    position[idx] = p;
    order.push_back(idx);
    if constexpr (kDecodes<Coder>) {
      if (rc.overrun() > kMaxOverrun) return CorruptError(name + ": value stream ends early");
    }
    return Status::Ok();
  };
  // Traversal: faces in order, their corners in order.
  for (size_t f = 0; f + 1 < mesh.face_offsets.size() && !corners.empty(); ++f) {
    const size_t begin = mesh.face_offsets[f], end = mesh.face_offsets[f + 1];
    for (size_t k = begin; k < end; ++k) {
      const uint32_t idx = corners[k];
      if (idx == MeshAttributes::kNone) continue;
      if (position[idx] == MeshAttributes::kNone)
        MCW_RETURN_IF_ERROR(code_value(idx, k, begin, end));
      UseIndex(&at_vertex[mesh.face_vertices[k]], idx, kMaxVertexValues);
    }
  }
  for (uint32_t idx = 0; idx < n; ++idx) {
    if (position[idx] == MeshAttributes::kNone)
      MCW_RETURN_IF_ERROR(code_value(idx, corners.size(), 0, 0));
  }
  return Status::Ok();
}

void WriteTable1(ByteWriter* w, const Mesh& mesh, const std::vector<float>& values,
                 const std::vector<uint32_t>& corners, const std::vector<uint32_t>* uv_corners,
                 size_t dims, uint32_t bits, AttributeTableInfo* info) {
  const TableCode t = WriteTableHead(w, values, dims, bits);
  const uint64_t n = values.size() / dims;
  const bool of_uvs = uv_corners && !corners.empty() && corners == *uv_corners;
  w->U8(of_uvs ? kCornersOfUvs : kCornersCoded);
  if (!of_uvs) {
    std::vector<uint32_t> copy = corners;
    RangeEncoder rc;
    if (!corners.empty()) (void)CodeCornerIndices(rc, mesh, n, "", &copy);
    w->Blob(corners.empty() ? std::vector<uint8_t>() : rc.Finish());
  }
  std::vector<uint32_t> codes(values.size());
  for (size_t i = 0; i < values.size(); ++i)
    codes[i] = uint32_t(CodedValue(t, i % dims, values[i]));
  RangeEncoder rc;
  (void)CodeValueTable(rc, mesh, corners, dims, t, n, "", &codes);
  w->Blob(rc.Finish());
  FillTableInfo(t, n, corners, info);
}

Status ReadTable1(ByteReader* r, const Mesh& mesh, size_t dims, const char* what,
                  const std::vector<uint32_t>* uv_corners, std::vector<float>* values,
                  std::vector<uint32_t>* corners, AttributeTableInfo* info) {
  const std::string name = std::string("attributes: ") + what;
  TableCode t;
  uint64_t n = 0;
  MCW_RETURN_IF_ERROR(ReadTableHead(r, dims, name, &n, &t));
  const uint8_t source = r->U8();
  const uint8_t *vdata = nullptr, *cdata = nullptr;
  size_t vsize = 0, csize = 0;
  if (!r->ok()) return CorruptError(name + " table is cut off");
  if (source > kCornersOfUvs || (source == kCornersOfUvs && (!uv_corners || uv_corners->empty())))
    return CorruptError(name + ": corner source " + std::to_string(source) + " is not known here");
  if ((source == kCornersCoded && !r->Blob(&cdata, &csize)) || !r->Blob(&vdata, &vsize))
    return CorruptError(name + " table is cut off");
  if (n > kMaxValuesPerStreamByte * vsize) {
    return CorruptError(name + ": " + std::to_string(n) + " values cannot be in a stream of " +
                        std::to_string(vsize) + " bytes");
  }
  // Corners.
  corners->clear();
  if (source == kCornersOfUvs) {
    for (uint32_t i : *uv_corners) {
      if (i != MeshAttributes::kNone && i >= n)
        return CorruptError(name + ": a UV corner index is out of this table's range");
    }
    *corners = *uv_corners;
  } else if (csize > 0) {
    corners->assign(mesh.face_vertices.size(), 0);
    RangeDecoder rd(cdata, csize);
    MCW_RETURN_IF_ERROR(CodeCornerIndices(rd, mesh, n, name, corners));
  }
  // Values.
  std::vector<uint32_t> codes(n * dims, 0);
  RangeDecoder rd(vdata, vsize);
  MCW_RETURN_IF_ERROR(CodeValueTable(rd, mesh, *corners, dims, t, n, name, &codes));
  values->resize(codes.size());
  for (size_t i = 0; i < codes.size(); ++i)
    (*values)[i] = DecodedValue(t, i % dims, static_cast<int32_t>(codes[i]));
  FillTableInfo(t, n, *corners, info);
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
                                         AttributesLayout* layout, AttributeCoding coding) {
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
  if (coding == AttributeCoding::kDelta) {
    if (!a.uvs.empty()) WriteTable(&w, mesh, a.uvs, a.uv_corners, 2, bits, &l.uvs);
    if (!a.normals.empty()) WriteTable(&w, mesh, a.normals, a.normal_corners, 3, bits, &l.normals);
  } else {
    if (!a.uvs.empty()) WriteTable1(&w, mesh, a.uvs, a.uv_corners, nullptr, 2, bits, &l.uvs);
    if (!a.normals.empty()) {
      WriteTable1(&w, mesh, a.normals, a.normal_corners, a.uvs.empty() ? nullptr : &a.uv_corners, 3,
                  bits, &l.normals);
    }
  }
  return std::move(w.data());
}

Status ParseAttributes(const uint8_t* data, size_t size, const Mesh& mesh, MeshAttributes* a,
                       AttributesLayout* layout, AttributeCoding coding) {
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
  if (coding == AttributeCoding::kDelta) {
    if (flags & kFlagUvs)
      MCW_RETURN_IF_ERROR(ReadTable(&r, mesh, 2, "UV", &a->uvs, &a->uv_corners, &layout->uvs));
    if (flags & kFlagNormals) {
      MCW_RETURN_IF_ERROR(
          ReadTable(&r, mesh, 3, "normal", &a->normals, &a->normal_corners, &layout->normals));
    }
  } else {
    if (flags & kFlagUvs) {
      MCW_RETURN_IF_ERROR(
          ReadTable1(&r, mesh, 2, "UV", nullptr, &a->uvs, &a->uv_corners, &layout->uvs));
    }
    if (flags & kFlagNormals) {
      MCW_RETURN_IF_ERROR(ReadTable1(&r, mesh, 3, "normal",
                                     (flags & kFlagUvs) ? &a->uv_corners : nullptr, &a->normals,
                                     &a->normal_corners, &layout->normals));
    }
  }
  if (!r.ok() || r.remaining() != 0) return CorruptError("attributes: bytes after the last table");
  return Status::Ok();
}

}  // namespace mcw
