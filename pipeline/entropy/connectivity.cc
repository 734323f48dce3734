// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
#include "pipeline/entropy/connectivity.h"

#include <algorithm>
#include <array>
#include <memory>
#include <unordered_map>

#include "pipeline/entropy/range_coder.h"

namespace mcw {

using entropy::BitModel;
using entropy::kDecodes;
using entropy::RangeDecoder;
using entropy::RangeEncoder;
using entropy::SIntModel;
using entropy::UIntModel;

namespace {

constexpr int kCacheBits = 5;
constexpr int kCacheSize = 1 << kCacheBits;
// Written after the last face: a decoder that ran out of step with the
// encoder (counts that disagree with the stream) reads something else.
constexpr uint32_t kEndCheck = 0xC0FFEE;

struct Models {
  BitModel triangle;
  UIntModel polygon_extra;
  BitModel has_edge;
  UIntModel distance;
  BitModel edge_tri[4];  // binary tree over 0..2 for triangles
  UIntModel edge_poly;
  BitModel rot_tri[4];
  UIntModel rot_poly;
  BitModel hit[2], fresh[2], cand[2];  // context: the face had a shared edge
  BitModel slot[kCacheSize];
  SIntModel new_delta;
  UIntModel cand_index;
  SIntModel far_delta;
};

class Cache {
 public:
  Cache() { slots_.fill(UINT32_MAX); }
  int Find(uint32_t v) const {
    for (int i = 0; i < kCacheSize; ++i)
      if (slots_[i] == v) return i;
    return -1;
  }
  uint32_t At(int i) const { return slots_[i]; }
  // v to the front, the others behind it in their order (least recently
  // touched falls out).
  void Touch(uint32_t v) {
    const int i = Find(v);
    MoveToFront(i < 0 ? kCacheSize - 1 : i, v);
  }
  // Touch(v) for a v known to be at slot i, or (i = kCacheSize - 1) known to be
  // absent: the same result without looking for it.
  void MoveToFront(int i, uint32_t v) {
    for (; i > 0; --i) slots_[i] = slots_[i - 1];
    slots_[0] = v;
  }

 private:
  std::array<uint32_t, kCacheSize> slots_;
};

uint64_t HalfEdge(uint32_t a, uint32_t b) { return (uint64_t(a) << 32) | b; }

// Half-edge -> face, open addressing with linear probing in one array: a
// node-based hash map spent most of the connectivity decode in malloc.
// Keys are HalfEdge()s of real vertices (< 2^32 - 1), so all ones is free.
class HalfEdgeMap {
 public:
  void reserve(size_t n) { Rehash(Capacity(n)); }
  const uint32_t* find(uint64_t key) const {
    if (slots_.empty()) return nullptr;
    for (size_t i = Hash(key) & mask_;; i = (i + 1) & mask_) {
      if (slots_[i].key == key) return &slots_[i].value;
      if (slots_[i].key == kEmpty) return nullptr;
    }
  }
  void set(uint64_t key, uint32_t value) {
    if (2 * (size_ + 1) > slots_.size()) Rehash(Capacity(2 * size_ + 2));
    for (size_t i = Hash(key) & mask_;; i = (i + 1) & mask_) {
      if (slots_[i].key == key) {
        slots_[i].value = value;
        return;
      }
      if (slots_[i].key == kEmpty) {
        slots_[i] = {key, value};
        ++size_;
        return;
      }
    }
  }

 private:
  static constexpr uint64_t kEmpty = ~uint64_t(0);
  struct Slot {
    uint64_t key = kEmpty;
    uint32_t value = 0;
  };
  static size_t Capacity(size_t n) {
    size_t c = 16;
    while (c < 2 * n) c *= 2;
    return c;
  }
  static size_t Hash(uint64_t k) { return size_t((k * 0x9E3779B97F4A7C15ull) >> 20); }
  void Rehash(size_t capacity) {
    if (capacity <= slots_.size()) return;
    std::vector<Slot> old = std::move(slots_);
    slots_.assign(capacity, Slot{});
    mask_ = capacity - 1;
    size_ = 0;
    for (const Slot& s : old)
      if (s.key != kEmpty) set(s.key, s.value);
  }
  std::vector<Slot> slots_;
  size_t mask_ = 0, size_ = 0;
};

// Known neighbours of every vertex, in the order they became known: the
// first kInline of each in one flat array, the rest (poles, hostile input)
// in per-vertex spill lists. A vector per vertex cost a few allocations each
// on every mesh.
class Adjacency {
 public:
  explicit Adjacency(uint32_t V) : count_(V, 0), inline_(size_t(V) * kInline) {}
  // Inlined into the face loop (two calls per corner); the spill lists out of it.
  [[gnu::always_inline]] void Link(uint32_t x, uint32_t y) {
    const uint32_t n = count_[x];
    uint32_t* in = &inline_[size_t(x) * kInline];
    const uint32_t* in_end = in + std::min(n, kInline);
    if (std::find(static_cast<const uint32_t*>(in), in_end, y) != in_end) return;
    if (n >= kInline) [[unlikely]] {
      LinkSpilled(x, y);
      return;
    }
    in[n] = y;
    count_[x] = n + 1;
  }
  // Link(x, y) for an x whose inline entries are full and do not hold y.
  [[gnu::noinline]] void LinkSpilled(uint32_t x, uint32_t y) {
    std::vector<uint32_t>& more = spill_[x];
    if (std::find(more.begin(), more.end(), y) != more.end()) return;
    more.push_back(y);
    ++count_[x];
  }
  void AppendTo(uint32_t x, std::vector<uint32_t>* out) const {
    const uint32_t* in = &inline_[size_t(x) * kInline];
    out->insert(out->end(), in, in + std::min(count_[x], kInline));
    if (count_[x] > kInline) {
      const std::vector<uint32_t>& more = spill_.at(x);
      out->insert(out->end(), more.begin(), more.end());
    }
  }

