// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
#include "pipeline/entropy/corrections.h"

#include <algorithm>
#include <memory>

#include "pipeline/format/bytes.h"
#include "pipeline/entropy/range_coder.h"

namespace mcw {

using entropy::BitModel;
using entropy::kDecodes;
using entropy::RangeDecoder;
using entropy::RangeEncoder;
using entropy::SIntModel;
using entropy::UIntModel;

namespace {

struct CorrectionModels {
  BitModel flag[3][2];  // prior neighbours flagged (0, 1, 2+) x same vertex flagged in the previous
                        // frame
  SIntModel value[3];
};

int FlagContext(const Topology& topo, const uint8_t* flags, uint32_t v) {
  int count = 0;
  for (uint32_t i = topo.prior_offsets[v]; i < topo.prior_offsets[v + 1] && count < 2; ++i)
    count += flags[topo.prior[i]];
  return count;
}

// The float residual's context: how many float ulps of the grid point fit in
// one grid step (log2), which bounds |r|. 0 when the grid is at least as
// coarse as float there (r is then almost always 0), 31 for the point 0.
int UlpContext(float grid_point, int grid_exponent) {
  if (grid_point == 0) return 31;
  const int e =
      int((std::bit_cast<uint32_t>(grid_point) >> 23) & 0xff);  // biased exponent; 0 = subnormal
  const int ulp_exponent = (e == 0 ? 1 : e) - 127 - 23;
  return std::clamp(grid_exponent - ulp_exponent, 0, 30);
}

struct ResidualModels {
  BitModel zero[32];
  BitModel sign[32];
  UIntModel mag[32];
};

// The max-error correction syntax, one definition for both directions
// (range_coder.h): corr holds n frames of 3 topo.V values (in units), read
// when encoding and written when decoding (all zero on entry). Per frame,
// per vertex in traversal order: "corrected" (context: how many of its
// traversed neighbours are, 0 / 1 / 2+, and whether it was in the previous
// frame), then, when it is, its three values.
template <class Coder, class Value>
void CodeMaxErrorCorrections(Coder& rc, const Topology& topo, uint32_t n, Value* corr) {
  auto m = std::make_unique<CorrectionModels>();
  const size_t lanes = size_t(topo.V) * 3;
  std::vector<uint8_t> flags(topo.V, 0), prev(topo.V, 0);
  for (uint32_t t = 0; t < n; ++t) {
    Value* c = corr + size_t(t) * lanes;
    for (uint32_t v : topo.order) {
      Value* cv = c + 3 * size_t(v);
      const bool f = rc.Code(m->flag[FlagContext(topo, flags.data(), v)][prev[v]],
                             cv[0] != 0 || cv[1] != 0 || cv[2] != 0);
      flags[v] = f;
      if (!f) continue;
      for (int a = 0; a < 3; ++a) {
        const int32_t value = m->value[a].Code(rc, cv[a]);
        if constexpr (kDecodes<Coder>) cv[a] = value;
      }
    }
    std::swap(flags, prev);
    std::fill(flags.begin(), flags.end(), 0);
  }
}

// The float residual syntax, one definition for both directions: x holds n
// frames of 3 topo.V floats, read when encoding and written when decoding;
// q the grid ints they are coded against. Per frame, vertex in traversal
// order and axis, r = ord(x) - ord(grid point) (context: UlpContext): "not
// zero", then its sign and |r| - 1. Decoding checks that ord(x) is an int32.
template <class Coder, class Float>
Status CodeFloatResiduals(Coder& rc, const Topology& topo, const Grid& grid, uint32_t n,
                          const int32_t* q, Float* x) {
  int ge = 0;
  std::frexp(grid.step, &ge);
  ge -= 1;  // grid.step = 2^ge for the lossless grid
  auto m = std::make_unique<ResidualModels>();
  const size_t lanes = size_t(topo.V) * 3;
  for (uint32_t t = 0; t < n; ++t) {
    for (uint32_t v : topo.order) {
      for (int a = 0; a < 3; ++a) {
        const size_t i = size_t(t) * lanes + 3 * size_t(v) + a;
        const float g = grid.ToFloat(q[i], a);
        const int ctx = UlpContext(g, ge);
        const int64_t grid_order = FloatOrder(g);
        int64_t r_in = 0;  // decoding: ignored
        if constexpr (!kDecodes<Coder>) r_in = int64_t(FloatOrder(x[i])) - grid_order;
        int64_t r = 0;
        if (rc.Code(m->zero[ctx], r_in != 0)) {
          const bool neg = rc.Code(m->sign[ctx], r_in < 0);
          const uint32_t mag_in = static_cast<uint32_t>((r_in < 0 ? -r_in : r_in) - 1);
          const int64_t mag = int64_t(m->mag[ctx].Code(rc, mag_in)) + 1;
          r = neg ? -mag : mag;
        }
        if constexpr (kDecodes<Coder>) {
          const int64_t o = grid_order + r;
          if (o < INT32_MIN || o > INT32_MAX) return CorruptError("float residual out of range");
          x[i] = FloatFromOrder(static_cast<int32_t>(o));
        }
      }
    }
  }
  return Status::Ok();
}

}  // namespace

std::vector<uint8_t> EncodeMaxErrorCorrections(const Topology& topo, uint32_t n,
                                               const int32_t* corr, int32_t unit) {
  ByteWriter w;
  w.U8(static_cast<uint8_t>(CorrectionKind::kMaxError));
  w.Var(uint32_t(unit));
  RangeEncoder rc;
  CodeMaxErrorCorrections(rc, topo, n, corr);
  std::vector<uint8_t> body = rc.Finish();
  w.Bytes(body.data(), body.size());
  return std::move(w.data());
}

std::vector<uint8_t> EncodeFloatResiduals(const Topology& topo, const Grid& grid, uint32_t n,
                                          const int32_t* q, const float* x) {
  ByteWriter w;
  w.U8(static_cast<uint8_t>(CorrectionKind::kFloatResidual));
  w.Var(0);
  RangeEncoder rc;
  CodeFloatResiduals(rc, topo, grid, n, q, x).IgnoreError();  // encoding checks nothing
  std::vector<uint8_t> body = rc.Finish();
  w.Bytes(body.data(), body.size());
  return std::move(w.data());
}

Status ApplyCorrections(const Topology& topo, const Grid& grid, uint32_t n, const uint8_t* data,
                        size_t size, const int32_t* q, float* out) {
  // Step 1: the layer's kind and unit.
  ByteReader r(data, size);
  const uint8_t kind = r.U8();
  const uint64_t unit = r.Var();
  if (!r.ok()) return CorruptError("correction layer header cut off");
  RangeDecoder rd(r.position(), r.remaining());
  const size_t count = size_t(n) * topo.V * 3;
  // Step 2: its body, decoded into the output floats.
  if (kind == uint8_t(CorrectionKind::kMaxError)) {
    if (unit == 0 || unit > (1u << 24)) return CorruptError("correction unit out of range");
    std::vector<int32_t> corr(count, 0);
    CodeMaxErrorCorrections(rd, topo, n, corr.data());
    for (size_t i = 0; i < count; i += 3)
      for (int a = 0; a < 3; ++a)
        out[i + a] = grid.ToFloat(int64_t(q[i + a]) + int64_t(corr[i + a]) * int64_t(unit), a);
  } else if (kind == uint8_t(CorrectionKind::kFloatResidual)) {
    MCW_RETURN_IF_ERROR(CodeFloatResiduals(rd, topo, grid, n, q, out));
  } else {
    return CorruptError("unknown correction layer kind " + std::to_string(kind));
  }
  if (rd.overrun() > 4) return CorruptError("correction layer ends early");
  return Status::Ok();
}

}  // namespace mcw
