// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The scalar reference kernels: exact invertibility of every lifting scheme,
// the documented formulas, and edge cases (wrapping, tiny GOFs).
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "kernels/kernels.h"

namespace mcw::kernels {
namespace {

const Scheme kSchemes[] = {Scheme::k20, Scheme::k22, Scheme::k42};

std::vector<int32_t> Random(size_t n, int32_t lo, int32_t hi, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int32_t> d(lo, hi);
  std::vector<int32_t> v(n);
  for (auto& x : v) x = d(rng);
  return v;
}

TEST(AlignedVector, StartsOnACacheLineAndKeepsItsValues) {
  for (size_t n : {1u, 3u, 1000u, 3000000u}) {
    AlignedVector<int32_t> v(n);
    EXPECT_EQ(reinterpret_cast<uintptr_t>(v.data()) % kAlignment, 0u) << n;
    for (size_t i = 0; i < n; ++i) v[i] = int32_t(i);
    v.resize(2 * n);  // reallocates: the old values move along
    EXPECT_EQ(reinterpret_cast<uintptr_t>(v.data()) % kAlignment, 0u) << n;
    EXPECT_EQ(v[n - 1], int32_t(n - 1));
  }
}

// A GOF-sized block (kHugeBlockBytes or more) starts on a huge-page
// boundary, so that the pages AdviseHugePages marks cover all of it but its
// tail; a smaller one only on a cache line (no 2 MiB of slack for it).
TEST(AlignedVector, ABlockOfHugePagesStartsOnOne) {
  const size_t big = kHugeBlockBytes / sizeof(int32_t);
  for (size_t n : {big, big + 12345, 3 * big}) {
    AlignedVector<int32_t> v(n);
    EXPECT_EQ(reinterpret_cast<uintptr_t>(v.data()) % kHugePageBytes, 0u) << n;
    for (size_t i = 0; i < n; ++i) v[i] = int32_t(i * 7);
    AlignedVector<int32_t> w = v;  // a copy: allocated the same way
    EXPECT_EQ(reinterpret_cast<uintptr_t>(w.data()) % kHugePageBytes, 0u) << n;
    EXPECT_EQ(w[n - 1], int32_t((n - 1) * 7));
    EXPECT_EQ(w[n / 2], int32_t((n / 2) * 7));
  }
  // Just below the bound: cache-line aligned, values kept.
  AlignedVector<int32_t> small(big - 1, 5);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(small.data()) % kAlignment, 0u);
  EXPECT_EQ(small.back(), 5);
}

TEST(Lifting, EverySchemeIsExactlyInvertible) {
  const Kernels& k = ScalarKernels();
  const size_t lanes = 7;
  for (Scheme s : kSchemes) {
    for (size_t n : {1u, 2u, 3u, 4u, 5u, 8u, 13u, 16u, 64u}) {
      for (int variant = 0; variant < 4; ++variant) {
        const bool boundary = variant & 1, fixed = variant & 2;
        for (size_t step : {1u, 2u}) {
          std::vector<int32_t> data =
              Random(n * step * lanes, -1000000, 1000000, uint32_t(n * 31 + variant));
          std::vector<int32_t> b = Random(lanes, -1000000, 1000000, 7);
          const std::vector<int32_t> orig = data;
          LiftArgs a{s, data.data(), lanes, n, step, boundary ? b.data() : nullptr, fixed};
          EXPECT_TRUE(k.lift_forward(a).ok());
          if (n >= 2) {
            EXPECT_NE(data, orig) << SchemeName(s) << " n=" << n;
          }
          EXPECT_TRUE(k.lift_inverse(a).ok());
          EXPECT_EQ(data, orig) << SchemeName(s) << " n=" << n << " variant=" << variant
                                << " step=" << step;
        }
      }
    }
  }
}

TEST(Lifting, WrapsInsteadOfOverflowing) {
  // Values at the int32 limits: the wrapping arithmetic keeps it invertible.
  const Kernels& k = ScalarKernels();
  for (Scheme s : kSchemes) {
    std::vector<int32_t> data = {INT32_MAX, INT32_MIN, INT32_MAX, INT32_MIN + 1,
                                 -1,        INT32_MAX, 0,         INT32_MIN};
    const auto orig = data;
    LiftArgs a{s, data.data(), 1, data.size(), 1, nullptr, false};
    EXPECT_TRUE(k.lift_forward(a).ok());
    EXPECT_TRUE(k.lift_inverse(a).ok());
    EXPECT_EQ(data, orig) << SchemeName(s);
  }
}

TEST(Lifting, MatchesTheDocumentedFormulas) {
  const Kernels& k = ScalarKernels();
  // (2,0) on a line: details of a linear signal vanish; the low band is untouched.
  std::vector<int32_t> x = {0, 10, 20, 30, 40, 50, 60, 70};
  const int32_t next = 80;
  LiftArgs a{Scheme::k20, x.data(), 1, x.size(), 1, &next, true};
  EXPECT_TRUE(k.lift_forward(a).ok());
  EXPECT_EQ(x, (std::vector<int32_t>{0, 0, 20, 0, 40, 0, 60, 0}));
  // (4,2) predict of sample 3 from 0, 2, 4, 6: (9 (2 + 4) - (0 + 6) + 8) >> 4 with x = i^2.
  std::vector<int32_t> y = {0, 1, 4, 9, 16, 25, 36, 49};
  const int32_t ny = 64;
  LiftArgs b{Scheme::k42, y.data(), 1, y.size(), 1, &ny, true};
  EXPECT_TRUE(k.lift_forward(b).ok());
  const int32_t p3 = (9 * (4 + 16) - (0 + 36) + 8) >> 4;       // = 10
  const int32_t d1 = 1 - ((9 * (0 + 4) - (4 + 16) + 8) >> 4);  // left mirror: x_-2 = x_2
  const int32_t d3 = 9 - p3;
  EXPECT_EQ(y[3], d3);
  EXPECT_EQ(y[1], d1);
  // The update of sample 2: s = x + ((d_1 + d_3 + 2) >> 2); sample 0 is fixed.
  EXPECT_EQ(y[2], 4 + ((d1 + d3 + 2) >> 2));
  EXPECT_EQ(y[0], 0);
}

TEST(Quantize, DeadzoneAndSymmetry) {
  const Kernels& k = ScalarKernels();
  std::vector<int32_t> c = {0, 3, 4, 5, -5, 15, -16, INT32_MIN, INT32_MAX}, q(c.size()),
                       r(c.size());
  EXPECT_TRUE(k.quantize(c.data(), q.data(), c.size(), 10, 5).ok());
  EXPECT_EQ(q, (std::vector<int32_t>{0, 0, 0, 1, -1, 2, -2, -214748365, 214748365}));
  EXPECT_TRUE(k.dequantize(q.data(), r.data(), q.size(), 10).ok());
  EXPECT_EQ(r[5], 20);
  EXPECT_EQ(r[6], -20);
  EXPECT_TRUE(k.quantize(c.data(), q.data(), c.size(), 1, 0).ok());
  EXPECT_EQ(q, c);  // step 1: lossless
}

TEST(Displacement, AddsAndRemovesPerCluster) {
  const Kernels& k = ScalarKernels();
  std::vector<int32_t> f = {1, 2, 3, 4, 5, 6};
  const std::vector<uint32_t> label = {1, 0};
  const std::vector<int32_t> disp = {10, 20, 30, -1, -2, -3};
  const std::vector<int32_t> idx = LaneIndex(label.data(), 2);
  EXPECT_EQ(idx, (std::vector<int32_t>{3, 4, 5, 0, 1, 2}));
  EXPECT_TRUE(k.apply_displacement(f.data(), idx.data(), disp.data(), 6, +1).ok());
  EXPECT_EQ(f, (std::vector<int32_t>{0, 0, 0, 14, 25, 36}));
  EXPECT_TRUE(k.apply_displacement(f.data(), idx.data(), disp.data(), 6, -1).ok());
  EXPECT_EQ(f, (std::vector<int32_t>{1, 2, 3, 4, 5, 6}));
}

TEST(MeanResiduals, RoundedMeanOfPriorNeighbours) {
  const Kernels& k = ScalarKernels();
  // v0: no neighbours; v1: {v0}; v2: {v0, v1}.
  const std::vector<uint32_t> off = {0, 0, 1, 3}, nb = {0, 0, 1};
  const std::vector<int32_t> q = {4, -3, 9, 5, 1, 1, 0, 0, -2};
  std::vector<int32_t> r(9);
  EXPECT_TRUE(k.mean_residuals(q.data(), r.data(), off.data(), nb.data(), 3).ok());
  EXPECT_EQ(r[0], 4);         // no neighbours: predicted 0
  EXPECT_EQ(r[3], 5 - 4);     // one neighbour
  EXPECT_EQ(r[6], 0 - 5);     // mean(4, 5) = 4.5 -> 5 (half up)
  EXPECT_EQ(r[7], 0 - (-1));  // mean(-3, 1) = -1
  EXPECT_EQ(r[8], -2 - 5);    // mean(9, 1) = 5
}

TEST(AffineNormals, SumsOverTheClosedRing) {
  const Kernels& k = ScalarKernels();
  const std::vector<double> p0 = {1, 2, 3, 4, 5, 6}, p1 = {0, 0, 1, 2, 2, 2};
  const std::vector<uint32_t> off = {0, 1, 1}, ring = {1};
  std::vector<double> out(2 * kAffineNormalsStride);
  EXPECT_TRUE(k.affine_normals(p0.data(), p1.data(), off.data(), ring.data(), 2, out.data()).ok());
  // A(0,0) = 1*1 + 4*4 for vertex 0 (itself and vertex 1); A(3,3) counts points.
  EXPECT_DOUBLE_EQ(out[0], 17);
  EXPECT_DOUBLE_EQ(out[9], 2);
  // B(2,3) = sum p1.z * 1 = 1 + 2.
  EXPECT_DOUBLE_EQ(out[10 + 11], 3);
  // Vertex 1 has an empty ring: only itself.
  EXPECT_DOUBLE_EQ(out[kAffineNormalsStride + 0], 16);
}

}  // namespace
}  // namespace mcw::kernels
