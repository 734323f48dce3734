// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
//
// A second, independent decoder of the .mcw format (versions 1 and 2), written from
// docs/format.md alone, to check that the specification is complete. It
// shares no code with the reference decoder and is deliberately simple:
// scalar, single-threaded, standard library only. It reads the ATTR chunk
// of format 1.1 (section 5.4) and the ATR2 chunk of format 1.2 (5.5) too,
// and hashes their content after the frames as tests/golden/checksums.txt
// describes.
//
//   spec_decoder FILE.mcw              prints "VERTICES FRAMES FNV1A64"
//   spec_decoder --raw FILE.mcw OUT    writes the decoded float32 frames
//
// It refuses exactly what the spec says a reader must refuse (sections 2, 3,
// 12, 13 and the decisions of section 15), so that mutations.py can compare
// its accept/refuse answers with `mcw decode`. Section numbers in the
// comments refer to docs/format.md.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

namespace {

using Bytes = std::vector<uint8_t>;
using Frame = std::vector<int32_t>;  // 3V lanes, lane 3v+c

[[noreturn]] void Fail(const std::string& what) { throw std::runtime_error(what); }

// 1.2: two's-complement wrap-around to int32.
int32_t Wrap32(int64_t x) {
  return static_cast<int32_t>(static_cast<uint32_t>(static_cast<uint64_t>(x)));
}
uint32_t Abs32(int32_t x) {
  return x < 0 ? 0u - static_cast<uint32_t>(x) : static_cast<uint32_t>(x);
}

// ---------------------------------------------------------------------------
// 1.1: little-endian fields and varints.

struct Span {
  const uint8_t* data = nullptr;
  size_t size = 0;
};

class Reader {
 public:
  Reader(const uint8_t* data, size_t size) : data_(data), size_(size) {}
  explicit Reader(Span s) : Reader(s.data, s.size) {}

  size_t Remaining() const { return size_ - pos_; }
  size_t Pos() const { return pos_; }

  uint64_t Fixed(int bytes, const char* what) {
    if (Remaining() < static_cast<size_t>(bytes)) Fail(std::string("truncated: ") + what);
    uint64_t v = 0;
    for (int i = 0; i < bytes; i++) v |= static_cast<uint64_t>(data_[pos_ + i]) << (8 * i);
    pos_ += bytes;
    return v;
  }
  uint8_t U8(const char* what) { return static_cast<uint8_t>(Fixed(1, what)); }
  uint16_t U16(const char* what) { return static_cast<uint16_t>(Fixed(2, what)); }
  uint32_t U32(const char* what) { return static_cast<uint32_t>(Fixed(4, what)); }
  uint64_t U64(const char* what) { return Fixed(8, what); }
  double F64(const char* what) {
    uint64_t bits = U64(what);
    double d;
    std::memcpy(&d, &bits, 8);
    return d;
  }
  float F32(const char* what) {
    uint32_t bits = U32(what);
    float f;
    std::memcpy(&f, &bits, 4);
    return f;
  }
  uint64_t Var(const char* what) {
    uint64_t v = 0;
    for (int i = 0; i < 10; i++) {
      uint8_t b = U8(what);
      // A 10th byte may only hold bit 63 (and no continuation bit, below).
      if (i == 9 && (b & 0x7E) != 0) Fail(std::string("corrupt: varint beyond 64 bits: ") + what);
      v |= static_cast<uint64_t>(b & 0x7F) << (7 * i);
      if ((b & 0x80) == 0) return v;
    }
    Fail(std::string("corrupt: varint too long: ") + what);
  }
  Span Blob(const char* what) {
    uint64_t len = Var(what);
    if (len > Remaining()) Fail(std::string("corrupt: blob outside payload: ") + what);
    Span s{data_ + pos_, static_cast<size_t>(len)};
    pos_ += static_cast<size_t>(len);
    return s;
  }
  Span Rest() {
    Span s{data_ + pos_, Remaining()};
    pos_ = size_;
    return s;
  }
  void ExpectEnd(const char* what) {
    if (Remaining() != 0) Fail(std::string("corrupt: trailing bytes in ") + what);
  }

 private:
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
};

// 2.2: CRC-32C, bit by bit.
uint32_t Crc32c(const uint8_t* data, size_t size) {
  uint32_t crc = 0xFFFFFFFFu;
  for (size_t i = 0; i < size; i++) {
    crc ^= data[i];
    for (int k = 0; k < 8; k++) crc = (crc >> 1) ^ ((crc & 1) ? 0x82F63B78u : 0u);
  }
  return crc ^ 0xFFFFFFFFu;
}

// ---------------------------------------------------------------------------
// 8: range decoder and adaptive models.

struct BitModel {  // 8.2
  uint32_t fast = 16384, slow = 16384, count = 0;
  uint32_t P0() const { return (fast + slow) >> 1; }
  void Update(int bit) {
    uint32_t sf = count < 2 ? 1 + count : 3;
    uint32_t ss = count < 6 ? 1 + count : 7;
    if (count < 255) count++;
    if (bit) {
      fast -= fast >> sf;
      slow -= slow >> ss;
    } else {
      fast += (32768 - fast) >> sf;
      slow += (32768 - slow) >> ss;
    }
  }
};

class RangeDecoder {  // 8.1
 public:
  explicit RangeDecoder(Span s) : data_(s.data), size_(s.size) {
    for (int i = 0; i < 5; i++) code_ = (code_ << 8) | NextByte();
  }
  int Bit(BitModel& m) {
    uint32_t bound = (range_ >> 15) * m.P0();
    int bit;
    if (code_ < bound) {
      range_ = bound;
      bit = 0;
    } else {
      code_ -= bound;
      range_ -= bound;
      bit = 1;
    }
    m.Update(bit);
    Normalize();
    return bit;
  }
  uint32_t Direct(int nbits) {
    uint32_t v = 0;
    for (int i = 0; i < nbits; i++) {
      range_ >>= 1;
      int bit = 0;
      if (code_ >= range_) {
        code_ -= range_;
        bit = 1;
      }
      v = (v << 1) | static_cast<uint32_t>(bit);
      Normalize();
    }
    return v;
  }
  void CheckOverrun(const char* what) const {
    if (overrun_ > 4) Fail(std::string("corrupt: range stream ends early: ") + what);
  }

