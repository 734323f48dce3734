// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
#include "pipeline/entropy/corrections.h"

#include <algorithm>
#include <memory>

#include "pipeline/format/bytes.h"
#include "pipeline/entropy/range_coder.h"

namespace mcw {

using entropy::BitModel;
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

}  // namespace

std::vector<uint8_t> EncodeMaxErrorCorrections(const Topology& topo, uint32_t n,
                                               const int32_t* corr, int32_t unit) {
  ByteWriter w;
  w.U8(static_cast<uint8_t>(CorrectionKind::kMaxError));
  w.Var(uint32_t(unit));
  RangeEncoder rc;
  auto m = std::make_unique<CorrectionModels>();
  const size_t lanes = size_t(topo.V) * 3;
  std::vector<uint8_t> flags(topo.V, 0), prev(topo.V, 0);
  for (uint32_t t = 0; t < n; ++t) {
    const int32_t* c = corr + size_t(t) * lanes;
    for (uint32_t v : topo.order) {
      const bool f = c[3 * v] != 0 || c[3 * v + 1] != 0 || c[3 * v + 2] != 0;
      rc.Encode(m->flag[FlagContext(topo, flags.data(), v)][prev[v]], f);
      flags[v] = f;
      if (f)
        for (int a = 0; a < 3; ++a) m->value[a].Encode(rc, c[3 * v + a]);
    }
    std::swap(flags, prev);
    std::fill(flags.begin(), flags.end(), 0);
  }
  std::vector<uint8_t> body = rc.Finish();
  w.Bytes(body.data(), body.size());
  return std::move(w.data());
}

std::vector<uint8_t> EncodeFloatResiduals(const Topology& topo, const Grid& grid, uint32_t n,
                                          const int32_t* q, const float* x) {
  ByteWriter w;
  w.U8(static_cast<uint8_t>(CorrectionKind::kFloatResidual));
  w.Var(0);
  int ge = 0;
  std::frexp(grid.step, &ge);
  ge -= 1;  // grid.step = 2^ge for the lossless grid
  RangeEncoder rc;
  auto m = std::make_unique<ResidualModels>();
  const size_t lanes = size_t(topo.V) * 3;
  for (uint32_t t = 0; t < n; ++t) {
    for (uint32_t v : topo.order) {
      for (int a = 0; a < 3; ++a) {
        const size_t i = size_t(t) * lanes + 3 * size_t(v) + a;
        const float g = grid.ToFloat(q[i], a);
        const int64_t r = int64_t(FloatOrder(x[i])) - FloatOrder(g);
        const int ctx = UlpContext(g, ge);
        rc.Encode(m->zero[ctx], r != 0);
        if (r == 0) continue;
        rc.Encode(m->sign[ctx], r < 0);
        m->mag[ctx].Encode(rc, static_cast<uint32_t>((r < 0 ? -r : r) - 1));
      }
    }
  }
  std::vector<uint8_t> body = rc.Finish();
  w.Bytes(body.data(), body.size());
  return std::move(w.data());
}

Status ApplyCorrections(const Topology& topo, const Grid& grid, uint32_t n, const uint8_t* data,
                        size_t size, const int32_t* q, float* out) {
  ByteReader r(data, size);
  const uint8_t kind = r.U8();
  const uint64_t unit = r.Var();
  if (!r.ok()) return CorruptError("correction layer header cut off");
  RangeDecoder rd(r.position(), r.remaining());
  const size_t lanes = size_t(topo.V) * 3;
  if (kind == uint8_t(CorrectionKind::kMaxError)) {
    if (unit == 0 || unit > (1u << 24)) return CorruptError("correction unit out of range");
    auto m = std::make_unique<CorrectionModels>();
    std::vector<uint8_t> flags(topo.V, 0), prev(topo.V, 0);
    for (uint32_t t = 0; t < n; ++t) {
      for (uint32_t v : topo.order) {
        const bool f = rd.Decode(m->flag[FlagContext(topo, flags.data(), v)][prev[v]]);
        flags[v] = f;
        for (int a = 0; a < 3; ++a) {
          const size_t i = size_t(t) * lanes + 3 * size_t(v) + a;
          int64_t value = q[i];
          if (f) value += int64_t(m->value[a].Decode(rd)) * int64_t(unit);
          out[i] = grid.ToFloat(value, a);
        }
      }
      std::swap(flags, prev);
      std::fill(flags.begin(), flags.end(), 0);
    }
  } else if (kind == uint8_t(CorrectionKind::kFloatResidual)) {
    int ge = 0;
    std::frexp(grid.step, &ge);
    ge -= 1;
    auto m = std::make_unique<ResidualModels>();
    for (uint32_t t = 0; t < n; ++t) {
      for (uint32_t v : topo.order) {
        for (int a = 0; a < 3; ++a) {
          const size_t i = size_t(t) * lanes + 3 * size_t(v) + a;
          const float g = grid.ToFloat(q[i], a);
          const int ctx = UlpContext(g, ge);
          int64_t o = FloatOrder(g);
          if (rd.Decode(m->zero[ctx])) {
            const bool neg = rd.Decode(m->sign[ctx]);
            const int64_t mag = int64_t(m->mag[ctx].Decode(rd)) + 1;
            o += neg ? -mag : mag;
          }
          if (o < INT32_MIN || o > INT32_MAX) return CorruptError("float residual out of range");
          out[i] = FloatFromOrder(static_cast<int32_t>(o));
        }
      }
    }
  } else {
    return CorruptError("unknown correction layer kind " + std::to_string(kind));
  }
  if (rd.overrun() > 4) return CorruptError("correction layer ends early");
  return Status::Ok();
}

}  // namespace mcw
