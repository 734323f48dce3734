// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The measured rate-distortion curve of a subband (pipeline/rate/rd_curve.cc):
// what the allocation (allocate.h) chooses from. Internal to the encoder.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "base/first_error.h"
#include "pipeline/gof.h"
#include "pipeline/rate/allocate.h"

namespace mcw {

// What quantizing magnitudes a at `step` with rounding offset r does:
// k = floor((a + r) / step), error a - k * step. The quotient is taken in
// double, exact here: a + r < 2^31, so its rounding error stays below the
// 1 / step that separates it from the next integer.
//   dist   sum of squared errors;
//   proxy  an order-0 estimate of the bits of the k, in the coder's own
//          binarisation: the Elias-gamma class of each k (its bit length b,
//          0 for k = 0) at its empirical entropy, plus b - 1 bits below the
//          top bit and a sign per non-zero k. It ignores prediction and
//          contexts; MeasureRd scales it to the real coder (see there).
// Magnitudes are sampled up to 2^30 (lifted grid values stay far below it),
// so (a + r) / step < 2^31 and its quotient converts to int32: that keeps
// the error loop vectorizable on baseline x86-64.
constexpr uint32_t kMaxSampledMagnitude = 1u << 30;
struct QuantizationStats {
  double dist = 0;
  double proxy = 0;
};
QuantizationStats Quantization(const std::vector<double>& mags, int32_t r, int32_t step);

// The ladder entries whose rates are priced with the real coder (see
// rd_curve.cc); `*proxy` tells whether the others take the scaled proxy
// (true) or are interpolated between priced neighbours (false).
std::vector<bool> PricedSteps(const std::vector<int32_t>& ladder, double est, bool bits_budget,
                              bool* proxy);

// Measured rate-distortion curve of one subband of the lifted coefficients
// C (frames `pitch` apart, `lanes` each), around the high-rate step for the
// per-coordinate error rms_grid (grid units); `bits_budget`: a size target
// (rms_grid its calibrated level), whose ladder reaches finer steps. Rates come from coding up to
// three samples spread over the subband with fresh models, scaled to all its samples; distortions
// (and the rate proxy) from a spread sample of up to 64K of its coefficients (quantization depends
// on |c| alone).
//
// With `rdoq` the curve is RDOQ's (rdoq.h), as the closed loop will quantize:
// the picked samples are optimised at every step and priced with the real
// coder there (the proxy's ratio to the real rate does not carry over to
// RDOQ's output), and the sampled distortion is scaled by the ratio of their
// optimised to their plainly rounded error (RDOQ depends on the neighbours,
// not on |c| alone). A kernel failure is noted in *errors (the curve is
// then not usable).
SubbandRd MeasureRd(const CodecContext& ctx, const Subband& sb, const int32_t* C, size_t lanes,
                    size_t pitch, double rms_grid, bool bits_budget, bool rdoq, FirstError* errors);

}  // namespace mcw