 private:
  uint32_t NextByte() {
    if (pos_ < size_) return data_[pos_++];
    overrun_++;
    return 0;
  }
  void Normalize() {
    while (range_ < (1u << 24)) {
      range_ <<= 8;
      code_ = (code_ << 8) | NextByte();
    }
  }
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
  uint64_t overrun_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
  uint32_t code_ = 0;
};

struct UIntModel {  // 8.3
  BitModel prefix[33];
  BitModel suffix[33][3];
  uint32_t Decode(RangeDecoder& rd) {
    int b = 0;
    while (b < 32 && rd.Bit(prefix[b]) == 1) b++;
    uint64_t w = 1;
    for (int k = 0; k < b; k++) {
      int bit;
      if (k == 0)
        bit = rd.Bit(suffix[b][0]);
      else if (k == 1)
        bit = rd.Bit(suffix[b][1 + (w & 1)]);
      else
        bit = static_cast<int>(rd.Direct(1));
      w = (w << 1) | static_cast<uint64_t>(bit);
    }
    return static_cast<uint32_t>(w - 1);
  }
};

// A signed value from a sign bit and an unsigned magnitude minus one,
// as in 8.4 and 9.5: m = u32(uint + 1), then wrap32(+-m).
int32_t SignedFrom(int neg, uint32_t mag_minus_1) {
  uint32_t m = mag_minus_1 + 1;  // wraps to 0 for 2^32-1
  return neg ? Wrap32(-static_cast<int64_t>(m)) : Wrap32(m);
}

struct SIntModel {  // 8.4
  BitModel zero, sign;
  UIntModel mag;
  int32_t Decode(RangeDecoder& rd) {
    if (rd.Bit(zero) == 0) return 0;
    int neg = rd.Bit(sign);
    return SignedFrom(neg, mag.Decode(rd));
  }
};

// ---------------------------------------------------------------------------
// 4: connectivity.

using Faces = std::vector<std::vector<uint32_t>>;

uint32_t Small(RangeDecoder& rd, BitModel tree[4], UIntModel& big, size_t count) {
  if (count == 3) {
    if (rd.Bit(tree[0]) == 0) return 0;
    return rd.Bit(tree[1]) ? 2 : 1;
  }
  return big.Decode(rd);
}

Faces DecodeConnectivity(Span stream, uint64_t V, uint64_t faces, uint64_t corners) {
  if (corners < 3 * faces) Fail("corrupt: fewer corners than 3 per face");
  BitModel triangle, has_edge_model;
  UIntModel polygon_extra, distance, edge_poly, rot_poly, cand_index;
  BitModel edge_tri[4], rot_tri[4], hit[2], fresh[2], cand[2], slot[32];
  SIntModel new_delta, far_delta;

  const int64_t kEmpty = -1;
  std::vector<int64_t> cache(32, kEmpty);
  auto touch = [&](uint32_t v) {
    auto it = std::find(cache.begin(), cache.end(), static_cast<int64_t>(v));
    if (it != cache.end())
      cache.erase(it);
    else
      cache.pop_back();
    cache.insert(cache.begin(), v);
  };
  int64_t prev_new = 0;
  std::vector<std::set<uint32_t>> known(V);
  Faces out;
  RangeDecoder rd(stream);

  auto decode_vertex = [&](int ctx, const std::vector<uint32_t>& done) -> uint32_t {
    if (rd.Bit(hit[ctx])) {
      int node = 1;
      for (int i = 0; i < 5; i++) node = 2 * node + rd.Bit(slot[node]);
      int64_t v = cache[node - 32];
      if (v == kEmpty) Fail("corrupt: empty cache slot");
      return static_cast<uint32_t>(v);
    }
    if (rd.Bit(fresh[ctx])) {
      int64_t v = prev_new + new_delta.Decode(rd);
      if (v < 0 || static_cast<uint64_t>(v) >= V) Fail("corrupt: vertex out of range");
      prev_new = v;
      return static_cast<uint32_t>(v);
    }
    if (rd.Bit(cand[ctx])) {
      std::set<uint32_t> c;
      for (uint32_t u : done) c.insert(known[u].begin(), known[u].end());
      uint32_t i = cand_index.Decode(rd);
      if (i >= c.size()) Fail("corrupt: candidate index out of range");
      return *std::next(c.begin(), i);
    }
    int64_t ref = done.empty() ? prev_new : static_cast<int64_t>(done.back());
    int64_t v = ref + far_delta.Decode(rd);
    if (v < 0 || static_cast<uint64_t>(v) >= V) Fail("corrupt: vertex out of range");
    return static_cast<uint32_t>(v);
  };

  uint64_t corners_done = 0;
  for (uint64_t fi = 0; fi < faces; fi++) {
    uint64_t s = 3;
    if (rd.Bit(triangle)) {
      uint32_t extra = polygon_extra.Decode(rd);
      if (extra > (1u << 20)) Fail("corrupt: polygon too large");
      s = 4 + extra;
    }
    if (corners_done + s > corners) Fail("corrupt: more corners than declared");
    std::vector<uint32_t> face(s, 0);
    std::vector<uint32_t> done;
    uint64_t start = 0, k = 0;
    int has_edge = rd.Bit(has_edge_model);
    if (has_edge) {
      uint32_t d = distance.Decode(rd);
      if (static_cast<uint64_t>(d) + 1 > fi) Fail("corrupt: back reference too far");
      const std::vector<uint32_t>& gf = out[fi - 1 - d];
      size_t gs = gf.size();
      uint64_t j = Small(rd, edge_tri, edge_poly, gs);
      k = Small(rd, rot_tri, rot_poly, s);
      if (j >= gs || k >= s) Fail("corrupt: edge index out of range");
      face[k] = gf[(j + 1) % gs];
      face[(k + 1) % s] = gf[j];
      done = {face[k], face[(k + 1) % s]};
      touch(face[k]);
      touch(face[(k + 1) % s]);
      start = 2;
    }
    int ctx = has_edge ? 1 : 0;
    for (uint64_t i = start; i < s; i++) {
      uint32_t v = decode_vertex(ctx, done);
      face[(k + i) % s] = v;
      touch(v);
      done.push_back(v);
    }
    for (size_t i = 0; i < s; i++) {
      uint32_t a = face[i], b = face[(i + 1) % s];
      if (a != b) {
        known[a].insert(b);
        known[b].insert(a);
      }
    }
    out.push_back(std::move(face));
    corners_done += s;
    rd.CheckOverrun("connectivity");
  }
  if (corners_done != corners) Fail("corrupt: corner count mismatch");
  if (rd.Direct(24) != 0xC0FFEEu) Fail("corrupt: connectivity end marker");
  rd.CheckOverrun("connectivity");
  return out;
}

// ---------------------------------------------------------------------------
// 9.1: topology derived from the faces.

struct Para {
  uint32_t a, b, c;
};

struct Topology {
  std::vector<uint32_t> order;               // traversal order
  std::vector<uint32_t> rank;                // position in order
  std::vector<std::vector<uint32_t>> prior;  // traversed neighbours, increasing index
  std::vector<std::vector<Para>> para;       // at most 4 per vertex
  std::vector<std::vector<uint32_t>> ring;   // all neighbours, increasing index (9.1)
};

Topology BuildTopology(const Faces& faces, uint32_t V) {
  std::vector<std::set<uint32_t>> ring_set(V);
  for (const auto& f : faces)
    for (size_t i = 0; i < f.size(); i++) {
      uint32_t a = f[i], b = f[(i + 1) % f.size()];
      if (a == b) continue;
      ring_set[a].insert(b);
      ring_set[b].insert(a);
    }
  std::vector<std::vector<uint32_t>> ring(V);
  for (uint32_t v = 0; v < V; v++) ring[v].assign(ring_set[v].begin(), ring_set[v].end());

  Topology t;
  t.ring = ring;
  const uint32_t kNone = 0xFFFFFFFFu;
  t.rank.assign(V, kNone);
  for (uint32_t s = 0; s < V; s++) {
    if (t.rank[s] != kNone) continue;
    t.rank[s] = static_cast<uint32_t>(t.order.size());
    t.order.push_back(s);
    size_t head = t.order.size() - 1;
    while (head < t.order.size()) {
      uint32_t v = t.order[head++];
      for (uint32_t u : ring[v])
        if (t.rank[u] == kNone) {
          t.rank[u] = static_cast<uint32_t>(t.order.size());
          t.order.push_back(u);
        }
    }
  }
  t.prior.resize(V);
  for (uint32_t v = 0; v < V; v++)
    for (uint32_t u : ring[v])
      if (t.rank[u] < t.rank[v]) t.prior[v].push_back(u);

  // Fan triangles, and for each unordered edge the opposite corners in
  // (triangle, corner) order.
  std::vector<std::array<uint32_t, 3>> tri;
  for (const auto& f : faces)
    for (size_t k = 1; k + 1 < f.size(); k++) tri.push_back({f[0], f[k], f[k + 1]});
  std::map<std::pair<uint32_t, uint32_t>, std::vector<uint32_t>> opposite;
  auto key = [](uint32_t a, uint32_t b) { return std::make_pair(std::min(a, b), std::max(a, b)); };
  for (const auto& tr : tri)
    for (int k = 0; k < 3; k++) {
      uint32_t a = tr[(k + 1) % 3], b = tr[(k + 2) % 3];
      if (a != b) opposite[key(a, b)].push_back(tr[k]);
    }
  t.para.resize(V);
  for (const auto& tr : tri)
    for (int k = 0; k < 3; k++) {
      uint32_t v = tr[k], a = tr[(k + 1) % 3], b = tr[(k + 2) % 3];
      if (v == a || v == b || a == b) continue;
      if (t.rank[a] > t.rank[v] || t.rank[b] > t.rank[v]) continue;
      for (uint32_t c : opposite[key(a, b)]) {
        if (c == v || c == a || c == b || t.rank[c] > t.rank[v]) continue;
        if (t.para[v].size() < 4) t.para[v].push_back({a, b, c});
        break;
      }
    }
  return t;
}

// ---------------------------------------------------------------------------
// 9.2 - 9.5: one coefficient stream.

int64_t RoundedMean(int64_t sum, int64_t count) {  // floor((2 sum + count) / (2 count))
  int64_t num = 2 * sum + count, den = 2 * count;
  int64_t q = num / den;
  if ((num % den != 0) && ((num < 0) != (den < 0))) q--;
  return q;
}

struct StreamModels {
  BitModel sample;
  BitModel mode_bits[3];
  BitModel vzero[7][4];
  BitModel zero[3][7][4];
  BitModel sign[3][3];
  UIntModel mag[3][4];
};

std::vector<Frame> DecodeStream(Span bytes, size_t samples, const Topology& topo, bool spatial) {
  const size_t V = topo.order.size();
  auto models = std::make_unique<StreamModels>();
  StreamModels& M = *models;
  RangeDecoder rd(bytes);
  std::vector<Frame> out;
  std::vector<uint64_t> act(V, 0);
  for (size_t p = 0; p < samples; p++) {
    Frame q(3 * V, 0);
    const Frame* prev = out.empty() ? nullptr : &out.back();
    if (rd.Bit(M.sample)) {
      int mode = 0;
      if (spatial && rd.Bit(M.mode_bits[0]) == 1) mode = rd.Bit(M.mode_bits[1]) ? 2 : 1;
      std::fill(act.begin(), act.end(), 0);
      for (uint32_t v : topo.order) {
        const auto& pr = topo.prior[v];
        // 9.4 spatial context
        int s = 0;
        if (!spatial)
          s = 0;
        else if (pr.empty())
          s = 6;
        else {
          uint64_t S = 0, C = pr.size();
          for (uint32_t u : pr) S += act[u];
          if (2 * S < 1 * C)
            s = 0;
          else if (2 * S < 3 * C)
            s = 1;
          else if (2 * S < 5 * C)
            s = 2;
          else if (2 * S < 9 * C)
            s = 3;
          else if (2 * S < 17 * C)
            s = 4;
          else
            s = 5;
        }
        // 9.4 temporal context
        int t = 3;
        if (prev) {
          uint32_t A =
              Abs32((*prev)[3 * v]) + Abs32((*prev)[3 * v + 1]) + Abs32((*prev)[3 * v + 2]);
          t = A == 0 ? 0 : (A <= 2 ? 1 : 2);
        }
        // 9.3 prediction
        int32_t pred[3] = {0, 0, 0};
        if (mode == 2 && !topo.para[v].empty()) {
          for (int c = 0; c < 3; c++) {
            int64_t sum = 0;
            for (const Para& pa : topo.para[v])
              sum += static_cast<int64_t>(q[3 * pa.a + c]) + q[3 * pa.b + c] - q[3 * pa.c + c];
            pred[c] = Wrap32(RoundedMean(sum, static_cast<int64_t>(topo.para[v].size())));
          }
        } else if (mode != 0 && !pr.empty()) {
          for (int c = 0; c < 3; c++) {
            int64_t sum = 0;
            for (uint32_t u : pr) sum += q[3 * u + c];
            pred[c] = Wrap32(RoundedMean(sum, static_cast<int64_t>(pr.size())));
          }
        }
        // 9.5 residuals
        int32_t r[3] = {0, 0, 0};
        if (rd.Bit(M.vzero[s][t]) == 1) {
          int mc = std::min(s, 3);
          for (int c = 0; c < 3; c++) {
            int nonzero;
            if (c == 2 && r[0] == 0 && r[1] == 0)
              nonzero = 1;
            else
              nonzero = rd.Bit(M.zero[c][s][t]);
            if (nonzero) {
              int sc = pred[c] == 0 ? 0 : (pred[c] > 0 ? 1 : 2);
              int neg = rd.Bit(M.sign[c][sc]);
              r[c] = SignedFrom(neg, M.mag[c][mc].Decode(rd));
            }
          }
        }
        act[v] = static_cast<uint64_t>(Abs32(r[0])) + Abs32(r[1]) + Abs32(r[2]);
        for (int c = 0; c < 3; c++) q[3 * v + c] = Wrap32(static_cast<int64_t>(r[c]) + pred[c]);
      }
    }
    out.push_back(std::move(q));
  }
  rd.CheckOverrun("coefficient stream");
  return out;
}

// ---------------------------------------------------------------------------
// 3, 12: container.

struct Head {
  uint64_t V = 0, F = 0, T = 0;
  uint8_t scheme = 0, predictor = 0;
  uint64_t levels = 0;
  double step = 0, origin[3] = {0, 0, 0};
  uint64_t faces = 0, corners = 0;
  uint16_t version = 1;
  std::vector<std::string> frame_names;
};

struct Chunk {
  uint32_t type = 0;
  size_t offset = 0, end = 0;
  Span payload;
};

uint32_t FourCC(const char* s) {
  return static_cast<uint32_t>(static_cast<uint8_t>(s[0])) |
         static_cast<uint32_t>(static_cast<uint8_t>(s[1])) << 8 |
         static_cast<uint32_t>(static_cast<uint8_t>(s[2])) << 16 |
         static_cast<uint32_t>(static_cast<uint8_t>(s[3])) << 24;
}

// 2.1: read and check a chunk at `offset`; `expected` 0 accepts any type.
Chunk ReadChunk(const Bytes& file, uint64_t offset, uint32_t expected, const char* what) {
  const uint64_t size = file.size();
  if (offset > size || size - offset < 16) Fail(std::string("truncated: chunk ") + what);
  Reader r(file.data() + offset, 12);
  Chunk c;
  c.type = r.U32("type");
  uint64_t length = r.U64("length");
  if (expected != 0 && c.type != expected) Fail(std::string("corrupt: expected chunk ") + what);
  if (length > size - offset - 16) Fail(std::string("truncated: chunk ") + what);
  uint32_t crc = Reader(file.data() + offset + 12 + length, 4).U32("crc");
  if (Crc32c(file.data() + offset, 12 + length) != crc)
    Fail(std::string("corrupt: CRC of chunk ") + what);
  c.offset = offset;
  c.end = offset + 16 + length;
  c.payload = Span{file.data() + offset + 12, static_cast<size_t>(length)};
  return c;
}

Head ParseHead(Span payload) {
  Reader r(payload);
  Head h;
  uint16_t version = r.U16("HEAD version");
  if (version == 0) Fail("corrupt: version 0");
  if (version > 2) Fail("refused: format version newer than this reader");
  h.version = version;
  h.V = r.Var("V");
  h.F = r.Var("F");
  h.T = r.Var("T");
  h.scheme = r.U8("scheme");
  h.levels = r.Var("levels");
  uint8_t compensation = r.U8("compensation");
  h.predictor = r.U8("predictor");
  uint8_t target = r.U8("target");
  double target_value = r.F64("target_value");
  h.step = r.F64("step");
  for (double& o : h.origin) o = r.F64("origin");
  h.faces = r.Var("faces");
  h.corners = r.Var("corners");
  if (h.V < 1 || h.V > (1u << 26)) Fail("corrupt: V out of range");
  if (h.F < 1 || h.F > (1ull << 31)) Fail("corrupt: F out of range");
  if (h.T < 1 || h.T > 256) Fail("corrupt: T out of range");
  if (h.scheme > 2 || h.levels > 8 || compensation > (version >= 2 ? 3 : 2) || h.predictor > 1 ||
      target > 3)
    Fail("corrupt: HEAD enum out of range");
  if (!std::isfinite(target_value) || !(target_value >= 0)) Fail("corrupt: target_value");
  if (!(h.step > 0) || !std::isfinite(h.step)) Fail("corrupt: grid step");
  for (double o : h.origin)
    if (!std::isfinite(o)) Fail("corrupt: grid origin");
  if (h.corners >= (1ull << 32) || h.faces > h.corners / 3) Fail("corrupt: faces/corners");
  uint8_t format = r.U8("source.format");
  if (format > 4) Fail("corrupt: source format");
  double frame_rate = r.F64("frame_rate");
  float pc2_start_frame = r.F32("pc2_start_frame");
  float pc2_sample_rate = r.F32("pc2_sample_rate");
  if (!std::isfinite(frame_rate) || !(frame_rate >= 0)) Fail("corrupt: frame_rate");
  if (!std::isfinite(pc2_start_frame) || !std::isfinite(pc2_sample_rate))
    Fail("corrupt: PC2 fields");
  uint64_t time_count = r.Var("time_count");
  if (time_count != 0 && time_count != h.F) Fail("corrupt: time count");
  if (time_count > r.Remaining() / 4) Fail("corrupt: frame times");
  for (uint64_t i = 0; i < time_count; i++)
    if (!std::isfinite(r.F32("time"))) Fail("corrupt: frame time");
  uint64_t name_count = r.Var("name_count");
  if (name_count != 0 && name_count != h.F) Fail("corrupt: name count");
  if (name_count > r.Remaining()) Fail("corrupt: frame names");
  for (uint64_t i = 0; i < name_count; i++) {
    Span s = r.Blob("frame name");
    std::string name(reinterpret_cast<const char*>(s.data), s.size);
    if (name.empty() || name.size() > 255 || name == "." || name == ".." ||
        name.find_first_of(std::string("/\\\0", 3)) != std::string::npos)
      Fail("corrupt: unsafe frame name");
    h.frame_names.push_back(std::move(name));
  }
  r.ExpectEnd("HEAD");
  return h;
}

void ParseMeta(Span payload) {  // 5.2: only validated; metadata never affects decoding
  Reader r(payload);
  uint64_t count = r.Var("META count");
  if (count > payload.size / 2) Fail("corrupt: META count");
  for (uint64_t i = 0; i < count; i++) {
    r.Blob("META key");
    r.Blob("META value");
  }
  r.ExpectEnd("META");
}

// 5.4: the ATTR chunk (format 1.1): the mesh's static attributes (5.5: ATR2).
struct AttrTable {
  uint64_t N = 0;
  std::vector<float> values;     // N x D
  std::vector<uint32_t> corner;  // C entries, or empty
};
struct Attributes {
  bool present = false;
  std::vector<std::tuple<uint64_t, uint8_t, std::string>> statements;
  AttrTable uv, normal;
};
constexpr uint32_t kNoValue = 0xFFFFFFFFu;

// 5.4 / 5.5: a table's N, bits and grid; a code's float (ordered bits, or
// the grid point).
struct Grid {
  uint8_t bits = 0;
  double origin[3] = {0, 0, 0}, step[3] = {0, 0, 0};
};

Grid ParseTableHead(Reader& r, int D, AttrTable* t) {
  Grid g;
  t->N = r.Var("ATTR N");
  g.bits = r.U8("ATTR bits");
  if (t->N < 1 || t->N > (1ull << 26)) Fail("corrupt: ATTR N");
  if (g.bits > 24) Fail("corrupt: ATTR bits");
  if (g.bits > 0) {
    for (int d = 0; d < D; d++) g.origin[d] = r.F64("ATTR origin");
    for (int d = 0; d < D; d++) g.step[d] = r.F64("ATTR step");
    for (int d = 0; d < D; d++)
      if (!std::isfinite(g.origin[d]) || !std::isfinite(g.step[d]) || !(g.step[d] >= 0))
        Fail("corrupt: ATTR grid");
  }
  return g;
}

float CodeToFloat(const Grid& g, int d, uint32_t code) {
  float x;
  if (g.bits == 0) {
    const uint32_t b = code >= 0x80000000u ? code ^ 0x7FFFFFFFu : code;
    std::memcpy(&x, &b, 4);
  } else {
    const double prod = static_cast<double>(code) * g.step[d];
    const double sum = g.origin[d] + prod;
    x = static_cast<float>(sum);
  }
  return x;
}

AttrTable ParseAttrTable(Reader& r, int D, const Faces& faces, uint64_t V) {
  AttrTable t;
  const Grid g = ParseTableHead(r, D, &t);
  Span vblob = r.Blob("ATTR values");
  Span cblob = r.Blob("ATTR corners");
  if (t.N > 2048 * static_cast<uint64_t>(vblob.size)) Fail("corrupt: ATTR N for its values stream");
  {
    RangeDecoder rd(vblob);
    SIntModel m[3];
    uint32_t prev[3] = {0, 0, 0};
    for (uint64_t i = 0; i < t.N; i++) {
      for (int d = 0; d < D; d++) {
        prev[d] = static_cast<uint32_t>(prev[d] + static_cast<uint32_t>(m[d].Decode(rd)));
        if (g.bits > 0 && prev[d] > (1u << g.bits) - 1) Fail("corrupt: ATTR value off its grid");
        t.values.push_back(CodeToFloat(g, d, prev[d]));
      }
      rd.CheckOverrun("ATTR values");
    }
  }
  if (cblob.size > 0) {
    RangeDecoder rd(cblob);
    BitModel none, same;
    SIntModel delta;
    std::vector<uint32_t> last(V, kNoValue);
    int64_t next_new = 0;
    for (const auto& face : faces) {
      for (uint32_t v : face) {
        if (rd.Bit(none) == 1) {
          t.corner.push_back(kNoValue);
        } else {
          int64_t idx;
          if (last[v] != kNoValue && rd.Bit(same) == 1) {
            idx = last[v];
          } else {
            idx = next_new + delta.Decode(rd);
            if (idx < 0 || static_cast<uint64_t>(idx) >= t.N)
              Fail("corrupt: ATTR index out of range");
          }
          t.corner.push_back(static_cast<uint32_t>(idx));
          last[v] = static_cast<uint32_t>(idx);
          next_new = std::max(next_new, idx + 1);
        }
        rd.CheckOverrun("ATTR corners");
      }
    }
  }
  return t;
}

// 5.5: the ATR2 chunk (format 1.2): the same content, predicted streams.
// use(list, x, cap) of 5.5: x to the front, the list at most cap long.
void UseFront(std::vector<uint32_t>& list, uint32_t x, size_t cap) {
  auto it = std::find(list.begin(), list.end(), x);
  if (it != list.end()) list.erase(it);
  list.insert(list.begin(), x);
  if (list.size() > cap) list.pop_back();
}

std::vector<uint32_t> DecodeAtr2Corners(Span blob, const Faces& faces, uint64_t V, uint64_t N) {
  RangeDecoder rd(blob);
  BitModel none, hit, own;
  UIntModel which;
  SIntModel delta;
  std::vector<std::vector<uint32_t>> seen(V);
  int64_t next_new = 0;
  std::vector<uint32_t> corner;
  for (const auto& face : faces) {
    for (uint32_t v : face) {
      if (rd.Bit(none) == 1) {
        corner.push_back(kNoValue);
      } else {
        int64_t idx;
        if (!seen[v].empty() && rd.Bit(hit) == 1) {
          const uint32_t i = seen[v].size() > 1 ? which.Decode(rd) : 0;
          if (i >= seen[v].size()) Fail("corrupt: ATR2 corner list index");
          idx = seen[v][i];
        } else if (v < N && rd.Bit(own) == 1) {
          idx = v;
        } else {
          idx = next_new + delta.Decode(rd);
          if (idx < 0 || static_cast<uint64_t>(idx) >= N) Fail("corrupt: ATR2 index out of range");
        }
        corner.push_back(static_cast<uint32_t>(idx));
        UseFront(seen[v], static_cast<uint32_t>(idx), 16);
        next_new = std::max(next_new, idx + 1);
      }
      rd.CheckOverrun("ATR2 corners");
    }
  }
  return corner;
}

uint32_t Ordered(uint32_t b) { return b >= 0x80000000u ? b ^ 0x7FFFFFFFu : b; }

uint32_t Derived(uint32_t u, uint32_t w) {
  float fu, fw;
  std::memcpy(&fu, &u, 4);
  std::memcpy(&fw, &w, 4);
  const double x = fu, y = fw;
  const double xx = x * x;
  const double yy = y * y;
  const double sum = xx + yy;
  const double s = 1.0 - sum;
  if (!(s > 0)) return 0;
  const float r = static_cast<float>(std::sqrt(s));
  uint32_t b;
  std::memcpy(&b, &r, 4);
  return b;
}

AttrTable ParseAtr2Table(Reader& r, int D, const Faces& faces, uint64_t V,
                         const AttrTable* uv_table) {
  AttrTable t;
  const Grid g = ParseTableHead(r, D, &t);
  const uint8_t corner_source = r.U8("ATR2 corner_source");
  if (corner_source > 1) Fail("corrupt: ATR2 corner_source");
  if (corner_source == 1) {
    if (D != 3 || uv_table == nullptr || uv_table->corner.empty())
      Fail("corrupt: ATR2 corner_source 1 without UV corners");
    for (uint32_t c : uv_table->corner)
      if (c != kNoValue && c >= t.N) Fail("corrupt: ATR2 UV corner out of the normals' range");
    t.corner = uv_table->corner;
  } else {
    Span cblob = r.Blob("ATR2 corners");
    if (cblob.size > 0) t.corner = DecodeAtr2Corners(cblob, faces, V, t.N);
  }
  Span vblob = r.Blob("ATR2 values");
  if (t.N > 2048 * static_cast<uint64_t>(vblob.size)) Fail("corrupt: ATR2 N for its values stream");
  // Values: codes in traversal order (5.5).
  RangeDecoder rd(vblob);
  BitModel copy, near, axis0, axis1, sign;
  UIntModel which;
  SIntModel far, coord[3], magnitude;
  std::vector<uint32_t> codes(t.N * D, 0);
  std::vector<int64_t> position(t.N, -1);
  std::vector<uint64_t> order;
  int64_t last_source = -1;
  std::vector<std::vector<uint32_t>> at_vertex(V);
  // Codes value x; face and k (a corner index into that face) when coded at a corner.
  auto code_value = [&](uint64_t x, const std::vector<uint32_t>* face_corner_values, size_t k,
                        uint32_t vertex) {
    const int64_t p = static_cast<int64_t>(order.size());
    std::vector<int64_t> candidates;
    auto add = [&](int64_t pos) {
      if (candidates.size() < 8) candidates.push_back(pos);
    };
    if (last_source + 1 < p) add(last_source + 1);
    int64_t face_first = -1;
    if (face_corner_values) {
      for (size_t j = 0; j < face_corner_values->size(); j++) {
        const uint32_t y = (*face_corner_values)[j];
        if (j == k || y == kNoValue || position[y] < 0) continue;
        if (face_first < 0 && candidates.size() < 8) face_first = int64_t(candidates.size());
        add(position[y]);
      }
      for (uint32_t y : at_vertex[vertex]) add(position[y]);
    }
    if (rd.Bit(copy) == 1) {
      int64_t src;
      if (!candidates.empty() && rd.Bit(near) == 1) {
        const uint32_t i = candidates.size() > 1 ? which.Decode(rd) : 0;
        if (i >= candidates.size()) Fail("corrupt: ATR2 candidate index");
        src = candidates[i];
      } else {
        src = last_source + 1 + far.Decode(rd);
        if (src < 0 || src >= p) Fail("corrupt: ATR2 far position");
      }
      for (int d = 0; d < D; d++) codes[x * D + d] = codes[order[src] * D + d];
      last_source = src;
    } else {
      uint32_t pred[3] = {0, 0, 0};
      const int64_t base = face_first >= 0 ? candidates[face_first] : p - 1;
      if (base >= 0)
        for (int d = 0; d < D; d++) pred[d] = codes[order[base] * D + d];
      uint32_t* code = &codes[x * D];
      int a = -1;
      if (D == 3 && g.bits == 0) a = rd.Bit(axis0) == 0 ? 0 : 1 + rd.Bit(axis1);
      for (int d = 0; d < D; d++) {
        if (d == a) continue;
        code[d] = static_cast<uint32_t>(pred[d] + static_cast<uint32_t>(coord[d].Decode(rd)));
        if (g.bits > 0 && code[d] > (1u << g.bits) - 1) Fail("corrupt: ATR2 value off its grid");
      }
      if (a >= 0) {
        const int b = a == 0 ? 1 : 0, c = a == 2 ? 1 : 2;
        const uint32_t implied = Derived(Ordered(code[b]), Ordered(code[c]));
        const uint32_t sgn = static_cast<uint32_t>(rd.Bit(sign));
        const uint32_t mag =
            static_cast<uint32_t>(implied + static_cast<uint32_t>(magnitude.Decode(rd)));
        if (mag > 0x7FFFFFFFu) Fail("corrupt: ATR2 derived magnitude");
        code[a] = Ordered((sgn << 31) | mag);
      }
    }
    position[x] = p;
    order.push_back(x);
    rd.CheckOverrun("ATR2 values");
  };
  if (!t.corner.empty()) {
    size_t at = 0;
    for (const auto& face : faces) {
      std::vector<uint32_t> fv(t.corner.begin() + at, t.corner.begin() + at + face.size());
      for (size_t k = 0; k < face.size(); k++) {
        const uint32_t x = fv[k];
        if (x == kNoValue) continue;
        if (position[x] < 0) code_value(x, &fv, k, face[k]);
        UseFront(at_vertex[face[k]], x, 4);
      }
      at += face.size();
    }
  }
  for (uint64_t x = 0; x < t.N; x++)
    if (position[x] < 0) code_value(x, nullptr, 0, 0);
  for (uint64_t i = 0; i < t.N * D; i++)
    t.values.push_back(CodeToFloat(g, static_cast<int>(i % D), codes[i]));
  return t;
}

Attributes ParseAttributes(Span payload, const Faces& faces, uint64_t V, bool atr2) {
  Attributes a;
  a.present = true;
  Reader r(payload);
  const uint8_t flags = r.U8("ATTR flags");
  if (flags & 0xFC) Fail("corrupt: ATTR flags");
  const uint64_t S = r.Var("ATTR S");
  if (S > r.Remaining() / 3) Fail("corrupt: ATTR statement count");
  uint64_t before = 0;
  for (uint64_t i = 0; i < S; i++) {
    const uint64_t face = r.Var("ATTR before_face");
    const uint8_t kind = r.U8("ATTR kind");
    Span value = r.Blob("ATTR value");
    if (kind > 4) Fail("corrupt: ATTR kind");
    if (face < before || face > faces.size()) Fail("corrupt: ATTR before_face");
    before = face;
    a.statements.emplace_back(face, kind,
                              std::string(reinterpret_cast<const char*>(value.data), value.size));
  }
  if (atr2) {
    if (flags & 1) a.uv = ParseAtr2Table(r, 2, faces, V, nullptr);
    if (flags & 2) a.normal = ParseAtr2Table(r, 3, faces, V, (flags & 1) ? &a.uv : nullptr);
  } else {
    if (flags & 1) a.uv = ParseAttrTable(r, 2, faces, V);
    if (flags & 2) a.normal = ParseAttrTable(r, 3, faces, V);
  }
  r.ExpectEnd("ATTR");
  return a;
}

struct IndexEntry {
  uint64_t offset, first_frame, frames;
};

// ---------------------------------------------------------------------------
// 6: GOF chunk.

uint64_t EffectiveLevels(uint64_t n, uint64_t requested) {
  uint64_t levels = 0, count = n;
  while (count >= 2 && (requested == 0 || levels < requested)) {
    levels++;
    count = (count + 1) / 2;
  }
  return levels;
}

std::vector<std::vector<size_t>> Layout(size_t n, uint64_t L) {
  std::vector<std::vector<size_t>> subbands;
  std::vector<size_t> low;
  for (size_t p = size_t{1} << L; p < n; p += size_t{1} << L) low.push_back(p);
  if (!low.empty()) subbands.push_back(low);
  for (uint64_t l = L; l >= 1; l--) {
    size_t stride = size_t{1} << (l - 1);
    std::vector<size_t> band;
    for (size_t p = stride; p < n; p += 2 * stride) band.push_back(p);
    subbands.push_back(band);
  }
  return subbands;
}

struct Gof {
  bool boundary = false;
  size_t n = 0;
  uint64_t levels = 0, clusters = 0, disp_step = 0, key_step = 0;
  bool affine = false;  // 6.8 (version 2)
  uint64_t blend_radius = 0, affine_shift = 0;
  std::vector<uint64_t> steps;
  Span key_section, labels_section, disp_section, coeff_section, corr_section;
  Frame key;  // decoded key frame, grid integers (6.3)
};

class Decoder {
 public:
  explicit Decoder(Bytes file) : file_(std::move(file)) {}

