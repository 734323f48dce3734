// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
#include "pipeline/model/transform.h"

#include <cstring>

namespace mcw {

uint32_t EffectiveLevels(uint32_t n, uint32_t requested) {
  uint32_t levels = 0;
  uint32_t count = n;  // samples at the next level
  while (count >= 2 && (requested == 0 || levels < requested)) {
    ++levels;
    count = (count + 1) / 2;
  }
  return levels;
}

namespace {

// Energy over frames [from, n) of the inverse transform of a unit impulse at
// `position` (or at the boundary when position == n), scaled by 2^12 so the
// integer rounding is negligible.
double ImpulseEnergy(const GofLayout& L, uint32_t position, uint32_t from) {
  const int32_t kImpulse = 1 << 12;
  std::vector<int32_t> x(L.n, 0);
  int32_t boundary = 0;
  if (position < L.n)
    x[position] = kImpulse;
  else
    boundary = kImpulse;
  // The scalar reference cannot fail (its calls always return Ok).
  InverseTransform(kernels::ScalarKernels(), L, x.data(), 1, 1, L.boundary ? &boundary : nullptr)
      .IgnoreError();
  double e = 0;
  for (uint32_t t = from; t < L.n; ++t) e += double(x[t]) * double(x[t]);
  return e / (double(kImpulse) * kImpulse);
}

}  // namespace

GofLayout MakeLayout(uint32_t n, bool boundary, uint32_t requested_levels, kernels::Scheme scheme) {
  GofLayout L;
  L.n = n;
  L.boundary = boundary;
  L.scheme = scheme;
  L.levels = EffectiveLevels(n, requested_levels);
  L.key.key = true;
  L.key.level = L.levels;
  L.key.positions = {0};
  Subband low;
  low.level = L.levels;
  low.low = true;
  const uint32_t top = 1u << L.levels;
  for (uint32_t p = top; p < n; p += top) low.positions.push_back(p);
  if (!low.positions.empty()) L.subbands.push_back(low);
  for (uint32_t l = L.levels; l >= 1; --l) {
    Subband h;
    h.level = l;
    const uint32_t stride = 1u << (l - 1);
    for (uint32_t p = stride; p < n; p += 2 * stride) h.positions.push_back(p);
    L.subbands.push_back(h);
  }
  // Synthesis weights: energy of a unit impulse's inverse transform over the
  // GOF's own frames (the key frame's is computed by KeyFrameWeight).
  for (Subband& s : L.subbands) {
    double sum = 0;
    for (uint32_t p : s.positions) sum += ImpulseEnergy(L, p, 0);
    s.weight = s.positions.empty() ? 1.0 : sum / s.positions.size();
  }
  L.key.weight = ImpulseEnergy(L, 0, 0);
  return L;
}

double KeyFrameWeight(uint32_t n, uint32_t requested_levels, kernels::Scheme scheme) {
  const GofLayout L = MakeLayout(n, true, requested_levels, scheme);
  // As frame 0 of its GOF, and as the boundary of the previous one (frames 1..n-1).
  return ImpulseEnergy(L, 0, 0) + ImpulseEnergy(L, n, 1);
}

kernels::GofArgs TransformArgs(const GofLayout& layout, int32_t* data, size_t lanes, size_t pitch,
                               const int32_t* boundary) {
  kernels::GofArgs a{layout.scheme, layout.levels, layout.n, lanes, data, pitch};
  a.boundary = layout.boundary ? boundary : nullptr;
  a.fixed_first = true;  // frame 0 is the key frame, coded on its own
  return a;
}

Status ForwardTransform(const kernels::Kernels& k, const GofLayout& layout, int32_t* data,
                        size_t lanes, size_t pitch, const int32_t* boundary) {
  return k.forward_gof(TransformArgs(layout, data, lanes, pitch, boundary));
}

Status InverseTransform(const kernels::Kernels& k, const GofLayout& layout, int32_t* data,
                        size_t lanes, size_t pitch, const int32_t* boundary) {
  return k.inverse_gof(TransformArgs(layout, data, lanes, pitch, boundary));
}

}  // namespace mcw
