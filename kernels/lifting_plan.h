// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Which samples each lifting step reads: the index logic of one level,
// shared by every backend so that they cannot disagree (internal to kernels/).
//
// For n samples x_0 .. x_{n-1} (+ optional boundary x_n, used when n is
// even), m = ceil(n/2) own even samples E_j = x_{2j}, h = floor(n/2) odd ones;
// M = m + 1 evens are available with the boundary, else m; E_{-j} = E_j and
// E_{M-1+j} = E_{M-1-j}; details D_{-1} = D_0 and D_h = D_{h-1}.
#pragma once

#include <algorithm>
#include <cstddef>

#include "kernels/kernels.h"

namespace mcw::kernels {

struct LevelPlan {
  size_t n, m, h, M;
  bool use_boundary;
  LevelPlan(size_t n_, bool has_boundary)
      : n(n_), m((n_ + 1) / 2), h(n_ / 2), M(0), use_boundary(has_boundary && n_ % 2 == 0) {
    M = m + (use_boundary ? 1 : 0);
  }
  static size_t Mirror(ptrdiff_t i, size_t count) {
    if (count == 1) return 0;
    const ptrdiff_t period = 2 * (static_cast<ptrdiff_t>(count) - 1);
    i %= period;
    if (i < 0) i += period;
    if (i >= static_cast<ptrdiff_t>(count)) i = period - i;
    return static_cast<size_t>(i);
  }
  // Sample index of the extended even E_j; n means the boundary.
  size_t Even(ptrdiff_t j) const {
    const size_t k = Mirror(j, M);
    return k == m ? n : 2 * k;
  }
  size_t Odd(size_t k) const { return 2 * k + 1; }
  // Sample index of the extended detail D_k.
  size_t Detail(ptrdiff_t k) const {
    return Odd(static_cast<size_t>(std::clamp<ptrdiff_t>(k, 0, static_cast<ptrdiff_t>(h) - 1)));
  }
  // First even sample the update step touches.
  size_t FirstUpdated(bool fixed_first) const { return fixed_first ? 1 : 0; }
};

}  // namespace mcw::kernels