  void Open();
  // Decodes all frames, calling sink(frame floats) frame after frame.
  template <typename Sink>
  void DecodeAll(Sink&& sink);

  const Head& head() const { return head_; }
  const Attributes& attributes() const { return attributes_; }

 private:
  Gof ReadGof(size_t g);
  std::vector<uint32_t> DecodeLabels(const Gof& gof);
  std::vector<int32_t> DecodeDisplacements(const Gof& gof, size_t nd);  // [t][c][a] flattened
  // 6.8: the per-lane displacements D[t][3v+c] of an affine GOF, flattened [t][lane].
  std::vector<int32_t> AffineDisplacements(const Gof& gof, size_t nd,
                                           const std::vector<uint32_t>& label);
  std::vector<Frame> Reconstruct(const Gof& gof, const Frame* k_next, std::vector<uint32_t>& label);
  float ToFloat(int64_t q, int c) const {
    double t = static_cast<double>(q) * head_.step;
    double s = head_.origin[c] + t;
    return static_cast<float>(s);
  }
  std::vector<std::vector<float>> Corrections(const Gof& gof, const std::vector<Frame>& rec);

  Bytes file_;
  Head head_;
  Attributes attributes_;
  Faces faces_;
  Topology topo_;
  uint64_t G_ = 0;
  std::vector<IndexEntry> index_;
};

void Decoder::Open() {  // 2.3
  static const uint8_t kSig[8] = {0x89, 0x4D, 0x43, 0x57, 0x0D, 0x0A, 0x1A, 0x0A};
  const uint64_t size = file_.size();
  if (size < 8 || std::memcmp(file_.data(), kSig, 8) != 0) Fail("not an .mcw file");
  Chunk head = ReadChunk(file_, 8, FourCC("HEAD"), "HEAD");
  head_ = ParseHead(head.payload);
  if (head_.V > 64 * size) Fail("corrupt: too many vertices for the file size");
  Chunk conn = ReadChunk(file_, head.end, FourCC("CONN"), "CONN");
  faces_ = DecodeConnectivity(conn.payload, head_.V, head_.faces, head_.corners);
  if (size < conn.end + 16) Fail("truncated: no index");
  Reader footer(file_.data() + size - 16, 16);
  uint64_t index_offset = footer.U64("footer");
  uint32_t footer_crc = footer.U32("footer");
  uint32_t magic = footer.U32("footer");
  if (magic != FourCC("MCWE")) Fail("truncated: no footer");
  if (Crc32c(file_.data() + size - 16, 8) != footer_crc) Fail("corrupt: footer CRC");
  if (index_offset < conn.end || index_offset > size - 16) Fail("corrupt: index offset");
  Chunk indx = ReadChunk(file_, index_offset, FourCC("INDX"), "INDX");
  if (indx.end != size - 16) Fail("corrupt: bytes between index and footer");
  // 12.1
  Reader r(indx.payload);
  uint64_t count = r.Var("INDX count");
  if (count > (indx.payload.size - r.Pos()) / 10) Fail("corrupt: INDX count");
  for (uint64_t i = 0; i < count; i++) {
    IndexEntry e;
    e.offset = r.U64("INDX offset");
    e.first_frame = r.Var("INDX first_frame");
    e.frames = r.Var("INDX frames");
    if (e.first_frame > (1ull << 31) || e.frames > 256) Fail("corrupt: INDX entry");
    index_.push_back(e);
  }
  r.ExpectEnd("INDX");
  G_ = (head_.F + head_.T - 1) / head_.T;
  if (count != G_) Fail("corrupt: INDX entry count");
  // 5.1: the extra chunks between CONN and GOF 0.
  uint64_t at = conn.end, stop = index_[0].offset;
  while (at < stop) {
    Chunk c = ReadChunk(file_, at, 0, "extra");
    if (c.end > stop) Fail("corrupt: extra chunk overlaps the first GOF");
    // 15 item 2: the known types belong elsewhere.
    if (c.type == FourCC("HEAD") || c.type == FourCC("CONN") || c.type == FourCC("GOF ") ||
        c.type == FourCC("INDX"))
      Fail("corrupt: known chunk type in the extra region");
    if (c.type == FourCC("META")) ParseMeta(c.payload);
    if (c.type == FourCC("ATTR") || c.type == FourCC("ATR2")) {
      if (attributes_.present) Fail("corrupt: a second attributes chunk");
      attributes_ = ParseAttributes(c.payload, faces_, head_.V, c.type == FourCC("ATR2"));
    }
    at = c.end;
  }
  // 12.1, and 15 item 4: the GOF chunks tile the file from the end of the
  // extra region (= offset_0, where the loop above stopped) to INDX, each
  // starting where the previous one ends by its length field.
  uint64_t prev_end = conn.end;
  uint64_t next_at = at;
  for (uint64_t g = 0; g < G_; g++) {
    const IndexEntry& e = index_[g];
    if (e.first_frame != g * head_.T || e.frames != std::min(head_.T, head_.F - g * head_.T) ||
        e.offset < prev_end || e.offset >= index_offset)
      Fail("corrupt: INDX entry " + std::to_string(g));
    prev_end = e.offset + 16;
    if (e.offset != next_at) Fail("corrupt: bytes between chunks before GOF " + std::to_string(g));
    // The framing of GOF g (2.1 checks 1-3); its CRC is checked when it is read.
    if (size - e.offset < 16) Fail("truncated: chunk GOF");
    Reader fr(file_.data() + e.offset, 12);
    if (fr.U32("type") != FourCC("GOF ")) Fail("corrupt: expected chunk GOF");
    uint64_t length = fr.U64("length");
    if (length > size - e.offset - 16) Fail("truncated: chunk GOF");
    next_at = e.offset + 16 + length;
  }
  if (next_at != index_offset) Fail("corrupt: bytes between the last GOF and the index");
  topo_ = BuildTopology(faces_, static_cast<uint32_t>(head_.V));
}

Gof Decoder::ReadGof(size_t g) {  // 6.1
  Chunk c = ReadChunk(file_, index_[g].offset, FourCC("GOF "), "GOF");
  Reader r(c.payload);
  Gof gof;
  uint8_t flags = r.U8("GOF flags");
  gof.boundary = g + 1 < G_;
  if ((flags & 0xF8) != 0 || ((flags & 1) != 0) != gof.boundary) Fail("corrupt: GOF flags");
  if ((flags & 4) && head_.version < 2) Fail("corrupt: affine GOF in a version 1 file");
  gof.affine = (flags & 4) != 0;
  uint64_t n = r.Var("GOF n");
  if (n < 1 || n > 65536 || n != index_[g].frames) Fail("corrupt: GOF frame count");
  gof.n = static_cast<size_t>(n);
  gof.levels = r.Var("GOF levels");
  if (gof.levels > 16 || gof.levels != EffectiveLevels(n, head_.levels))
    Fail("corrupt: GOF levels");
  gof.clusters = r.Var("GOF clusters");
  if (gof.clusters < 1 || gof.clusters > head_.V) Fail("corrupt: GOF clusters");
  const uint64_t kMaxStep = 1u << 30;
  gof.disp_step = r.Var("disp_step");
  gof.key_step = r.Var("key_step");
  if (gof.disp_step < 1 || gof.disp_step > kMaxStep || gof.key_step < 1 || gof.key_step > kMaxStep)
    Fail("corrupt: GOF step");
  if (gof.affine) {
    gof.blend_radius = r.Var("blend_radius");
    gof.affine_shift = r.Var("affine_shift");
    if (gof.blend_radius > 7 || gof.affine_shift > 24) Fail("corrupt: affine GOF fields");
  }
  uint64_t S = r.Var("GOF S");
  if (S > gof.levels + 1 || S != Layout(gof.n, gof.levels).size())
    Fail("corrupt: GOF subband count");
  for (uint64_t s = 0; s < S; s++) {
    uint64_t step = r.Var("subband step");
    if (step < 1 || step > kMaxStep) Fail("corrupt: subband step");
    gof.steps.push_back(step);
  }
  gof.key_section = r.Blob("key frame section");
  gof.labels_section = r.Blob("labels section");
  gof.disp_section = r.Blob("displacements section");
  gof.coeff_section = r.Blob("coefficients section");
  if (flags & 2) gof.corr_section = r.Blob("corrections section");
  r.ExpectEnd("GOF");
  // 6.3: the key frame.
  std::vector<Frame> q = DecodeStream(gof.key_section, 1, topo_, head_.predictor == 1);
  gof.key.resize(3 * head_.V);
  for (size_t i = 0; i < gof.key.size(); i++)
    gof.key[i] = Wrap32(static_cast<int64_t>(q[0][i]) * static_cast<int64_t>(gof.key_step));
  return gof;
}

std::vector<uint32_t> Decoder::DecodeLabels(const Gof& gof) {  // 6.4
  std::vector<uint32_t> label(head_.V, 0);
  if (gof.clusters == 1) return label;
  BitModel same[3], fresh[3];
  UIntModel explicit_label;
  RangeDecoder rd(gof.labels_section);
  uint64_t next = 0;
  for (uint32_t v : topo_.order) {
    const auto& P = topo_.prior[v];
    bool has_pred = !P.empty();
    uint32_t pred = 0;
    int ctx = 0;
    if (has_pred) {
      // Most frequent label; ties go to the one that occurs first in P.
      size_t best_count = 0;
      for (size_t i = 0; i < P.size(); i++) {
        size_t cnt = 0;
        for (uint32_t u : P) cnt += label[u] == label[P[i]];
        if (cnt > best_count) {
          best_count = cnt;
          pred = label[P[i]];
        }
      }
      ctx = best_count == P.size() ? 1 : 2;
    }
    if (has_pred && rd.Bit(same[ctx]) == 0) {
      label[v] = pred;
      continue;
    }
    uint64_t l;
    if (rd.Bit(fresh[ctx]) == 0) {
      l = next++;
    } else {
      l = explicit_label.Decode(rd);
      if (l >= next) Fail("corrupt: label not yet introduced");
    }
    if (l >= gof.clusters) Fail("corrupt: label out of range");
    label[v] = static_cast<uint32_t>(l);
  }
  if (next != gof.clusters) Fail("corrupt: cluster count mismatch");
  rd.CheckOverrun("labels");
  return label;
}

std::vector<int32_t> Decoder::DecodeDisplacements(const Gof& gof, size_t nd) {  // 6.5
  const size_t K = gof.clusters;
  std::vector<int32_t> disp(nd * K * 3, 0);
  SIntModel first[3], rest[3];
  RangeDecoder rd(gof.disp_section);
  std::vector<int64_t> units(nd * K * 3, 0);
  for (size_t c = 0; c < K; c++)
    for (int a = 0; a < 3; a++) {
      int64_t d1 = 0, d2 = 0;
      for (size_t t = 0; t < nd; t++) {
        int64_t pred = t == 0 ? 0 : 2 * d1 - d2;
        int64_t d = pred + (t == 0 ? first[a].Decode(rd) : rest[a].Decode(rd));
        if (d < -(int64_t{1} << 30) || d > (int64_t{1} << 30) - 1) Fail("corrupt: displacement");
        units[(t * K + c) * 3 + a] = d;
        d2 = d1;
        d1 = d;
      }
    }
  rd.CheckOverrun("displacements");
  for (size_t i = 0; i < units.size(); i++) {
    int64_t d = units[i] * static_cast<int64_t>(gof.disp_step);
    if (d < -(int64_t{1} << 30) || d > (int64_t{1} << 30)) Fail("corrupt: displacement too large");
    disp[i] = static_cast<int32_t>(d);
  }
  return disp;
}

std::vector<int32_t> Decoder::AffineDisplacements(const Gof& gof, size_t nd,
                                                  const std::vector<uint32_t>& label) {
  const size_t K = gof.clusters, V = head_.V;
  // The parameters P[t][k][j].
  std::vector<int64_t> P(nd * K * 12, 0);
  SIntModel first[12], rest[12];
  RangeDecoder rd(gof.disp_section);
  for (size_t k = 0; k < K; k++)
    for (int j = 0; j < 12; j++) {
      int64_t d1 = 0, d2 = 0;
      for (size_t t = 0; t < nd; t++) {
        int64_t pred = t == 0 ? 0 : 2 * d1 - d2;
        int64_t d = pred + (t == 0 ? first[j].Decode(rd) : rest[j].Decode(rd));
        int64_t limit = j < 9 ? (int64_t{1} << 22) : (int64_t{1} << 30);
        if (d < -limit || d > limit) Fail("corrupt: affine parameter");
        P[(t * K + k) * 12 + j] = d;
        d2 = d1;
        d1 = d;
      }
    }
  rd.CheckOverrun("affine parameters");
  const int64_t ds = static_cast<int64_t>(gof.disp_step);
  for (size_t i = 0; i < P.size(); i++) {
    if (i % 12 < 9) continue;
    int64_t b = P[i] * ds;
    if (b < -(int64_t{1} << 30) || b > (int64_t{1} << 30)) Fail("corrupt: affine translation");
  }
  // Centres.
  std::vector<int64_t> sum(K * 3, 0), cnt(K, 0), centre(K * 3, 0);
  for (size_t v = 0; v < V; v++) {
    cnt[label[v]]++;
    for (int c = 0; c < 3; c++) sum[label[v] * 3 + c] += gof.key[3 * v + c];
  }
  auto floor_div = [](int64_t a, int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); };
  for (size_t k = 0; k < K; k++)
    for (int c = 0; c < 3; c++)
      centre[k * 3 + c] = floor_div(2 * sum[k * 3 + c] + cnt[k], 2 * cnt[k]);
  // Near clusters: R rounds over the 1-ring.
  const uint64_t R = gof.blend_radius;
  using HK = std::pair<uint64_t, uint64_t>;  // (hops, cluster)
  std::vector<std::vector<HK>> list(V);
  for (size_t v = 0; v < V; v++) list[v] = {{0, label[v]}};
  for (uint64_t round = 0; round < R; round++) {
    std::vector<std::vector<HK>> next(V);
    for (size_t v = 0; v < V; v++) {
      std::vector<HK> cand{{0, label[v]}};
      for (uint32_t u : topo_.ring[v])
        for (const HK& e : list[u]) cand.push_back({e.first + 1, e.second});
      std::sort(cand.begin(), cand.end());
      for (const HK& e : cand) {
        if (next[v].size() == 4) break;
        bool taken = false;
        for (const HK& x : next[v]) taken = taken || x.second == e.second;
        if (!taken) next[v].push_back(e);
      }
    }
    list = std::move(next);
  }
  // Displacements.
  const uint64_t shift = gof.affine_shift;
  auto round_shift = [&](int64_t x) {
    return shift == 0 ? x : (x + (int64_t{1} << (shift - 1))) >> shift;
  };
  std::vector<int32_t> D(nd * 3 * V, 0);
  for (size_t t = 0; t < nd; t++)
    for (size_t v = 0; v < V; v++) {
      int64_t W = 0;
      for (const HK& e : list[v]) W += static_cast<int64_t>(R + 1 - e.first);
      for (int c = 0; c < 3; c++) {
        int64_t acc = 0;
        for (const HK& e : list[v]) {
          const size_t k = e.second;
          const int64_t* p = &P[(t * K + k) * 12];
          int64_t u[3];
          for (int a = 0; a < 3; a++) u[a] = int64_t{gof.key[3 * v + a]} - centre[k * 3 + a];
          int64_t lin = p[3 * c] * u[0] + p[3 * c + 1] * u[1] + p[3 * c + 2] * u[2];
          acc += static_cast<int64_t>(R + 1 - e.first) * (p[9 + c] * ds + round_shift(lin));
        }
        int64_t d = floor_div(2 * acc + W, 2 * W);
        if (d < -(int64_t{1} << 30) || d > (int64_t{1} << 30)) Fail("corrupt: affine displacement");
        D[t * 3 * V + 3 * v + c] = static_cast<int32_t>(d);
      }
    }
  return D;
}

