// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
#include "pipeline/entropy/coefficients.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <type_traits>

#include <tbb/parallel_for.h>

#include "pipeline/format/bytes.h"
#include "pipeline/model/rounded_mean.h"

namespace mcw {

using entropy::BitModel;
using entropy::CostCounter;
using entropy::RangeDecoder;
using entropy::RangeEncoder;
using entropy::UIntModel;

namespace {

constexpr int kSpatialCtx = 7;   // 6 activity buckets + "no traversed neighbour"
constexpr int kTemporalCtx = 4;  // 3 activity buckets + "first sample of the subband"
constexpr int kMagCtx = 4;

inline uint32_t Abs(int32_t v) { return v < 0 ? 0u - uint32_t(v) : uint32_t(v); }

// Activity bucket of t = floor(2 sum / count) (sum of |r| over the
// neighbours, 3 coordinates each): 0 for t = 0, then t <= 2, 4, 8, 16, more.
// Compared without dividing: t <= T exactly when 2 sum < (T + 1) count.
inline int SpatialBucket(uint64_t sum, uint64_t count) {
  const uint64_t twice = 2 * sum;
  if (twice < count) return 0;
  if (twice < 3 * count) return 1;
  if (twice < 5 * count) return 2;
  if (twice < 9 * count) return 3;
  if (twice < 17 * count) return 4;
  return 5;
}
// SpatialBucket by the quotient itself, without a branch on the (coin-flip)
// outcome, for the usual counts up to 2 kFastCounts: t is floor(2 x / count)
// by the reciprocal (exact, see rounded_mean.h: 2 x <= 2^33 < 2^64 / count),
// with x = min(sum, 2^32), which changes no bucket (either sum puts t far
// past 16).
constexpr uint8_t kBucketOfQuotient[18] = {0, 1, 1, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5};
inline int SpatialBucketFast(uint64_t sum, uint32_t count) {
  if (count > uint32_t(2 * kFastCounts)) [[unlikely]]
    return SpatialBucket(sum, count);
  const uint64_t x = std::min<uint64_t>(sum, uint64_t(1) << 32);
  const uint64_t by_reciprocal =
      uint64_t((static_cast<unsigned __int128>(2 * x) * kReciprocals.r[count]) >> 64);
  const uint64_t t = count == 1 ? 2 * x : by_reciprocal;  // no reciprocal of 1 in 64 bits
  return kBucketOfQuotient[std::min<uint64_t>(t, 17)];
}
inline int TemporalBucket(uint32_t sum) { return int(sum != 0) + int(sum > 2); }  // no branch

}  // namespace

bool AllZero(const int32_t* q, size_t n) {
  // OR-reduction without early exit: vectorizes, and zero samples are read whole anyway.
  uint32_t acc = 0;
  for (size_t i = 0; i < n; ++i) acc |= uint32_t(q[i]);
  return acc == 0;
}

struct SubbandModels {
  BitModel sample;  // "the sample has a non-zero value"
  BitModel mode[3];
  BitModel vzero[kSpatialCtx][kTemporalCtx];
  BitModel zero[3][kSpatialCtx][kTemporalCtx];
  BitModel sign[3][3];
  UIntModel mag[3][kMagCtx];
};

namespace {

// The syntax of a sample and of a vertex, one definition for both
// directions (range_coder.h: Coder encodes what it is given, or decodes and
// ignores it).

// The sample's predictor (kSpatial only): mode != 0, then mode == 2.
template <class Coder>
int CodeMode(Coder& rc, SubbandModels& m, int mode) {
  if (!rc.Code(m.mode[0], mode != 0)) return 0;
  return rc.Code(m.mode[1], mode == 2) ? 2 : 1;
}

// One vertex's residuals rv (encoding: coded from rv; decoding: written to
// rv, which must hold zeros) with its contexts and prediction: "not all
// zero", then per coordinate a zero flag (implied for the last when the
// first two were zero), the sign (context: the sign of the prediction) and
// the magnitude - 1. pred gives coordinate c's prediction as pred[c] (an
// array: the decoder has them all) or pred(c) (a function: the encoder
// derives the few it needs from the residuals, asked for only where a
// residual is non-zero). Returns whether any residual is non-zero.
template <class Prediction>
inline int32_t PredictionOf(const Prediction& pred, int c) {
  if constexpr (std::is_pointer_v<Prediction>)
    return pred[c];
  else
    return pred(c);
}
template <class Coder, class Prediction>
inline bool CodeResiduals(Coder& rc, SubbandModels& m, int sctx, int tctx, Prediction pred,
                          int32_t rv[3]) {
  if (!rc.Code(m.vzero[sctx][tctx], rv[0] != 0 || rv[1] != 0 || rv[2] != 0)) return false;
  const int mctx = std::min(sctx, kMagCtx - 1);
  for (int c = 0; c < 3; ++c) {
    const bool last_forced = c == 2 && rv[0] == 0 && rv[1] == 0;
    if (!last_forced && !rc.Code(m.zero[c][sctx][tctx], rv[c] != 0)) continue;
    const int32_t p = PredictionOf(pred, c);
    const int sc = p == 0 ? 0 : (p > 0 ? 1 : 2);
    const bool neg = rc.Code(m.sign[c][sc], rv[c] < 0);
    const uint32_t mag = m.mag[c][mctx].Code(rc, Abs(rv[c]) - 1) + 1u;
    rv[c] = static_cast<int32_t>(neg ? 0u - mag : mag);
  }
  return true;
}

// The parallelogram prediction of v (the rounded mean of a + b - c over its
// parallelograms) into pred, when v has any; false (pred untouched) when not.
inline bool Parallelogram3(const Topology& topo, const int32_t* q, uint32_t v, int32_t pred[3]) {
  const uint32_t b = topo.para_offsets[v], e = topo.para_offsets[v + 1];
  if (e == b) return false;
  int64_t sum[3] = {0, 0, 0};
  for (uint32_t i = b; i < e; ++i) {
    const uint32_t* t = &topo.para[3 * size_t(i)];
    const int32_t *qa = q + 3 * size_t(t[0]), *qb = q + 3 * size_t(t[1]),
                  *qc = q + 3 * size_t(t[2]);
    for (int c = 0; c < 3; ++c) sum[c] += int64_t(qa[c]) + qb[c] - qc[c];
  }
  RoundedMean3(sum, e - b, pred);
  return true;
}

}  // namespace

CoefficientCoder::CoefficientCoder(const Topology& topo, Predictor predictor,
                                   const kernels::Kernels& k)
    : topo_(topo), predictor_(predictor), k_(k), pitch_(kernels::FramePitch(size_t(topo.V) * 3)) {}

// The buffers are sized by the side that uses them, and left uninitialized
// (each is written whole before it is read): a decoder, made per subband,
// then allocates 8 bytes per vertex instead of zeroing 44.
void CoefficientCoder::PrepareEncoder() {
  const size_t V = topo_.V;
  r_[1].resize(V * 3);
  r_[2].resize(V * 3);
  activity_.resize(V);
  sctx_.resize(V);
  tctx_.resize(V);
}

void CoefficientCoder::PrepareDecoder(bool dequantize) {
  activity_.resize(topo_.V);
  tctx_.resize(topo_.V);
  if (dequantize)
    for (auto& sample : sample_) sample.resize(size_t(topo_.V) * 3);
}

CoefficientCoder::~CoefficientCoder() = default;

// The three coordinates' predictions of vertex v in one pass over its
// neighbours (the same values as three single-coordinate predictions).
void CoefficientCoder::Predict3(const int32_t* q, uint32_t v, int mode, int32_t pred[3]) const {
  pred[0] = pred[1] = pred[2] = 0;
  if (mode == 0) return;
  if (mode == 2 && Parallelogram3(topo_, q, v, pred)) return;
  const uint32_t b = topo_.prior_offsets[v], e = topo_.prior_offsets[v + 1];
  if (e == b) return;
  int64_t sum[3] = {0, 0, 0};
  for (uint32_t i = b; i < e; ++i) {
    const int32_t* qn = q + 3 * size_t(topo_.prior[i]);
    for (int c = 0; c < 3; ++c) sum[c] += qn[c];
  }
  RoundedMean3(sum, e - b, pred);
}

// Spatial context of vertex v: the activity of its traversed neighbours'
// residuals (the decoder has exactly these), or "no such neighbour". The
// per-vertex sums |r_x| + |r_y| + |r_z| are kept in `activity` (one load per
// neighbour instead of three and their absolute values).
int CoefficientCoder::SpatialContext(const uint64_t* activity, uint32_t v) const {
  const uint32_t b = topo_.prior_offsets[v], e = topo_.prior_offsets[v + 1];
  if (e == b) return kSpatialCtx - 1;
  uint64_t sum = 0;
  for (uint32_t i = b; i < e; ++i) sum += activity[topo_.prior[i]];
  return SpatialBucket(sum, e - b);
}

// Temporal contexts of every vertex, into tctx: its magnitude in the
// previous sample of the subband, or "first sample" (prev_q null). One pass
// of its own, before the sample's coding loop: without a dependence between
// vertices it vectorizes, where the same arithmetic per vertex inside the
// coding loop cost a dozen instructions and a branch each.
void CoefficientCoder::TemporalContexts(const int32_t* __restrict prev_q,
                                        uint8_t* __restrict tctx) const {
  const size_t V = topo_.V;
  if (!prev_q) {
    std::memset(tctx, kTemporalCtx - 1, V);
    return;
  }
  for (size_t v = 0; v < V;
       ++v) {  // size_t: a 32-bit index that may wrap keeps gcc from vectorizing
    const int32_t* pq = prev_q + 3 * v;
    tctx[v] = static_cast<uint8_t>(TemporalBucket(Abs(pq[0]) + Abs(pq[1]) + Abs(pq[2])));
  }
}

// The predictor whose residuals look cheapest, judged on every 4th vertex of
// the traversal by 2 * bitlength(|r|) + 1 per non-zero residual (close to its
// Elias-gamma code length); its residuals go to r_[mode] (mode 0: the values
// themselves, not copied). The mean residuals are computed in full first
// (the vectorized kernel; the mean wins nearly always): they price mode 1,
// and mode 2 at the vertices without a parallelogram, where it falls back to
// the mean. Only the parallelogram predictions are computed one by one.
const int32_t* CoefficientCoder::ChooseMode(const int32_t* q, int* mode_out) {
  int best = 0;
  if (predictor_ == Predictor::kSpatial) {
    auto bits = [](int32_t r) -> uint64_t {
      const uint32_t a = Abs(r);
      return a ? 2 * uint64_t(32 - __builtin_clz(a)) + 1 : 0;
    };
    int32_t* r1 = r_[1].data();
    Status s = k_.mean_residuals(q, r1, topo_.prior_offsets.data(), topo_.prior.data(), topo_.V);
    if (!s.ok() && status_.ok()) status_ = std::move(s);
    uint64_t cost[3] = {0, 0, 0};
    for (size_t i = 0; i < topo_.order.size(); i += 4) {
      const uint32_t v = topo_.order[i];
      const int32_t* qv = q + 3 * size_t(v);
      const int32_t* rv = r1 + 3 * size_t(v);
      const bool has_para = topo_.para_offsets[v + 1] > topo_.para_offsets[v];
      int32_t para[3];
      if (has_para) Predict3(q, v, 2, para);
      for (int c = 0; c < 3; ++c) {
        cost[0] += bits(qv[c]);
        cost[1] += bits(rv[c]);
        cost[2] += has_para ? bits(static_cast<int32_t>(uint32_t(qv[c]) - uint32_t(para[c])))
                            : bits(rv[c]);
      }
    }
    for (int mode = 1; mode < 3; ++mode)
      if (cost[mode] < cost[best]) best = mode;
  }
  *mode_out = best;
  if (best == 0) return q;
  if (best == 2) {
    // The parallelogram where there is one, else the mean residual just computed.
    int32_t* r2 = r_[2].data();
    const int32_t* r1 = r_[1].data();
    for (uint32_t v = 0; v < topo_.V; ++v) {
      if (topo_.para_offsets[v + 1] > topo_.para_offsets[v]) {
        int32_t pred[3];
        Predict3(q, v, 2, pred);
        for (int c = 0; c < 3; ++c)
          r2[3 * size_t(v) + c] =
              static_cast<int32_t>(uint32_t(q[3 * size_t(v) + c]) - uint32_t(pred[c]));
      } else {
        for (int c = 0; c < 3; ++c) r2[3 * size_t(v) + c] = r1[3 * size_t(v) + c];
      }
    }
  }
  return r_[best].data();
}

template <class Coder>
void CoefficientCoder::CodeSample(Coder& rc, SubbandModels& m, const int32_t* q,
                                  const int32_t* prev_q) {
  // A sample that quantized to zero everywhere (common in the detail bands)
  // is one flag; the decoder skips it as fast.
  const bool nonzero = !AllZero(q, size_t(topo_.V) * 3);
  rc.Encode(m.sample, nonzero);
  if (!nonzero) return;
  int mode = 0;
  const int32_t* r = ChooseMode(q, &mode);
  const bool spatial = predictor_ == Predictor::kSpatial;
  if (spatial) CodeMode(rc, m, mode);
  // Every vertex's spatial context first (the encoder has all residuals):
  // the coding loop below then calls nothing, and the coder's state stays
  // in registers.
  uint64_t* act = activity_.data();
  uint8_t* sctx_of = sctx_.data();
  if (spatial) {
    for (uint32_t v = 0; v < topo_.V; ++v) {
      const int32_t* rv = r + 3 * size_t(v);
      act[v] = uint64_t(Abs(rv[0])) + Abs(rv[1]) + Abs(rv[2]);
    }
    for (uint32_t v = 0; v < topo_.V; ++v)
      sctx_of[v] = static_cast<uint8_t>(SpatialContext(act, v));
  } else {
    std::fill(sctx_.begin(), sctx_.end(), uint8_t(0));
  }
  uint8_t* tctx_of = tctx_.data();
  TemporalContexts(prev_q, tctx_of);
  for (uint32_t v : topo_.order) {
    const int sctx = sctx_of[v];
    const int tctx = tctx_of[v];
    int32_t rv[3];
    std::memcpy(rv, r + 3 * size_t(v), sizeof rv);
    const int32_t* qv = q + 3 * size_t(v);
    // The prediction is what the residual was taken from (its value comes
    // before rv[c] is rewritten, with the same value).
    auto pred = [&](int c) { return static_cast<int32_t>(uint32_t(qv[c]) - uint32_t(rv[c])); };
    CodeResiduals(rc, m, sctx, tctx, pred, rv);
  }
}

std::vector<uint8_t> CoefficientCoder::EncodeSubband(const Subband& s, const int32_t* q) {
  PrepareEncoder();
  RangeEncoder rc;
  auto m = std::make_unique<SubbandModels>();
  const int32_t* prev = nullptr;
  for (uint32_t p : s.positions) {
    const int32_t* qs = q + size_t(p) * pitch_;
    CodeSample(rc, *m, qs, prev);
    prev = qs;
  }
  return rc.Finish();
}

std::vector<uint8_t> CoefficientCoder::Encode(const std::vector<Subband>& subbands,
                                              const int32_t* q) {
  if (subbands.size() == 1) return EncodeSubband(subbands[0], q);
  // Subbands share nothing (fresh models, contexts within the subband), so
  // each is its own stream, coded (and decoded) in parallel.
  std::vector<std::vector<uint8_t>> parts(subbands.size());
  tbb::parallel_for(size_t(0), subbands.size(), [&](size_t i) {
    CoefficientCoder coder(topo_, predictor_, k_);
    parts[i] = coder.EncodeSubband(subbands[i], q);
  });
  std::vector<const std::vector<uint8_t>*> streams;
  for (const auto& part : parts) streams.push_back(&part);
  return JoinStreams(streams);
}

std::vector<uint8_t> CoefficientCoder::JoinStreams(
    const std::vector<const std::vector<uint8_t>*>& parts) {
  ByteWriter w;
  for (size_t i = 0; i + 1 < parts.size(); ++i) w.Var(parts[i]->size());
  for (const auto* part : parts) w.Bytes(part->data(), part->size());
  return std::move(w.data());
}

double CoefficientCoder::EstimateBits(const std::vector<uint32_t>& positions, const int32_t* q) {
  PrepareEncoder();
  CostCounter cc;
  auto m = std::make_unique<SubbandModels>();
  const int32_t* prev = nullptr;
  for (uint32_t p : positions) {
    const int32_t* qs = q + size_t(p) * pitch_;
    CodeSample(cc, *m, qs, prev);
    prev = qs;
  }
  return cc.bits();
}

// One non-zero sample with predictor kMode (kSpatial: the spatial contexts
// and predictors; without it kMode is 0 and every spatial context 0), in
// traversal order. The mean predictor and the spatial context read the same
// traversed neighbours: both come from one pass over them.
template <int kMode, bool kSpatial>
void CoefficientCoder::DecodeSample(RangeDecoder& rd_out, SubbandModels& m, const int32_t* prev_q,
                                    int32_t* q) {
  // A local copy of the decoder, written back at the end: the stores to q
  // (int32_t) and act (uint64_t) may alias the members of a decoder behind a
  // reference (uint32_t, size_t), and would make the compiler reload and
  // store its state around each of them.
  RangeDecoder rd = rd_out;
  const uint32_t* prior_offsets = topo_.prior_offsets.data();
  const uint32_t* prior = topo_.prior.data();
  uint64_t* act = activity_.data();
  uint8_t* tctx_of = tctx_.data();
  TemporalContexts(prev_q, tctx_of);
  for (uint32_t v : topo_.order) {
    // Step 1: the spatial context and the prediction, from the traversed
    // neighbours (all decoded already).
    int sctx = 0;
    int32_t pred[3] = {0, 0, 0};
    if constexpr (kSpatial) {
      const uint32_t b = prior_offsets[v], e = prior_offsets[v + 1];
      if (e == b) {
        sctx = kSpatialCtx - 1;
      } else {
        uint64_t activity = 0;
        int64_t sum[3] = {0, 0, 0};
        for (uint32_t i = b; i < e; ++i) {
          const uint32_t u = prior[i];
          activity += act[u];
          if constexpr (kMode == 1) {
            const int32_t* qu = q + 3 * size_t(u);
            sum[0] += qu[0];
            sum[1] += qu[1];
            sum[2] += qu[2];
          }
        }
        sctx = SpatialBucketFast(activity, e - b);
        if constexpr (kMode == 1) RoundedMean3(sum, e - b, pred);
      }
      // The parallelogram inline (most vertices have one), else the mean.
      if constexpr (kMode == 2) {
        if (!Parallelogram3(topo_, q, v, pred)) Predict3(q, v, 1, pred);
      }
    }
    const int tctx = tctx_of[v];
    int32_t* qv = q + 3 * size_t(v);
    // Step 2: the residuals; all zero (the usual case) is one flag.
    int32_t rv[3] = {0, 0, 0};
    if (!CodeResiduals(rd, m, sctx, tctx, static_cast<const int32_t*>(pred), rv)) {
      if constexpr (kSpatial) act[v] = 0;
      qv[0] = pred[0];
      qv[1] = pred[1];
      qv[2] = pred[2];
      continue;
    }
    if constexpr (kSpatial) act[v] = uint64_t(Abs(rv[0])) + Abs(rv[1]) + Abs(rv[2]);
    for (int c = 0; c < 3; ++c) qv[c] = static_cast<int32_t>(uint32_t(rv[c]) + uint32_t(pred[c]));
  }
  rd_out = rd;
}

Status CoefficientCoder::DecodeSubband(const Subband& s, const uint8_t* data, size_t size,
                                       int32_t* q, int32_t step, size_t count) {
  PrepareDecoder(step != 0);
  RangeDecoder rd(data, size);
  const bool spatial = predictor_ == Predictor::kSpatial;
  const size_t lanes = size_t(topo_.V) * 3;
  // With a step, samples are decoded into two buffers in turn (the current
  // one and the previous one, which the temporal contexts read) and
  // dequantized into q from there: the quantized GOF never exists whole.
  // The OpenCL backend's dequantize would cost a device round trip per
  // sample; the host's scalar one gives the same values (every backend is
  // bit-identical to it) on data the caches still hold.
  const auto dequantize =
      k_.backend == kernels::Backend::kOpenCL ? kernels::ScalarKernels().dequantize : k_.dequantize;
  auto m = std::make_unique<SubbandModels>();
  const int32_t* prev = nullptr;
  for (size_t i = 0; i < std::min(count, s.positions.size()); ++i) {
    int32_t* out = q + size_t(s.positions[i]) * pitch_;
    int32_t* qs = step != 0 ? sample_[i % 2].data() : out;
    if (!rd.Decode(m->sample)) {
      // Zero dequantizes to zero: the output is the quantized sample too,
      // and the next sample's temporal contexts read it there.
      std::memset(out, 0, lanes * sizeof(int32_t));
      prev = out;
      continue;
    }
    const int mode = spatial ? CodeMode(rd, *m, 0) : 0;
    if (!spatial)
      DecodeSample<0, false>(rd, *m, prev, qs);
    else if (mode == 1)
      DecodeSample<1, true>(rd, *m, prev, qs);
    else if (mode == 2)
      DecodeSample<2, true>(rd, *m, prev, qs);
    else
      DecodeSample<0, true>(rd, *m, prev, qs);
    if (step != 0) MCW_RETURN_IF_ERROR(dequantize(qs, out, lanes, step));
    prev = qs;
  }
  if (rd.overrun() > 4) return CorruptError("coefficient stream ends early");
  return Status::Ok();
}

Status CoefficientCoder::Decode(const std::vector<Subband>& subbands, const uint8_t* data,
                                size_t size, int32_t* q, const int32_t* steps,
                                const uint32_t* counts) {
  if (subbands.empty()) {  // a one-frame GOF: nothing but its key frame
    return size == 0 ? Status::Ok() : CorruptError("coefficient bytes in a GOF without subbands");
  }
  auto count = [&](size_t i) { return counts ? size_t(counts[i]) : subbands[i].positions.size(); };
  if (subbands.size() == 1)
    return DecodeSubband(subbands[0], data, size, q, steps ? steps[0] : 0, count(0));
  // Stream sizes (all but the last, which takes the rest), each checked
  // against what is left before it is used.
  ByteReader r(data, size);
  std::vector<std::pair<const uint8_t*, size_t>> streams(subbands.size());
  std::vector<uint64_t> sizes(subbands.size() - 1);
  for (uint64_t& n : sizes) n = r.Var();
  if (!r.ok()) return CorruptError("coefficient stream sizes run past the section");
  const uint8_t* p = data + r.offset_from(data);
  size_t left = r.remaining();
  for (size_t i = 0; i < subbands.size(); ++i) {
    const uint64_t n = i + 1 < subbands.size() ? sizes[i] : left;
    if (n > left)
      return CorruptError("coefficient stream of subband " + std::to_string(i) +
                          " runs past the section");
    streams[i] = {p, size_t(n)};
    p += n;
    left -= size_t(n);
  }
  std::vector<Status> status(subbands.size());
  tbb::parallel_for(size_t(0), subbands.size(), [&](size_t i) {
    if (count(i) == 0) return;
    CoefficientCoder coder(topo_, predictor_, k_);
    status[i] = coder.DecodeSubband(subbands[i], streams[i].first, streams[i].second, q,
                                    steps ? steps[i] : 0, count(i));
  });
  for (const Status& st : status) MCW_RETURN_IF_ERROR(st);
  return Status::Ok();
}

// Rate-distortion optimised quantization (encoder only; see coefficients.h).
//
// The samples are visited as CodeSample codes them, with the models a
// CostCounter adapts as it prices the chosen values: the residual of each
// coordinate is the plain quantizer's, one nearer the prediction, or zero,
// and a vertex may also take all three residuals zero; the choice minimises
// (x / step - q)^2 + kappa * bits, kappa = lambda / step^2. Predictions and
// contexts come from the values already chosen, as the decoder will have
// them.
void CoefficientCoder::OptimiseSubband(const Subband& s, const int32_t* c, int32_t* q, int32_t step,
                                       double kappa) {
  PrepareEncoder();
  auto m = std::make_unique<SubbandModels>();
  CostCounter cc;
  const int32_t* prev = nullptr;
  for (uint32_t p : s.positions) {
    int32_t* qs = q + size_t(p) * pitch_;
    OptimiseSample(cc, *m, c + size_t(p) * pitch_, qs, prev, step, kappa);
    prev = qs;
  }
}

namespace {

// The candidate residuals of one coordinate: the plain quantizer's r, one
// nearer zero, and zero (fewer where they coincide).
inline int Candidates(int32_t r, int32_t out[3]) {
  out[0] = r;
  if (r == 0) return 1;
  const int32_t nearer = r > 0 ? r - 1 : r + 1;
  if (nearer == 0) {
    out[1] = 0;
    return 2;
  }
  out[1] = nearer;
  out[2] = 0;
  return 3;
}

}  // namespace

void CoefficientCoder::OptimiseSample(CostCounter& cc, SubbandModels& m, const int32_t* c,
                                      int32_t* q, const int32_t* prev_q, int32_t step,
                                      double kappa) {
  // Step 1: the sample flag and the predictor, chosen on the plain values.
  const size_t lanes = size_t(topo_.V) * 3;
  const bool nonzero = !AllZero(q, lanes);
  cc.Code(m.sample, nonzero);
  if (!nonzero) return;
  int mode = 0;
  ChooseMode(q, &mode);
  const bool spatial = predictor_ == Predictor::kSpatial;
  if (spatial) CodeMode(cc, m, mode);
  // Step 2: the contexts the decoder will derive.
  uint64_t* act = activity_.data();
  uint8_t* tctx_of = tctx_.data();
  TemporalContexts(prev_q, tctx_of);
  const double inv_step = 1.0 / double(step);
  const double k = kappa / 256.0;  // costs are in 1/256 bit
  // Step 3: every vertex in coding order, its residuals chosen and priced.
  for (uint32_t v : topo_.order) {
    const int sctx = spatial ? SpatialContext(act, v) : 0;
    int32_t pred[3] = {0, 0, 0};
    if (spatial) Predict3(q, v, mode, pred);
    const int tctx = tctx_of[v];
    const int mctx = std::min(sctx, kMagCtx - 1);
    int32_t* qv = q + 3 * size_t(v);
    // Plain residuals all zero (the usual case): nothing nearer to try, and
    // moving a residual away from its prediction is not a choice.
    if (qv[0] == pred[0] && qv[1] == pred[1] && qv[2] == pred[2]) {
      act[v] = 0;
      cc.Code(m.vzero[sctx][tctx], 0);
      continue;
    }
    double x[3];
    for (int i = 0; i < 3; ++i) x[i] = double(c[3 * size_t(v) + i]) * inv_step;
    // All three residuals zero: one flag.
    double j_zero = k * m.vzero[sctx][tctx].Cost(0);
    for (int i = 0; i < 3; ++i) j_zero += (x[i] - pred[i]) * (x[i] - pred[i]);
    // Otherwise each coordinate's best candidate in turn (the last one's
    // zero flag is implied when the first two are zero, and then it cannot
    // be zero).
    double j_some = k * m.vzero[sctx][tctx].Cost(1);
    int32_t rv[3];
    for (int i = 0; i < 3; ++i) {
      const int32_t r0 = static_cast<int32_t>(uint32_t(qv[i]) - uint32_t(pred[i]));
      const bool last_forced = i == 2 && rv[0] == 0 && rv[1] == 0;
      const int sc = pred[i] == 0 ? 0 : (pred[i] > 0 ? 1 : 2);
      int32_t cand[3];
      int n = Candidates(r0, cand);
      if (last_forced && r0 == 0) cand[0] = x[i] >= pred[i] ? 1 : -1, n = 1;  // must be non-zero
      double best = INFINITY;
      int32_t best_r = r0;
      for (int j = 0; j < n; ++j) {
        const int32_t r = cand[j];
        if (last_forced && r == 0) continue;
        uint32_t bits = last_forced ? 0u : m.zero[i][sctx][tctx].Cost(r != 0);
        if (r != 0) bits += m.sign[i][sc].Cost(r < 0) + m.mag[i][mctx].Cost(Abs(r) - 1);
        const double e = x[i] - double(int64_t(pred[i]) + r);
        const double jc = e * e + k * bits;
        if (jc < best) {
          best = jc;
          best_r = r;
        }
      }
      rv[i] = best_r;
      j_some += best;
    }
    if (j_zero <= j_some) rv[0] = rv[1] = rv[2] = 0;
    // Step 4: the chosen values, and the models adapted to them.
    for (int i = 0; i < 3; ++i) qv[i] = static_cast<int32_t>(uint32_t(pred[i]) + uint32_t(rv[i]));
    act[v] = uint64_t(Abs(rv[0])) + Abs(rv[1]) + Abs(rv[2]);
    CodeResiduals(cc, m, sctx, tctx, static_cast<const int32_t*>(pred), rv);
  }
}

}  // namespace mcw
