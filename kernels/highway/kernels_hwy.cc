// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Highway SIMD versions of the kernels, compiled for every target Highway
// supports here and chosen at run time (HWY_DYNAMIC_DISPATCH). Each loop is
// the scalar reference's arithmetic on vectors: two's-complement wrapping
// int32 lanes, arithmetic shifts, and for the few floating-point steps the
// same operations in the same order (no fused multiply-add), so every target
// gives the scalar reference's bits. Pieces shorter than a vector (tails,
// and the lifting's heads before an aligned row position) take the scalar
// reference's arithmetic lane by lane.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "kernels/highway/kernels_hwy.cc"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include <algorithm>
#include <vector>

#include "kernels/highway/highway.h"
#include "kernels/lifting_plan.h"
#include "kernels/scalar/scalar.h"

HWY_BEFORE_NAMESPACE();
namespace mcw::kernels::highway {
namespace HWY_NAMESPACE {

namespace hn = hwy::HWY_NAMESPACE;

// ---------------------------------------------------------------- lifting

// Lanes before `p` is aligned to a whole vector: a load or store that
// straddles two cache lines costs about twice as much, and it is the written
// row that is made aligned (it is read and written; the others only read).
template <class D>
size_t HeadToAlign(D d, const int32_t* p, size_t lanes) {
  const size_t bytes = hn::Lanes(d) * sizeof(int32_t);
  const size_t mis = reinterpret_cast<uintptr_t>(p) % bytes;
  return std::min(lanes, mis == 0 ? 0 : (bytes - mis) / sizeof(int32_t));
}

// Scalar form of one predict lane (the heads and tails of PredictRow).
template <bool k42>
inline void PredictLane(int32_t* d, const int32_t* a, const int32_t* b, const int32_t* c,
                        const int32_t* e, size_t i, int sign) {
  uint32_t p;
  if constexpr (k42) {
    const uint32_t s =
        9u * (uint32_t(a[i]) + uint32_t(b[i])) - (uint32_t(c[i]) + uint32_t(e[i])) + 8u;
    p = uint32_t(static_cast<int32_t>(s) >> 4);
  } else {
    p = uint32_t(static_cast<int32_t>(uint32_t(a[i]) + uint32_t(b[i]) + 1u) >> 1);
  }
  d[i] = static_cast<int32_t>(sign > 0 ? uint32_t(d[i]) - p : uint32_t(d[i]) + p);
}

// d -= P (sign > 0) or d += P over `lanes` values.
template <bool k42>
void PredictRow(int32_t* d, const int32_t* a, const int32_t* b, const int32_t* c, const int32_t* e,
                size_t lanes, int sign) {
  const hn::ScalableTag<int32_t> di;
  const size_t N = hn::Lanes(di);
  size_t i = 0;
  for (const size_t head = HeadToAlign(di, d, lanes); i < head; ++i)
    PredictLane<k42>(d, a, b, c, e, i, sign);
  for (; i + N <= lanes; i += N) {
    auto s = hn::Add(hn::LoadU(di, a + i), hn::LoadU(di, b + i));
    hn::Vec<decltype(di)> p;
    if constexpr (k42) {
      // 9 (a + b) - (c + e) + 8, then >> 4
      auto t = hn::Add(hn::ShiftLeft<3>(s), s);
      t = hn::Sub(t, hn::Add(hn::LoadU(di, c + i), hn::LoadU(di, e + i)));
      p = hn::ShiftRight<4>(hn::Add(t, hn::Set(di, 8)));
    } else {
      p = hn::ShiftRight<1>(hn::Add(s, hn::Set(di, 1)));
    }
    const auto v = hn::Load(di, d + i);
    hn::Store(sign > 0 ? hn::Sub(v, p) : hn::Add(v, p), di, d + i);
  }
  for (; i < lanes; ++i) PredictLane<k42>(d, a, b, c, e, i, sign);
}

inline void UpdateLane(int32_t* s, const int32_t* dl, const int32_t* dr, size_t i, int sign) {
  const uint32_t u = uint32_t(static_cast<int32_t>(uint32_t(dl[i]) + uint32_t(dr[i]) + 2u) >> 2);
  s[i] = static_cast<int32_t>(sign > 0 ? uint32_t(s[i]) + u : uint32_t(s[i]) - u);
}

void UpdateRow(int32_t* s, const int32_t* dl, const int32_t* dr, size_t lanes, int sign) {
  const hn::ScalableTag<int32_t> di;
  const size_t N = hn::Lanes(di);
  size_t i = 0;
  for (const size_t head = HeadToAlign(di, s, lanes); i < head; ++i) UpdateLane(s, dl, dr, i, sign);
  for (; i + N <= lanes; i += N) {
    const auto u = hn::ShiftRight<2>(
        hn::Add(hn::Add(hn::LoadU(di, dl + i), hn::LoadU(di, dr + i)), hn::Set(di, 2)));
    const auto v = hn::Load(di, s + i);
    hn::Store(sign > 0 ? hn::Add(v, u) : hn::Sub(v, u), di, s + i);
  }
  for (; i < lanes; ++i) UpdateLane(s, dl, dr, i, sign);
}

// A level as passes over rows: every predict, then every update (the
// inverse in reverse), block by block across the lanes so that a block's
// rows are still in cache for the second pass (lanes are independent, so
// the order gives the same bits). The rows each step reads are worked out
// once per level: the mirror index costs a division, too many to repeat per
// block. Measured on a 64-frame GOF of 10000 vertices, the time is set by
// loads more than by cache misses (the block size hardly matters); what does
// matter is alignment (see HeadToAlign and kernels::AlignedVector).
constexpr size_t kLiftBlock = 1024;

void Lift(const LiftArgs& a, bool forward) {
  if (a.n < 2) return;
  const LevelPlan plan(a.n, a.boundary != nullptr);
  const size_t stride = a.step * a.frame_pitch();
  auto row = [&](size_t index) -> const int32_t* {
    return index == plan.n ? a.boundary : a.base + index * stride;
  };
  const bool k42 = a.scheme == Scheme::k42;
  struct PredictRows {
    int32_t* d;
    const int32_t *a, *b, *c, *e;
  };
  struct UpdateRows {
    int32_t* s;
    const int32_t *dl, *dr;
  };
  std::vector<PredictRows> pr(plan.h);
  for (size_t k = 0; k < plan.h; ++k) {
    const ptrdiff_t sk = static_cast<ptrdiff_t>(k);
    pr[k] = {a.base + plan.Odd(k) * stride, row(plan.Even(sk)), row(plan.Even(sk + 1)),
             k42 ? row(plan.Even(sk - 1)) : nullptr, k42 ? row(plan.Even(sk + 2)) : nullptr};
  }
  std::vector<UpdateRows> ur;
  if (a.scheme != Scheme::k20) {
    for (size_t j = plan.FirstUpdated(a.fixed_first); j < plan.m; ++j) {
      const ptrdiff_t sj = static_cast<ptrdiff_t>(j);
      ur.push_back({a.base + 2 * j * stride, row(plan.Detail(sj - 1)), row(plan.Detail(sj))});
    }
  }
  for (size_t i0 = 0; i0 < a.lanes; i0 += kLiftBlock) {
    const size_t len = std::min(kLiftBlock, a.lanes - i0);
    auto predict = [&](int sign) {
      for (const PredictRows& r : pr) {
        if (k42) {
          PredictRow<true>(r.d + i0, r.a + i0, r.b + i0, r.c + i0, r.e + i0, len, sign);
        } else {
          PredictRow<false>(r.d + i0, r.a + i0, r.b + i0, nullptr, nullptr, len, sign);
        }
      }
    };
    auto update = [&](int sign) {
      for (const UpdateRows& r : ur) UpdateRow(r.s + i0, r.dl + i0, r.dr + i0, len, sign);
    };
    if (forward) {
      predict(+1);
      update(+1);
    } else {
      update(-1);
      predict(-1);
    }
  }
}

void LiftForwardImpl(const LiftArgs& a) { Lift(a, true); }
void LiftInverseImpl(const LiftArgs& a) { Lift(a, false); }

// ---------------------------------------------------------------- element-wise

void ApplyDisplacementImpl(int32_t* frame, const int32_t* lane_index, const int32_t* disp,
                           size_t lanes, int sign) {
  const hn::ScalableTag<int32_t> di;
  const size_t N = hn::Lanes(di);
  size_t i = 0;
  for (; i + N <= lanes; i += N) {
    const auto d = hn::GatherIndex(di, disp, hn::LoadU(di, lane_index + i));
    const auto v = hn::LoadU(di, frame + i);
    hn::StoreU(sign > 0 ? hn::Add(v, d) : hn::Sub(v, d), di, frame + i);
  }
  if (i < lanes) scalar::ApplyDisplacement(frame + i, lane_index + i, disp, lanes - i, sign);
}

// q = sign(c) floor((|c| + r) / step) in doubles: |c| + r < 2^32 is exact, the
// quotient is correctly rounded and cannot round up to the next integer, so
// the floor equals the scalar integer division.
void QuantizeImpl(const int32_t* c, int32_t* q, size_t n, int32_t step, int32_t rounding) {
  const hn::ScalableTag<double> dd;
  const hn::Rebind<int32_t, decltype(dd)> di;
  const size_t N = hn::Lanes(dd);
  const auto vstep = hn::Set(dd, double(step)), vr = hn::Set(dd, double(rounding));
  size_t i = 0;
  for (; i + N <= n; i += N) {
    const auto x = hn::PromoteTo(dd, hn::LoadU(di, c + i));
    const auto k = hn::Floor(hn::Div(hn::Add(hn::Abs(x), vr), vstep));
    const auto signed_k = hn::IfThenElse(hn::Lt(x, hn::Zero(dd)), hn::Neg(k), k);
    hn::StoreU(hn::DemoteTo(di, signed_k), di, q + i);
  }
  if (i < n) scalar::Quantize(c + i, q + i, n - i, step, rounding);
}

void DequantizeImpl(const int32_t* q, int32_t* c, size_t n, int32_t step) {
  const hn::ScalableTag<int32_t> di;
  const size_t N = hn::Lanes(di);
  const auto vs = hn::Set(di, step);
  size_t i = 0;
  for (; i + N <= n; i += N) hn::StoreU(hn::Mul(hn::LoadU(di, q + i), vs), di, c + i);
  if (i < n) scalar::Dequantize(q + i, c + i, n - i, step);
}

// Across vertices: N vertices per vector, their neighbours gathered, sums in
// doubles (exact: fewer than 2^21 int32 terms), the rounded mean floor((2s + n)
// / 2n) by a division that cannot round across an integer (as Quantize).
void MeanResidualsImpl(const int32_t* q, int32_t* r, const uint32_t* pn_offsets, const uint32_t* pn,
                       size_t V) {
  const hn::ScalableTag<double> dd;
  const hn::Rebind<int32_t, decltype(dd)> di;
  const size_t N = hn::Lanes(dd);
  const int32_t* offs = reinterpret_cast<const int32_t*>(pn_offsets);
  const int32_t* nbs = reinterpret_cast<const int32_t*>(pn);
  const bool any = pn_offsets[V] > 0;
  HWY_ALIGN int32_t res[3][hn::MaxLanes(di)];
  size_t v = 0;
  for (; any && v + N <= V; v += N) {
    const auto off = hn::LoadU(di, offs + v);
    const auto cnt = hn::Sub(hn::LoadU(di, offs + v + 1), off);
    int32_t counts[hn::MaxLanes(di)];
    hn::StoreU(cnt, di, counts);
    const int32_t max_count = *std::max_element(counts, counts + N);
    auto sx = hn::Zero(dd), sy = hn::Zero(dd), sz = hn::Zero(dd);
    const auto cnt_d = hn::PromoteTo(dd, cnt);
    for (int32_t k = 0; k < max_count; ++k) {
      const auto m = hn::Lt(hn::Set(di, k), cnt);
      const auto pos = hn::IfThenElseZero(m, hn::Add(off, hn::Set(di, k)));
      const auto u3 = hn::Mul(hn::GatherIndex(di, nbs, pos), hn::Set(di, 3));
      const auto md = hn::Lt(hn::Set(dd, double(k)), cnt_d);  // the same lanes, as a double mask
      sx = hn::Add(sx, hn::IfThenElseZero(md, hn::PromoteTo(dd, hn::GatherIndex(di, q, u3))));
      sy = hn::Add(sy, hn::IfThenElseZero(md, hn::PromoteTo(dd, hn::GatherIndex(di, q + 1, u3))));
      sz = hn::Add(sz, hn::IfThenElseZero(md, hn::PromoteTo(dd, hn::GatherIndex(di, q + 2, u3))));
    }
    const auto cd = hn::PromoteTo(dd, cnt);
    const auto has = hn::Gt(cd, hn::Zero(dd));
    const auto den = hn::Add(cd, cd);
    auto pred = [&](decltype(sx) s) {
      const auto p = hn::Floor(
          hn::Div(hn::Add(hn::Add(s, s), cd), hn::IfThenElse(has, den, hn::Set(dd, 1.0))));
      return hn::DemoteTo(di, hn::IfThenElseZero(has, p));
    };
    hn::StoreU(pred(sx), di, res[0]);
    hn::StoreU(pred(sy), di, res[1]);
    hn::StoreU(pred(sz), di, res[2]);
    for (size_t l = 0; l < N; ++l)
      for (int c = 0; c < 3; ++c) {
        const size_t i = 3 * (v + l) + c;
        r[i] = static_cast<int32_t>(uint32_t(q[i]) - uint32_t(res[c][l]));
      }
  }
  if (v < V) scalar::MeanResidualsRange(q, r, pn_offsets, pn, v, V);
}

// Across vertices as well: the 22 sums of N vertices at once, each lane
// adding its vertex's terms in the scalar order (itself, then its ring).
void AffineNormalsImpl(const double* p0, const double* p1, const uint32_t* ring_offsets,
                       const uint32_t* ring, size_t V, double* out) {
  const hn::ScalableTag<double> dd;
  const hn::Rebind<int32_t, decltype(dd)> di;
  const hn::Rebind<int64_t, decltype(dd)> dl;
  const size_t N = hn::Lanes(dd);
  const int32_t* offs = reinterpret_cast<const int32_t*>(ring_offsets);
  const int32_t* nbs = reinterpret_cast<const int32_t*>(ring);
  const bool any = ring_offsets[V] > 0;
  HWY_ALIGN double tmp[kAffineNormalsStride][hn::MaxLanes(dd)];
  size_t v = 0;
  for (; any && v + N <= V; v += N) {
    hn::Vec<decltype(dd)> acc[kAffineNormalsStride];
    for (auto& a : acc) a = hn::Zero(dd);
    const auto off = hn::LoadU(di, offs + v);
    const auto cnt = hn::Sub(hn::LoadU(di, offs + v + 1), off);
    int32_t counts[hn::MaxLanes(di)];
    hn::StoreU(cnt, di, counts);
    const int32_t max_count = *std::max_element(counts, counts + N);
    HWY_ALIGN int32_t self[hn::MaxLanes(di)];
    for (size_t l = 0; l < N; ++l) self[l] = static_cast<int32_t>(v + l);
    const auto cnt_d = hn::PromoteTo(dd, cnt);
    for (int32_t k = -1; k < max_count; ++k) {
      hn::Vec<decltype(di)> idx;
      if (k < 0) {
        idx = hn::LoadU(di, self);
      } else {
        const auto m = hn::Lt(hn::Set(di, k), cnt);
        idx = hn::GatherIndex(di, nbs, hn::IfThenElseZero(m, hn::Add(off, hn::Set(di, k))));
      }
      const auto i3 = hn::PromoteTo(dl, hn::Mul(idx, hn::Set(di, 3)));
      const auto md = hn::Lt(hn::Set(dd, double(k)), cnt_d);  // k = -1: every lane
      const hn::Vec<decltype(dd)> h[4] = {hn::GatherIndex(dd, p0, i3),
                                          hn::GatherIndex(dd, p0 + 1, i3),
                                          hn::GatherIndex(dd, p0 + 2, i3), hn::Set(dd, 1.0)};
      const hn::Vec<decltype(dd)> g[3] = {hn::GatherIndex(dd, p1, i3),
                                          hn::GatherIndex(dd, p1 + 1, i3),
                                          hn::GatherIndex(dd, p1 + 2, i3)};
      int kk = 0;
      for (int rr = 0; rr < 4; ++rr)
        for (int cc = rr; cc < 4; ++cc) {
          acc[kk] = hn::Add(acc[kk], hn::IfThenElseZero(md, hn::Mul(h[rr], h[cc])));
          ++kk;
        }
      for (int rr = 0; rr < 3; ++rr)
        for (int cc = 0; cc < 4; ++cc) {
          acc[kk] = hn::Add(acc[kk], hn::IfThenElseZero(md, hn::Mul(g[rr], h[cc])));
          ++kk;
        }
    }
    for (int kk = 0; kk < kAffineNormalsStride; ++kk) hn::Store(acc[kk], dd, tmp[kk]);
    for (size_t l = 0; l < N; ++l)
      for (int kk = 0; kk < kAffineNormalsStride; ++kk)
        out[kAffineNormalsStride * (v + l) + kk] = tmp[kk][l];
  }
  for (; v < V; ++v) {
    scalar::AffineNormalsOne(p0, p1, v, ring + ring_offsets[v],
                             ring_offsets[v + 1] - ring_offsets[v], out + kAffineNormalsStride * v);
  }
}

}  // namespace HWY_NAMESPACE
}  // namespace mcw::kernels::highway
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace mcw::kernels::highway {

HWY_EXPORT(LiftForwardImpl);
HWY_EXPORT(LiftInverseImpl);
HWY_EXPORT(ApplyDisplacementImpl);
HWY_EXPORT(QuantizeImpl);
HWY_EXPORT(DequantizeImpl);
HWY_EXPORT(MeanResidualsImpl);
HWY_EXPORT(AffineNormalsImpl);

void LiftForward(const LiftArgs& a) { HWY_DYNAMIC_DISPATCH(LiftForwardImpl)(a); }
void LiftInverse(const LiftArgs& a) { HWY_DYNAMIC_DISPATCH(LiftInverseImpl)(a); }
void ApplyDisplacement(int32_t* frame, const int32_t* lane_index, const int32_t* disp, size_t lanes,
                       int sign) {
  HWY_DYNAMIC_DISPATCH(ApplyDisplacementImpl)(frame, lane_index, disp, lanes, sign);
}
void Quantize(const int32_t* c, int32_t* q, size_t n, int32_t step, int32_t rounding) {
  HWY_DYNAMIC_DISPATCH(QuantizeImpl)(c, q, n, step, rounding);
}
void Dequantize(const int32_t* q, int32_t* c, size_t n, int32_t step) {
  HWY_DYNAMIC_DISPATCH(DequantizeImpl)(q, c, n, step);
}
void MeanResiduals(const int32_t* q, int32_t* r, const uint32_t* pn_offsets, const uint32_t* pn,
                   size_t V) {
  HWY_DYNAMIC_DISPATCH(MeanResidualsImpl)(q, r, pn_offsets, pn, V);
}
void AffineNormals(const double* p0, const double* p1, const uint32_t* ring_offsets,
                   const uint32_t* ring, size_t V, double* out) {
  HWY_DYNAMIC_DISPATCH(AffineNormalsImpl)(p0, p1, ring_offsets, ring, V, out);
}

const char* ChosenTargetName() {
  // The dispatcher takes the best target that is both compiled and supported.
  const std::vector<int64_t> targets = hwy::SupportedAndGeneratedTargets();
  return targets.empty() ? "none" : hwy::TargetName(targets.front());
}

}  // namespace mcw::kernels::highway
#endif  // HWY_ONCE