 private:
  static constexpr uint32_t kInline = 8;
  std::vector<uint32_t> count_, inline_;
  std::unordered_map<uint32_t, std::vector<uint32_t>> spill_;
};

// State shared by encoder and decoder: what the faces so far tell.
// `faces` holds the faces so far in order (the encoder's input mesh, whose
// first faces they are; the decoder's output mesh, filled as it goes): face
// f of it is read only after Add has seen it.
struct State {
  State(uint32_t V, const Mesh* faces) : adjacency(V), seen(V, 0), faces(faces) {}
  Adjacency adjacency;
  std::vector<uint8_t> seen;
  HalfEdgeMap owner;  // half-edge -> latest face holding it
  const Mesh* faces;
  uint32_t added = 0;  // faces so far
  Cache cache;
  uint32_t prev_new = 0;

  const uint32_t* face(uint32_t f) const { return faces->face(f); }
  uint32_t face_size(uint32_t f) const { return faces->face_size(f); }

  // Sorted known neighbours of the given corners.
  void Candidates(const uint32_t* done, size_t n, std::vector<uint32_t>* out) const {
    out->clear();
    for (size_t i = 0; i < n; ++i) adjacency.AppendTo(done[i], out);
    std::sort(out->begin(), out->end());
    out->erase(std::unique(out->begin(), out->end()), out->end());
  }

