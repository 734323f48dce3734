// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
#include "pipeline/model/transform.h"

#include <algorithm>
#include <cstring>

#include "kernels/lifting_plan.h"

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

namespace {

// One inverse level's reads: from the samples it must give (indices into
// the level's samples, `need`), the details it reads (count of the prefix of
// H_l: the largest index + 1) and the samples of the next level it reads
// (indices, into `next`). Sample 0 with fixed_first is the key frame and the
// boundary (index n) is given: neither is read from a subband.
uint32_t LevelReads(const GofLayout& L, const std::vector<bool>& need, std::vector<bool>* next) {
  const size_t n = need.size();
  const kernels::LevelPlan plan(n, L.boundary);
  const bool update = L.scheme != kernels::Scheme::k20 && plan.h > 0;
  uint32_t details = 0;
  auto read_detail = [&](size_t index) { details = std::max(details, uint32_t(index / 2 + 1)); };
  // Evens rebuilt by the inverse update: s_j - U(D_{j-1}, D_j) (coded details).
  std::vector<bool> evens(plan.m, false);
  auto read_even = [&](size_t index) {
    if (index < n) evens[index / 2] = true;
  };
  for (size_t i = 0; i < n; ++i) {
    if (!need[i]) continue;
    if (i % 2 == 0) {
      read_even(i);
      continue;
    }
    // Inverse predict of odd k: its coded detail and the rebuilt evens around it.
    const size_t k = i / 2;
    read_detail(i);
    read_even(plan.Even(ptrdiff_t(k)));
    read_even(plan.Even(ptrdiff_t(k) + 1));
    if (L.scheme == kernels::Scheme::k42) {
      read_even(plan.Even(ptrdiff_t(k) - 1));
      read_even(plan.Even(ptrdiff_t(k) + 2));
    }
  }
  next->assign(plan.m, false);
  for (size_t j = 0; j < plan.m; ++j) {
    if (!evens[j] || j == 0) continue;  // E_0: the key frame, never updated
    (*next)[j] = true;
    if (update) {
      read_detail(plan.Detail(ptrdiff_t(j) - 1));
      read_detail(plan.Detail(ptrdiff_t(j)));
    }
  }
  return details;
}

}  // namespace

std::vector<uint32_t> SamplesNeeded(const GofLayout& layout, uint32_t first, uint32_t end) {
  // Step 1: level 1's samples are the frames; those asked are needed.
  std::vector<bool> need(layout.n, false);
  for (uint32_t t = first; t < end && t < layout.n; ++t) need[t] = true;
  // Step 2: each level, from 1 up, gives its detail prefix and what the next level must give.
  std::vector<uint32_t> details(layout.levels + 1, 0);
  for (uint32_t l = 1; l <= layout.levels; ++l) {
    std::vector<bool> next;
    details[l] = LevelReads(layout, need, &next);
    need = std::move(next);
  }
  // Step 3: the top level's samples other than 0 are the low band (sample j at index j - 1).
  uint32_t low = 0;
  for (size_t j = 1; j < need.size(); ++j)
    if (need[j]) low = uint32_t(j);
  std::vector<uint32_t> counts;
  for (const Subband& s : layout.subbands) counts.push_back(s.low ? low : details[s.level]);
  return counts;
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
