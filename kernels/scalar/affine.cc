// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Scalar reference of the per-vertex affine normal equations (eq. 9-10).
//
// The affine map M (3x4) that best sends the closed 1-ring of v from frame 0
// to frame 1 minimises sum_j ||p1_j - M h_j||^2 with h_j = [p0_j; 1]; setting
// the gradient to zero gives M A = B with A = sum h_j h_j^T, B = sum p1_j h_j^T.
// This kernel only accumulates A and B (in a fixed order, no FMA), the solve
// is done by the caller.
#include "kernels/scalar/scalar.h"

namespace mcw::kernels::scalar {

void AffineNormalsOne(const double* p0, const double* p1, size_t v, const uint32_t* ring,
                      uint32_t ring_count, double* out) {
  double acc[kAffineNormalsStride] = {};
  auto add = [&](size_t j) {
    const double h[4] = {p0[3 * j], p0[3 * j + 1], p0[3 * j + 2], 1.0};
    int k = 0;
    for (int r = 0; r < 4; ++r)
      for (int c = r; c < 4; ++c) {
        const double prod = h[r] * h[c];
        acc[k++] += prod;
      }
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) {
        const double prod = p1[3 * j + r] * h[c];
        acc[k++] += prod;
      }
  };
  add(v);
  for (uint32_t k = 0; k < ring_count; ++k) add(ring[k]);
  for (int k = 0; k < kAffineNormalsStride; ++k) out[k] = acc[k];
}

void AffineNormals(const double* p0, const double* p1, const uint32_t* ring_offsets,
                   const uint32_t* ring, size_t V, double* out) {
  for (size_t v = 0; v < V; ++v) {
    AffineNormalsOne(p0, p1, v, ring + ring_offsets[v], ring_offsets[v + 1] - ring_offsets[v],
                     out + kAffineNormalsStride * v);
  }
}

}  // namespace mcw::kernels::scalar