  void Add(const uint32_t* f, uint32_t n) {
    const uint32_t index = added++;
    for (uint32_t k = 0; k < n; ++k) {
      const uint32_t a = f[k], b = f[k + 1 < n ? k + 1 : 0];
      owner.set(HalfEdge(a, b), index);
      if (a != b) {
        adjacency.Link(a, b);
        adjacency.Link(b, a);
      }
    }
  }
};

// A value below count, one definition for both directions (range_coder.h:
// value is read when encoding, ignored when decoding; the value is
// returned): three symbols as 0 | 10 | 11, larger counts in `big`.
template <class C>
uint32_t CodeSmall(C& rc, BitModel* tree, UIntModel& big, uint32_t value, uint32_t count) {
  if (count != 3) return big.Code(rc, value);
  if (!rc.Code(tree[0], value != 0)) return 0;
  return rc.Code(tree[1], value == 2) ? 2 : 1;
}

// A corner's vertex, one definition for both directions: *v is read when
// encoding and written when decoding. In order of preference: a cache hit
// (its slot, 5 bits most significant first), a vertex never seen (the
// difference to the previous new one), a known neighbour of the face's
// corners so far (its index among them), or explicit (the difference to
// the last corner). Moves the vertex to the front of the cache (as
// Cache::Touch would, without searching where its slot is known). Decoding
// checks every index; a valid mesh passes every check when encoding.
template <class C>
Status CodeVertex(C& rc, Models& m, State& st, uint32_t V, const uint32_t* done, size_t ndone,
                  int ctx, std::vector<uint32_t>& cand, uint32_t* v) {
  const uint32_t in = kDecodes<C> ? 0 : *v;  // decoding: a constant, ignored
  // Step 1: a cache hit, and its slot.
  int slot = -1;
  if constexpr (!kDecodes<C>) slot = st.cache.Find(in);
  if (rc.Code(m.hit[ctx], slot >= 0)) {
    int node = 1;
    for (int b = kCacheBits - 1; b >= 0; --b)
      node = 2 * node + rc.Code(m.slot[node], (slot >> b) & 1);
    const uint32_t hit = st.cache.At(node - kCacheSize);
    if (hit == UINT32_MAX) return CorruptError("connectivity: empty cache slot");
    st.cache.MoveToFront(node - kCacheSize, hit);
    *v = hit;
    return Status::Ok();
  }
  // Step 2: a new vertex.
  bool fresh_in = false;
  if constexpr (!kDecodes<C>) fresh_in = !st.seen[in];
  int64_t out;
  if (rc.Code(m.fresh[ctx], fresh_in)) {
    const int64_t ref = st.prev_new;
    out = ref + m.new_delta.Code(rc, static_cast<int32_t>(int64_t(in) - ref));
    if (out < 0 || out >= int64_t(V))
      return CorruptError("connectivity: vertex index out of range");
    st.prev_new = static_cast<uint32_t>(out);
  } else {
    // Step 3: a known neighbour (the encoder looks for it among them first), else explicit.
    bool cand_in = false;
    uint32_t index_in = 0;
    if constexpr (!kDecodes<C>) {
      st.Candidates(done, ndone, &cand);
      const auto it = std::lower_bound(cand.begin(), cand.end(), in);
      cand_in = it != cand.end() && *it == in;
      index_in = static_cast<uint32_t>(it - cand.begin());
    }
    if (rc.Code(m.cand[ctx], cand_in)) {
      if constexpr (kDecodes<C>) st.Candidates(done, ndone, &cand);
      const uint32_t i = m.cand_index.Code(rc, index_in);
      if (i >= cand.size()) return CorruptError("connectivity: neighbour index out of range");
      out = cand[i];
    } else {
      const int64_t ref = ndone ? done[ndone - 1] : st.prev_new;
      out = ref + m.far_delta.Code(rc, static_cast<int32_t>(int64_t(in) - ref));
      if (out < 0 || out >= int64_t(V))
        return CorruptError("connectivity: vertex index out of range");
    }
  }
  // Step 4: to the front of the cache; a vertex never touched is in no slot (the usual new vertex).
  if (st.seen[out])
    st.cache.Touch(static_cast<uint32_t>(out));
  else
    st.cache.MoveToFront(kCacheSize - 1, static_cast<uint32_t>(out));
  *v = static_cast<uint32_t>(out);
  return Status::Ok();
}

// The shared edge of face f (n corners) that the encoder codes: the most
// recent earlier face g holding the reverse of one of its edges, the edge's
// place j among g's corners and k among f's, or g = -1 when none.
void FindSharedEdge(const State& st, const uint32_t* f, uint32_t n, int64_t* g, uint32_t* j,
                    uint32_t* k) {
  *g = -1;
  *j = *k = 0;
  for (uint32_t i = 0; i < n; ++i) {
    const uint32_t* owner = st.owner.find(HalfEdge(f[(i + 1) % n], f[i]));
    if (owner && int64_t(*owner) > *g) {
      *g = *owner;
      *k = i;
    }
  }
  if (*g < 0) return;
  const uint32_t gn = st.face_size(uint32_t(*g));
  const uint32_t* gf = st.face(uint32_t(*g));
  while (!(gf[*j] == f[(*k + 1) % n] && gf[(*j + 1) % gn] == f[*k])) ++*j;
}

// Face fi, one definition for both directions: face holds its corners, read
// when encoding and written (sized here) when decoding, which checks them
// against the V vertices and the corners_left that the header allows. Its
// corner count (triangle, else the polygon's extra corners); whether it
// shares an edge with an earlier face, and then which (the distance back,
// the edge among that face's corners and among this one's), whose two
// corners it gives; then the other corners in order. The vertices are
// cached and marked seen as the decoder learns them (the caller links the
// face). Inlined into the decoder's face loop, as it was written before it
// served both directions: a call per face cost 0.6 % more instructions of
// the samba connectivity decode.
template <class C>
[[gnu::always_inline]] inline Status CodeFace(C& rc, Models& m, State& st, uint64_t fi, uint32_t V,
                                              uint64_t corners_left, std::vector<uint32_t>& face,
                                              std::vector<uint32_t>& done,
                                              std::vector<uint32_t>& cand) {
  // Step 1: the corner count.
  const uint32_t n_in = kDecodes<C> ? 3 : static_cast<uint32_t>(face.size());  // decoding: ignored
  uint32_t n = 3;
  if (rc.Code(m.triangle, n_in != 3)) {
    const uint32_t extra = m.polygon_extra.Code(rc, n_in - 4);
    if (extra > (1u << 20)) return CorruptError("connectivity: polygon too large");
    n = 4 + extra;
  }
  if (n > corners_left) return CorruptError("connectivity: more corners than the header says");
  if constexpr (kDecodes<C>) face.assign(n, 0);
  // Step 2: the shared edge and its two corners.
  int64_t g_in = -1;  // decoding: ignored, as j_in and k_in
  uint32_t j_in = 0, k_in = 0;
  if constexpr (!kDecodes<C>) FindSharedEdge(st, face.data(), n, &g_in, &j_in, &k_in);
  done.clear();
  uint32_t start = 0, k = 0;
  const bool has_edge = rc.Code(m.has_edge, g_in >= 0);
  if (has_edge) {
    const uint32_t d = m.distance.Code(rc, static_cast<uint32_t>(int64_t(fi) - g_in - 1));
    if (uint64_t(d) + 1 > fi)
      return CorruptError("connectivity: back reference before the first face");
    const uint32_t g = static_cast<uint32_t>(fi - 1 - d);
    const uint32_t gn = st.face_size(g);
    const uint32_t j = CodeSmall(rc, m.edge_tri, m.edge_poly, j_in, gn);
    k = CodeSmall(rc, m.rot_tri, m.rot_poly, k_in, n);
    if (j >= gn || k >= n) return CorruptError("connectivity: edge reference out of range");
    const uint32_t* gf = st.face(g);
    const uint32_t k1 = k + 1 < n ? k + 1 : 0;
    face[k] = gf[j + 1 < gn ? j + 1 : 0];  // encoding: the values it holds
    face[k1] = gf[j];
    // Appended, not assigned from a list: that assignment was an
    // out-of-line call shared by both directions (2 % of the decode).
    done.push_back(face[k]);
    done.push_back(face[k1]);
    for (uint32_t v : done) {
      st.cache.Touch(v);
      st.seen[v] = 1;
    }
    start = 2;
  }
  // Step 3: the other corners, from the one after the shared edge.
  const int ctx = has_edge ? 1 : 0;
  uint32_t at = k + start < n ? k + start : k + start - n;  // (k + i) % n, without dividing
  for (uint32_t i = start; i < n; ++i, at = at + 1 < n ? at + 1 : 0) {
    uint32_t v = face[at];
    MCW_RETURN_IF_ERROR(CodeVertex(rc, m, st, V, done.data(), done.size(), ctx, cand, &v));
    face[at] = v;
    st.seen[v] = 1;
    done.push_back(v);
  }
  return Status::Ok();
}

}  // namespace

std::vector<uint8_t> EncodeConnectivity(const Mesh& mesh) {
  RangeEncoder rc;
  auto m = std::make_unique<Models>();
  State st(mesh.vertex_count, &mesh);
  st.owner.reserve(mesh.face_vertices.size());
  std::vector<uint32_t> done, cand, face;
  for (size_t fi = 0; fi < mesh.face_count(); ++fi) {
    face.assign(mesh.face(fi), mesh.face(fi) + mesh.face_size(fi));
    // A mesh whose indices are below vertex_count codes without error.
    CodeFace(rc, *m, st, fi, mesh.vertex_count, UINT64_MAX, face, done, cand).IgnoreError();
    st.Add(mesh.face(fi), mesh.face_size(fi));
  }
  rc.EncodeBits(kEndCheck, 24);
  return rc.Finish();
}

Status DecodeConnectivity(const uint8_t* data, size_t size, uint32_t vertex_count,
                          uint64_t face_count, uint64_t corner_count, Mesh* mesh) {
  *mesh = Mesh();
  mesh->vertex_count = vertex_count;
  // Every face has 3+ corners; storage grows only as corners are decoded.
  if (corner_count < 3 * face_count)
    return CorruptError("connectivity: fewer corners than faces need");
  RangeDecoder rd(data, size);
  auto m = std::make_unique<Models>();
  State st(vertex_count, mesh);
  // Sized for the corners a real stream of this size holds (a few per byte:
  // storage grows past that if need be), not for what a (possibly hostile)
  // header claims.
  const size_t expected_corners = size_t(std::min<uint64_t>(corner_count, 8 * uint64_t(size)));
  st.owner.reserve(expected_corners);
  // The faces' storage too (growing it a face at a time cost more than a fifth of the set-up).
  mesh->face_vertices.reserve(expected_corners);
  mesh->face_offsets.reserve(expected_corners / 3 + 1);
  std::vector<uint32_t> done, cand, face;
  uint64_t corners = 0;
  for (uint64_t fi = 0; fi < face_count; ++fi) {
    MCW_RETURN_IF_ERROR(
        CodeFace(rd, *m, st, fi, vertex_count, corner_count - corners, face, done, cand));
    const uint32_t n = static_cast<uint32_t>(face.size());
    mesh->AddFace(face.data(), n);
    st.Add(face.data(), n);
    corners += n;
    if (rd.overrun() > 4) return CorruptError("connectivity stream ends early");
  }
  if (corners != corner_count)
    return CorruptError("connectivity: corner count does not match the header");
  if (rd.DecodeBits(24) != kEndCheck || rd.overrun() > 4)
    return CorruptError("connectivity: stream and header disagree");
  return Status::Ok();
}

}  // namespace mcw