// 7: inverse lifting of one level, on the frames at multiples of `stride`.
void InverseLevel(std::vector<Frame>& X, size_t N, size_t stride, int scheme, const Frame* B) {
  if (N < 2) return;
  const size_t lanes = X[0].size();
  const int64_t m = (N + 1) / 2, h = N / 2;
  const bool use_boundary = B != nullptr && N % 2 == 0;
  const int64_t M = use_boundary ? m + 1 : m;
  auto sample = [&](int64_t j) -> Frame& { return X[static_cast<size_t>(j) * stride]; };
  auto mirror = [](int64_t i, int64_t count) -> int64_t {
    if (count == 1) return 0;
    int64_t period = 2 * (count - 1);
    i = ((i % period) + period) % period;
    if (i >= count) i = period - i;
    return i;
  };
  auto E = [&](int64_t j, size_t i) -> int32_t {
    int64_t k = mirror(j, M);
    return k == m ? (*B)[i] : sample(2 * k)[i];
  };
  auto D = [&](int64_t k, size_t i) -> int32_t {
    return sample(2 * std::clamp<int64_t>(k, 0, h - 1) + 1)[i];
  };
  auto wrap = [](uint32_t x) { return static_cast<int32_t>(x); };
  auto u = [](int32_t x) { return static_cast<uint32_t>(x); };
  // 1. undo the update
  if (scheme != 0 && h > 0)
    for (int64_t j = 1; j < m; j++)
      for (size_t i = 0; i < lanes; i++) {
        int32_t U = wrap(u(D(j - 1, i)) + u(D(j, i)) + 2u) >> 2;
        sample(2 * j)[i] = wrap(u(sample(2 * j)[i]) - u(U));
      }
  // 2. undo the prediction
  for (int64_t k = 0; k < h; k++)
    for (size_t i = 0; i < lanes; i++) {
      int32_t P;
      uint32_t a = u(E(k, i)), b = u(E(k + 1, i));
      if (scheme == 2) {
        uint32_t c = u(E(k - 1, i)), e = u(E(k + 2, i));
        P = wrap(9u * (a + b) - (c + e) + 8u) >> 4;
      } else {
        P = wrap(a + b + 1u) >> 1;
      }
      sample(2 * k + 1)[i] = wrap(u(sample(2 * k + 1)[i]) + u(P));
    }
}

