// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The scalar reference kernels (internal to kernels/). Every other backend is
// tested against these.
#pragma once

#include "kernels/kernels.h"

namespace mcw::kernels::scalar {

void LiftForward(const LiftArgs& a);
void LiftInverse(const LiftArgs& a);
void ApplyDisplacement(int32_t* frame, const int32_t* lane_index, const int32_t* disp, size_t lanes,
                       int sign);
void Quantize(const int32_t* c, int32_t* q, size_t n, int32_t step, int32_t rounding);
void Dequantize(const int32_t* q, int32_t* c, size_t n, int32_t step);
void AffineNormals(const double* p0, const double* p1, const uint32_t* ring_offsets,
                   const uint32_t* ring, size_t V, double* out);
void MeanResiduals(const int32_t* q, int32_t* r, const uint32_t* pn_offsets, const uint32_t* pn,
                   size_t V);

// Pieces the other backends use for their tails.
void MeanResidualsRange(const int32_t* q, int32_t* r, const uint32_t* pn_offsets,
                        const uint32_t* pn, size_t begin, size_t end);
void AffineNormalsOne(const double* p0, const double* p1, size_t v, const uint32_t* ring,
                      uint32_t ring_count, double* out);

}  // namespace mcw::kernels::scalar
