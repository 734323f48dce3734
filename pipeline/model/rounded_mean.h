// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The rounded mean of the spatial predictors, shared by the coefficient
// coder and its tests (internal to pipeline/).
#pragma once

#include <cstdint>

namespace mcw {

// Reciprocals ceil(2^64 / d) of the denominators d = 2 count of RoundedMean
// for counts up to kFastCounts (index d). For 0 <= x < 2^32 and d < 2^32,
// floor(x / d) = floor(x * R / 2^64): R / 2^64 exceeds 1 / d by less than
// 2^-64, so the product exceeds x / d by less than 2^-32, short of the 1 / d
// that separates a quotient with a remainder from the next integer.
constexpr int kFastCounts = 64;
struct Reciprocals {
  uint64_t r[2 * kFastCounts + 1] = {};
  constexpr Reciprocals() {
    for (int d = 2; d <= 2 * kFastCounts; ++d) r[d] = UINT64_MAX / uint64_t(d) + 1;
  }
};
constexpr Reciprocals kReciprocals;
inline uint64_t DivSmall(uint64_t x, int64_t d) {
  return uint64_t((static_cast<unsigned __int128>(x) * kReciprocals.r[d]) >> 64);
}

// Floor of the mean rounded half up, as the mean_residuals kernel computes
// it: floor((2 sum + count) / (2 count)). The prediction loops run it for
// every vertex, so the usual small counts and values multiply by a
// reciprocal instead of dividing (the same quotient, see Reciprocals).
inline int32_t RoundedMean(int64_t sum, int64_t count) {
  const int64_t num = 2 * sum + count, den = 2 * count;
  if (count <= kFastCounts) {
    if (num >= 0 && num < (int64_t(1) << 32))
      return static_cast<int32_t>(DivSmall(uint64_t(num), den));
    const int64_t up = -num + den - 1;  // -floor(num / den) = ceil(-num / den)
    if (num < 0 && up < (int64_t(1) << 32))
      return static_cast<int32_t>(-int64_t(DivSmall(uint64_t(up), den)));
  }
  return static_cast<int32_t>(num >= 0 ? num / den : -((-num + den - 1) / den));
}

}  // namespace mcw
