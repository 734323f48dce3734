// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Entropy coding of a GOF's quantized wavelet coefficients.
//
// Subbands are coded in layout order (low band first), each sample (a whole
// frame of coefficients) vertex by vertex in the topology's traversal order.
//
// With Predictor::kSpatial each sample picks one of three predictors (coded
// with the sample), all computed from quantized values the decoder already
// has, in the same sample:
//   0 none           pred = 0
//   1 mean           pred = rounded mean of the traversed 1-ring neighbours
//   2 parallelogram  pred = rounded mean of a + b - c over the vertex's
//                    parallelograms (falls back to mean where it has none)
// and the residual r = q - pred is coded with contexts from the residual
// magnitudes of the traversed neighbours (spatial activity) and from the same
// vertex in the previous sample of the subband (temporal activity).
// With Predictor::kNone (the paper's scheme) r = q and only the temporal
// context is used.
//
// Each sample starts with a flag "not all zero"; an all-zero sample is
// nothing more. Binarisation per vertex: one "all three zero" flag, then per coordinate a
// zero flag (implied for the last when the first two were zero), a sign and
// the magnitude - 1 in an adaptive Elias-gamma code.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "base/status.h"
#include "kernels/kernels.h"
#include "pipeline/entropy/range_coder.h"
#include "pipeline/mcw.h"
#include "pipeline/model/rounded_mean.h"
#include "pipeline/model/topology.h"
#include "pipeline/model/transform.h"

namespace mcw {

struct SubbandModels;

// RoundedMean (rounded_mean.h) of three sums over the same count, each a
// sum of `count` int32 values (as the predictors' are): the same values, without a branch on the
// sums' signs and sizes for the usual small counts: the predictors' rounded means are the hottest
// arithmetic of the decoder, and the sign of a sum is a coin flip.
//
// Why it is exact: for count <= kFastCounts, d = 2 count <= 128 and
// num = 2 sum + count, |num| <= count (2^32 + 1) for sums of count int32s,
// so x = num + d 2^32 lies in [0, 2^40), and floor(num / d) =
// floor(x / d) - 2^32. The reciprocal R = ceil(2^64 / d) gives
// floor(x R / 2^64) = floor(x / d) for every x < 2^64 / d (the product
// exceeds x / d by less than x / 2^64 < 1 / d), which holds for x < 2^57.
inline void RoundedMean3(const int64_t sum[3], uint32_t count, int32_t mean[3]) {
  if (count > uint32_t(kFastCounts)) [[unlikely]] {
    for (int c = 0; c < 3; ++c) mean[c] = RoundedMean(sum[c], count);
    return;
  }
  const uint64_t d = 2 * uint64_t(count), r = kReciprocals.r[d];
  const uint64_t bias = (d << 32) + count;
  for (int c = 0; c < 3; ++c) {
    const uint64_t x = 2 * uint64_t(sum[c]) + bias;
    const uint64_t quotient = uint64_t((static_cast<unsigned __int128>(x) * r) >> 64);
    mean[c] = static_cast<int32_t>(int64_t(quotient) - (int64_t(1) << 32));
  }
}

// True when the n values are all zero.
bool AllZero(const int32_t* q, size_t n);

// Codes the samples of subbands one after the other; holds the adaptive
// models of each subband. `q` is the GOF array of quantized values: n frames
// of 3V, kernels::FramePitch(3V) apart.
class CoefficientCoder {
 public:
  CoefficientCoder(const Topology& topo, Predictor predictor, const kernels::Kernels& k);
  ~CoefficientCoder();

  // Encodes the subbands into one section: the byte sizes of all streams but
  // the last (varints), then one range-coder stream per subband (a single
  // subband: its stream alone).
  std::vector<uint8_t> Encode(const std::vector<Subband>& subbands, const int32_t* q);
  // One subband's range-coder stream, from fresh models: it depends on that
  // subband's values alone, so an encoder trying several steps per subband
  // may keep the streams and join them (JoinStreams) into what Encode gives.
  std::vector<uint8_t> EncodeSubband(const Subband& s, const int32_t* q);
  // The section of Encode from its streams, one per subband in order.
  static std::vector<uint8_t> JoinStreams(const std::vector<const std::vector<uint8_t>*>& parts);
  // Decodes into q, overwriting the subbands' positions. With `steps` (one
  // per subband, each >= 1) q receives the dequantized values, q * step (the
  // dequantize kernel's), instead of the quantized ones. With `counts` (one
  // per subband) only samples 0 .. counts[i]-1 of subband i are decoded (its
  // stream read no further) and its later positions of q are not written.
  Status Decode(const std::vector<Subband>& subbands, const uint8_t* data, size_t size, int32_t* q,
                const int32_t* steps = nullptr, const uint32_t* counts = nullptr);

  // Cost in bits of coding the samples `positions` of one subband from fresh
  // models, as Encode would (used by the bit allocation).
  double EstimateBits(const std::vector<uint32_t>& positions, const int32_t* q);

  // OK, or the first failure of the kernels this coder's Encode,
  // EstimateBits and OptimiseSubband called (kUnavailable): their results
  // since are not to be used. The encoder checks it after each of them.
  const Status& status() const { return status_; }

  // Rate-distortion optimised quantization of one subband (encoder only):
  // q holds c (the coefficients, frames as q's) quantized at `step`, and is
  // rewritten, sample by sample in coding order, with the values minimising
  // squared error + lambda * bits, lambda = kappa * step^2, as this coder's
  // adaptive models price them. Each residual stays, moves one toward the
  // prediction or becomes zero; the format is untouched.
  void OptimiseSubband(const Subband& s, const int32_t* c, int32_t* q, int32_t step, double kappa);

 private:
  void PrepareEncoder();
  void PrepareDecoder(bool dequantize);
  // step 0: no dequantization. Samples 0 .. count-1 only.
  Status DecodeSubband(const Subband& s, const uint8_t* data, size_t size, int32_t* q, int32_t step,
                       size_t count);
  void OptimiseSample(entropy::CostCounter& cc, SubbandModels& m, const int32_t* c, int32_t* q,
                      const int32_t* prev_q, int32_t step, double kappa);
  template <class Coder>
  void CodeSample(Coder& rc, SubbandModels& m, const int32_t* q, const int32_t* prev_q);
  // Picks the sample's predictor; returns its residuals (q itself for mode 0).
  const int32_t* ChooseMode(const int32_t* q, int* mode);
  void Predict3(const int32_t* q, uint32_t v, int mode, int32_t pred[3]) const;
  int SpatialContext(const uint64_t* activity, uint32_t v) const;
  void TemporalContexts(const int32_t* prev_q, uint8_t* tctx) const;
  template <int kMode, bool kSpatial>
  void DecodeSample(entropy::RangeDecoder& rd, SubbandModels& m, const int32_t* prev_q, int32_t* q);

  const Topology& topo_;
  Predictor predictor_;
  const kernels::Kernels& k_;
  Status status_;
  size_t pitch_;                          // between frames of q
  kernels::AlignedVector<int32_t> r_[3];  // residuals per mode 1 and 2 (encoder)
  kernels::AlignedVector<uint64_t>
      activity_;  // per vertex |r_x| + |r_y| + |r_z| of the current sample
  kernels::AlignedVector<uint8_t>
      sctx_;  // per vertex spatial context of the current sample (encoder)
  kernels::AlignedVector<uint8_t> tctx_;  // per vertex temporal context of the current sample
  kernels::AlignedVector<int32_t>
      sample_[2];  // the current and the previous sample (decoder, dequantizing)
};

}  // namespace mcw