std::vector<Frame> Decoder::Reconstruct(const Gof& gof, const Frame* k_next,
                                        std::vector<uint32_t>& label) {
  const size_t n = gof.n, lanes = 3 * head_.V;
  label = DecodeLabels(gof);
  const size_t nd = n - 1 + (gof.boundary ? 1 : 0);
  std::vector<int32_t> disp =
      gof.affine ? AffineDisplacements(gof, nd, label) : DecodeDisplacements(gof, nd);
  auto D = [&](size_t t_minus_1, size_t i) {
    return gof.affine ? disp[t_minus_1 * lanes + i]
                      : disp[(t_minus_1 * gof.clusters + label[i / 3]) * 3 + i % 3];
  };

  // 6.6: coefficients.
  std::vector<Frame> X(n);
  X[0] = gof.key;
  auto layout = Layout(n, gof.levels);
  Reader r(gof.coeff_section);
  const size_t S = layout.size();
  if (S == 0 && gof.coeff_section.size != 0) Fail("corrupt: coefficients for a one-frame GOF");
  std::vector<uint64_t> sizes;
  for (size_t s = 0; s + 1 < S; s++) sizes.push_back(r.Var("stream size"));
  for (size_t s = 0; s < S; s++) {
    Span stream;
    if (s + 1 < S) {
      if (sizes[s] > r.Remaining()) Fail("corrupt: stream size");
      Reader sub(gof.coeff_section.data + r.Pos(), static_cast<size_t>(sizes[s]));
      stream = sub.Rest();
      for (uint64_t i = 0; i < sizes[s]; i++) r.U8("stream");
    } else {
      stream = r.Rest();
    }
    std::vector<Frame> q = DecodeStream(stream, layout[s].size(), topo_, head_.predictor == 1);
    for (size_t j = 0; j < layout[s].size(); j++) {
      Frame& f = X[layout[s][j]];
      f.resize(lanes);
      for (size_t i = 0; i < lanes; i++)
        f[i] = Wrap32(static_cast<int64_t>(q[j][i]) * static_cast<int64_t>(gof.steps[s]));
    }
  }

  // 11.2
  Frame B;
  if (gof.boundary) {
    B = *k_next;
    for (size_t i = 0; i < lanes; i++) B[i] = Wrap32(static_cast<int64_t>(B[i]) - D(n - 1, i));
  }
  std::vector<size_t> N{n};
  for (uint64_t l = 1; l <= gof.levels; l++) N.push_back((N.back() + 1) / 2);
  for (uint64_t l = gof.levels; l >= 1; l--)
    InverseLevel(X, N[l - 1], size_t{1} << (l - 1), head_.scheme, gof.boundary ? &B : nullptr);
  for (size_t t = 1; t < n; t++)
    for (size_t i = 0; i < lanes; i++)
      X[t][i] = Wrap32(static_cast<int64_t>(X[t][i]) + D(t - 1, i));
  return X;
}

