// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The correction layer of a GOF, applied to its decoded frames after the
// wavelet reconstruction (never to the key frames that the lifting uses as
// ends, so it does not change what other GOFs rebuild).
//
// Two kinds:
//   max-error corrections: for the vertex-frames whose error exceeds the
//     bound, an integer vector in units of `unit` grid steps that brings the
//     vertex back within it (--max-error);
//   float residuals: for every coordinate, the distance in float32 ulps
//     between the input and the grid point, r = ord(x) - ord(grid(q)), where
//     ord maps floats to integers in order; with the float grid of lossless
//     coding it is small and lets the decoder rebuild every bit (--lossless).
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>
#include <vector>

#include "base/status.h"
#include "pipeline/model/grid.h"
#include "pipeline/model/topology.h"

namespace mcw {

enum class CorrectionKind : uint8_t { kMaxError = 1, kFloatResidual = 2 };

// Order-preserving bijection between float32 and int32 (-0.0 -> -1, +0.0 -> 0).
inline int32_t FloatOrder(float f) {
  const uint32_t b = std::bit_cast<uint32_t>(f);
  return (b & 0x80000000u) ? -static_cast<int32_t>(b & 0x7fffffffu) - 1 : static_cast<int32_t>(b);
}
inline float FloatFromOrder(int32_t o) {
  const uint32_t b =
      o < 0 ? (static_cast<uint32_t>(-(int64_t(o) + 1)) | 0x80000000u) : static_cast<uint32_t>(o);
  return std::bit_cast<float>(b);
}

// corr: n x lanes integers (in units), zero where no correction is needed.
std::vector<uint8_t> EncodeMaxErrorCorrections(const Topology& topo, uint32_t n,
                                               const int32_t* corr, int32_t unit);

// q: the decoded grid ints of n frames; x: the input floats.
std::vector<uint8_t> EncodeFloatResiduals(const Topology& topo, const Grid& grid, uint32_t n,
                                          const int32_t* q, const float* x);

// Applies a correction blob to n decoded frames: grid ints in q, floats out.
Status ApplyCorrections(const Topology& topo, const Grid& grid, uint32_t n, const uint8_t* data,
                        size_t size, const int32_t* q, float* out);

}  // namespace mcw
