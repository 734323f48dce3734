// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The integer grid's rounding.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "pipeline/gof.h"
#include "pipeline/model/grid.h"

namespace mcw {
namespace {

TEST(Grid, RoundHalfEvenIsNearbyint) {
  // Ties go to even, as std::nearbyint does in the default rounding mode.
  for (double x :
       {0.5, 1.5, 2.5, -0.5, -1.5, -2.5, 0.49999999999999994, 1e15 + 0.5, -1e15 - 0.5, 0.0, -0.0})
    EXPECT_EQ(RoundHalfEven(x), std::nearbyint(x)) << x;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> wide(-double(1 << 30), double(1 << 30)), unit(-4, 4);
  std::uniform_int_distribution<int64_t> ties(-(int64_t(1) << 40), int64_t(1) << 40);
  for (int i = 0; i < 200000; ++i) {
    const double a = wide(rng), b = unit(rng), c = double(ties(rng)) + 0.5;
    ASSERT_EQ(RoundHalfEven(a), std::nearbyint(a)) << a;
    ASSERT_EQ(RoundHalfEven(b), std::nearbyint(b)) << b;
    ASSERT_EQ(RoundHalfEven(c), std::nearbyint(c)) << c;
  }
  // Up to 2^51 exactly; beyond, far past any grid value (the caller clamps).
  const double top = std::ldexp(1.0, 51) - 0.5;
  EXPECT_EQ(RoundHalfEven(top), std::nearbyint(top));
  EXPECT_GT(std::fabs(RoundHalfEven(std::ldexp(1.0, 60))), double(Grid::kMaxMagnitude));
  EXPECT_GT(std::fabs(RoundHalfEven(-std::ldexp(1.0, 60))), double(Grid::kMaxMagnitude));
}

TEST(Grid, ToIntClampsAndRounds) {
  Grid g;
  g.origin[0] = 1.0;
  g.step = 0.5;
  EXPECT_EQ(g.ToInt(1.25f, 0), 0);  // 0.5 steps: tie to even
  EXPECT_EQ(g.ToInt(1.75f, 0), 2);  // 1.5 steps
  EXPECT_EQ(g.ToInt(0.75f, 0), 0);  // -0.5 steps
  EXPECT_EQ(g.ToInt(3e38f, 0), Grid::kMaxMagnitude);
  EXPECT_EQ(g.ToInt(-3e38f, 0), -Grid::kMaxMagnitude);
}

TEST(Grid, ToIntsIsToIntPerLane) {
  Grid g;
  g.origin[0] = 0.25;
  g.origin[1] = -3;
  g.origin[2] = 1e3;
  g.step = 1.0 / 1024;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> x(-5e4f, 5e4f);
  for (size_t lanes : {size_t(3), size_t(48), size_t(51), size_t(3000)}) {
    std::vector<float> in(lanes);
    for (float& v : in) v = x(rng);
    in[0] = 3e38f;  // clamped
    std::vector<int32_t> out(lanes);
    g.ToInts(in.data(), out.data(), lanes);
    for (size_t i = 0; i < lanes; ++i)
      ASSERT_EQ(out[i], g.ToInt(in[i], int(i % 3))) << lanes << " lane " << i;
  }
}

// The decoder's vectorized conversion: the floats of ToFloat, bit for bit,
// for whole pairs of vertices and an odd one left over, at the grid's range.
TEST(Grid, GridToFloatsIsToFloatPerLane) {
  Grid g;
  g.origin[0] = 0.25;
  g.origin[1] = -3.0000001;
  g.origin[2] = 1e3;
  g.step = 1.0 / 1000;
  std::mt19937 rng(9);
  std::uniform_int_distribution<int32_t> q(-Grid::kMaxMagnitude, Grid::kMaxMagnitude);
  for (size_t lanes : {size_t(3), size_t(6), size_t(9), size_t(51), size_t(3003)}) {
    std::vector<int32_t> in(lanes);
    for (int32_t& v : in) v = q(rng);
    in[0] = Grid::kMaxMagnitude;
    in[lanes - 1] = -Grid::kMaxMagnitude;
    std::vector<float> out(lanes);
    GridToFloats(g, in.data(), out.data(), lanes);
    for (size_t i = 0; i < lanes; ++i) {
      const float want = g.ToFloat(in[i], int(i % 3));
      ASSERT_EQ(std::memcmp(&out[i], &want, sizeof want), 0) << lanes << " lane " << i;
    }
  }
}

}  // namespace
}  // namespace mcw