// 10: the corrections layer.
std::vector<std::vector<float>> Decoder::Corrections(const Gof& gof,
                                                     const std::vector<Frame>& rec) {
  const size_t n = gof.n, V = head_.V;
  std::vector<std::vector<float>> out(n, std::vector<float>(3 * V));
  Reader r(gof.corr_section);
  uint8_t kind = r.U8("corrections kind");
  uint64_t unit = r.Var("corrections unit");
  if (kind != 1 && kind != 2) Fail("corrupt: corrections kind");
  RangeDecoder rd(r.Rest());
  if (kind == 1) {  // 10.1
    if (unit < 1 || unit > (1u << 24)) Fail("corrupt: corrections unit");
    BitModel flag_model[3][2];
    SIntModel value[3];
    std::vector<int> prev_flag(V, 0);
    for (size_t t = 0; t < n; t++) {
      std::vector<int> flag(V, 0);
      for (uint32_t v : topo_.order) {
        int k = 0;
        for (uint32_t u : topo_.prior[v]) k += flag[u];
        k = std::min(k, 2);
        int f = rd.Bit(flag_model[k][prev_flag[v]]);
        flag[v] = f;
        for (int a = 0; a < 3; a++) {
          int64_t x = rec[t][3 * v + a];
          if (f) x += static_cast<int64_t>(value[a].Decode(rd)) * static_cast<int64_t>(unit);
          out[t][3 * v + a] = ToFloat(x, a);
        }
      }
      prev_flag = flag;
    }
  } else {  // 10.3
    int e2 = 0;
    std::frexp(head_.step, &e2);
    const int ge = e2 - 1;
    BitModel zero[32], sign[32];
    UIntModel mag[32];
    for (size_t t = 0; t < n; t++)
      for (uint32_t v : topo_.order)
        for (int a = 0; a < 3; a++) {
          float g = ToFloat(rec[t][3 * v + a], a);
          uint32_t bits;
          std::memcpy(&bits, &g, 4);
          int ctx;
          if (g == 0.0f)
            ctx = 31;
          else {
            int eb = static_cast<int>((bits >> 23) & 0xFF);
            int ulp_exp = std::max(eb, 1) - 150;
            ctx = std::clamp(ge - ulp_exp, 0, 30);
          }
          int64_t o = (bits & 0x80000000u) ? -static_cast<int64_t>(bits & 0x7FFFFFFFu) - 1
                                           : static_cast<int64_t>(bits);
          if (rd.Bit(zero[ctx]) == 1) {
            int neg = rd.Bit(sign[ctx]);
            int64_t m = static_cast<int64_t>(mag[ctx].Decode(rd)) + 1;
            o = neg ? o - m : o + m;
          }
          if (o < -(int64_t{1} << 31) || o > (int64_t{1} << 31) - 1)
            Fail("corrupt: float residual");
          uint32_t ob =
              o < 0 ? (static_cast<uint32_t>(-(o + 1)) | 0x80000000u) : static_cast<uint32_t>(o);
          std::memcpy(&out[t][3 * v + a], &ob, 4);
        }
  }
  rd.CheckOverrun("corrections");
  return out;
}

