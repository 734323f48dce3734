// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Scalar reference of the element-wise kernels: compensation, quantization,
// spatial-prediction residuals.
#include <cstdlib>

#include "kernels/scalar/scalar.h"

namespace mcw::kernels::scalar {

void ApplyDisplacement(int32_t* frame, const int32_t* lane_index, const int32_t* disp, size_t lanes,
                       int sign) {
  for (size_t i = 0; i < lanes; ++i) {
    const uint32_t x = uint32_t(frame[i]), d = uint32_t(disp[lane_index[i]]);
    frame[i] = static_cast<int32_t>(sign > 0 ? x + d : x - d);
  }
}

// |c| is taken as uint32 so that INT32_MIN does not overflow; the quotient
// then fits int32 because step >= 1 and |c| + rounding < 2^32.
void Quantize(const int32_t* c, int32_t* q, size_t n, int32_t step, int32_t rounding) {
  const uint64_t s = uint64_t(step), r = uint64_t(rounding);
  for (size_t i = 0; i < n; ++i) {
    const uint32_t mag = c[i] < 0 ? 0u - uint32_t(c[i]) : uint32_t(c[i]);
    const uint32_t k = static_cast<uint32_t>((uint64_t(mag) + r) / s);
    q[i] = static_cast<int32_t>(c[i] < 0 ? 0u - k : k);
  }
}

void Dequantize(const int32_t* q, int32_t* c, size_t n, int32_t step) {
  for (size_t i = 0; i < n; ++i) c[i] = static_cast<int32_t>(uint32_t(q[i]) * uint32_t(step));
}

// floor((2 * sum + count) / (2 * count)) is the mean rounded half up; the sum
// is taken in int64 so any int32 inputs are safe.
void MeanResiduals(const int32_t* q, int32_t* r, const uint32_t* pn_offsets, const uint32_t* pn,
                   size_t V) {
  MeanResidualsRange(q, r, pn_offsets, pn, 0, V);
}

void MeanResidualsRange(const int32_t* q, int32_t* r, const uint32_t* pn_offsets,
                        const uint32_t* pn, size_t begin, size_t end) {
  for (size_t v = begin; v < end; ++v) {
    const uint32_t b = pn_offsets[v], e = pn_offsets[v + 1];
    const int64_t count = int64_t(e) - int64_t(b);
    for (int c = 0; c < 3; ++c) {
      int64_t pred = 0;
      if (count > 0) {
        int64_t sum = 0;
        for (uint32_t k = b; k < e; ++k) sum += q[3 * size_t(pn[k]) + c];
        const int64_t num = 2 * sum + count, den = 2 * count;
        pred = num >= 0 ? num / den : -((-num + den - 1) / den);  // floor division
      }
      r[3 * v + c] =
          static_cast<int32_t>(uint32_t(q[3 * v + c]) - uint32_t(static_cast<int32_t>(pred)));
    }
  }
}

}  // namespace mcw::kernels::scalar