template <typename Sink>
void Decoder::DecodeAll(Sink&& sink) {
  const size_t lanes = 3 * head_.V;
  Gof next;
  bool have_next = false;
  for (size_t g = 0; g < G_; g++) {
    Gof gof = have_next ? std::move(next) : ReadGof(g);
    have_next = false;
    if (gof.boundary) {
      next = ReadGof(g + 1);  // its key frame is this GOF's boundary (11.1)
      have_next = true;
    }
    std::vector<uint32_t> label;
    std::vector<Frame> X = Reconstruct(gof, have_next ? &next.key : nullptr, label);
    if (gof.corr_section.size != 0) {
      for (auto& f : Corrections(gof, X)) sink(f);
    } else {
      std::vector<float> f(lanes);
      for (size_t t = 0; t < gof.n; t++) {
        for (size_t i = 0; i < lanes; i++) f[i] = ToFloat(X[t][i], static_cast<int>(i % 3));
        sink(f);
      }
    }
  }
}

// ---------------------------------------------------------------------------

struct Fnv1a64 {
  uint64_t h = 0xcbf29ce484222325ull;
  void Add(const uint8_t* p, size_t n) {
    for (size_t i = 0; i < n; i++) h = (h ^ p[i]) * 0x100000001b3ull;
  }
};

Bytes ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail("cannot open " + path);
  return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void FloatBytes(const std::vector<float>& f, std::vector<uint8_t>& out) {
  out.resize(4 * f.size());
  for (size_t i = 0; i < f.size(); i++) {
    uint32_t b;
    std::memcpy(&b, &f[i], 4);
    for (int k = 0; k < 4; k++) out[4 * i + k] = static_cast<uint8_t>(b >> (8 * k));
  }
}

int Main(int argc, char** argv) {
  bool raw = argc == 4 && std::string(argv[1]) == "--raw";
  if (!raw && argc != 2) {
    std::cerr << "usage: spec_decoder FILE.mcw | spec_decoder --raw FILE.mcw OUT.f32\n";
    return 2;
  }
  Decoder dec(ReadFile(argv[raw ? 2 : 1]));
  dec.Open();
  Fnv1a64 fnv;
  std::ofstream out;
  if (raw) {
    out.open(argv[3], std::ios::binary);
    if (!out) Fail(std::string("cannot write ") + argv[3]);
  }
  uint64_t frames = 0;
  std::vector<uint8_t> bytes;
  dec.DecodeAll([&](const std::vector<float>& f) {
    FloatBytes(f, bytes);
    fnv.Add(bytes.data(), bytes.size());
    if (raw)
      out.write(reinterpret_cast<const char*>(bytes.data()),
                static_cast<std::streamsize>(bytes.size()));
    frames++;
  });
  if (frames != dec.head().F) Fail("internal: frame count");
  for (const std::string& name : dec.head().frame_names)
    fnv.Add(reinterpret_cast<const uint8_t*>(name.data()), name.size());
  // Then the static attributes, as tests/golden/checksums.txt says (5.4).
  const Attributes& a = dec.attributes();
  if (a.present) {
    auto add_u32 = [&](uint32_t x) {
      const uint8_t b[4] = {uint8_t(x), uint8_t(x >> 8), uint8_t(x >> 16), uint8_t(x >> 24)};
      fnv.Add(b, 4);
    };
    auto add_floats = [&](const std::vector<float>& f) {
      FloatBytes(f, bytes);
      fnv.Add(bytes.data(), bytes.size());
    };
    add_floats(a.uv.values);
    for (uint32_t c : a.uv.corner) add_u32(c);
    add_floats(a.normal.values);
    for (uint32_t c : a.normal.corner) add_u32(c);
    for (const auto& [face, kind, value] : a.statements) {
      add_u32(static_cast<uint32_t>(face));
      add_u32(kind);
      fnv.Add(reinterpret_cast<const uint8_t*>(value.data()), value.size());
    }
  }
  if (raw) {
    out.close();
    if (!out) Fail(std::string("cannot write ") + argv[3]);
    return 0;
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(fnv.h));
  std::cout << dec.head().V << " " << dec.head().F << " " << hex << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Main(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "spec_decoder: " << e.what() << "\n";
    return 1;
  }
}
