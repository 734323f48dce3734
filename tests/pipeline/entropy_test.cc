// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The range coder and its integer models: exact round trips and honest costs.
#include <gtest/gtest.h>

#include <climits>
#include <cmath>
#include <random>

#include "pipeline/entropy/coefficients.h"
#include "pipeline/entropy/range_coder.h"
#include "pipeline/model/rounded_mean.h"
#include "tests/test_util.h"

namespace mcw::entropy {
namespace {

TEST(RangeCoder, RoundTripsSkewedAndRawBits) {
  std::mt19937 rng(1);
  std::bernoulli_distribution skew(0.03), fair(0.5);
  std::vector<int> bits(200000);
  for (size_t i = 0; i < bits.size(); ++i) bits[i] = (i % 3 == 0) ? fair(rng) : skew(rng);
  RangeEncoder enc;
  BitModel m[2];
  for (size_t i = 0; i < bits.size(); ++i) {
    if (i % 7 == 0)
      enc.EncodeBits(uint32_t(bits[i]), 1);
    else
      enc.Encode(m[i % 3 == 0], bits[i]);
  }
  std::vector<uint8_t> out = enc.Finish();
  RangeDecoder dec(out.data(), out.size());
  BitModel d[2];
  for (size_t i = 0; i < bits.size(); ++i) {
    const int b = (i % 7 == 0) ? int(dec.DecodeBits(1)) : dec.Decode(d[i % 3 == 0]);
    ASSERT_EQ(b, bits[i]) << "at " << i;
  }
  EXPECT_LE(dec.overrun(), 4u);
  // Skewed bits must cost far less than one bit each.
  EXPECT_LT(out.size() * 8.0, 0.6 * bits.size());
}

TEST(RangeCoder, IntegerModelsRoundTripExtremes) {
  const std::vector<uint32_t> u = {
      0, 1, 2, 3, 255, 256, 65535, 1u << 31, UINT32_MAX, UINT32_MAX - 1, 7, 0};
  const std::vector<int32_t> s = {0, -1, 1, INT32_MIN + 1, INT32_MAX, -1000, 1000, 0, 5};
  RangeEncoder enc;
  UIntModel um;
  SIntModel sm;
  for (uint32_t v : u) um.Encode(enc, v);
  for (int32_t v : s) sm.Encode(enc, v);
  auto bytes = enc.Finish();
  RangeDecoder dec(bytes.data(), bytes.size());
  UIntModel um2;
  SIntModel sm2;
  for (uint32_t v : u) EXPECT_EQ(um2.Decode(dec), v);
  for (int32_t v : s) EXPECT_EQ(sm2.Decode(dec), v);
}

TEST(RangeCoder, CostCounterPredictsTheStreamSize) {
  std::mt19937 rng(5);
  std::geometric_distribution<uint32_t> g(0.2);
  std::vector<uint32_t> vals(50000);
  for (auto& v : vals) v = g(rng);
  RangeEncoder enc;
  CostCounter cc;
  UIntModel a, b;
  for (uint32_t v : vals) {
    a.Encode(enc, v);
    b.Encode(cc, v);
  }
  const double actual = 8.0 * enc.Finish().size();
  EXPECT_NEAR(cc.bits(), actual, 0.01 * actual + 64);
}

TEST(RangeCoder, TruncatedStreamsAreCountedNotFatal) {
  RangeEncoder enc;
  BitModel m;
  for (int i = 0; i < 10000; ++i) enc.Encode(m, i % 5 == 0);
  auto bytes = enc.Finish();
  RangeDecoder dec(bytes.data(), bytes.size() / 2);
  BitModel d;
  for (int i = 0; i < 10000; ++i) dec.Decode(d);
  EXPECT_GT(dec.overrun(), 4u);
}

// The predictors' rounded mean multiplies by a reciprocal for small counts:
// it must give the quotient of the plain division everywhere, at the edges
// of its fast range (|numerator| near 2^32) and past them.
TEST(RoundedMean, EqualsTheDivisionItReplaces) {
  auto plain = [](int64_t sum, int64_t count) {
    const int64_t num = 2 * sum + count, den = 2 * count;
    return static_cast<int32_t>(num >= 0 ? num / den : -((-num + den - 1) / den));
  };
  std::mt19937_64 rng(7);
  int64_t checked = 0;
  for (int64_t count = 1; count <= 2 * kFastCounts + 3; ++count) {
    std::vector<int64_t> sums;
    for (int64_t s = -300; s <= 300; ++s) sums.push_back(s);
    for (int64_t edge :
         {int64_t(1) << 31, (int64_t(1) << 32) / 2 - count, int64_t(INT32_MAX) * 3}) {
      for (int64_t d = -3 * count; d <= 3 * count; ++d)
        sums.push_back(edge + d), sums.push_back(-edge + d);
    }
    for (int i = 0; i < 2000; ++i)
      sums.push_back(int64_t(rng() % (uint64_t(1) << 40)) - (int64_t(1) << 39));
    for (int64_t s : sums) {
      ASSERT_EQ(RoundedMean(s, count), plain(s, count)) << "sum " << s << " count " << count;
      ++checked;
    }
  }
  EXPECT_GT(checked, 100000);
}

// The decoder's branch-free RoundedMean3 must equal RoundedMean for every
// sum of `count` int32 values: small sums of either sign, sums near 2^32
// (the edge of RoundedMean's own fast range) and the extremes count * INT32_MIN
// and count * INT32_MAX, for counts in and past its fast range.
TEST(RoundedMean, ThreeAtOnceEqualsOneByOne) {
  std::mt19937_64 rng(11);
  int64_t checked = 0;
  for (uint32_t count = 1; count <= 2 * kFastCounts + 3; ++count) {
    const int64_t lo = int64_t(count) * INT32_MIN, hi = int64_t(count) * INT32_MAX;
    std::vector<int64_t> sums;
    for (int64_t s = -300; s <= 300; ++s) sums.push_back(s);
    for (int64_t d = 0; d <= 3 * int64_t(count); ++d)
      sums.push_back(lo + d), sums.push_back(hi - d);
    for (int64_t edge : {int64_t(1) << 31, int64_t(1) << 32}) {
      for (int64_t d = -3 * int64_t(count); d <= 3 * int64_t(count); ++d)
        sums.push_back(edge + d), sums.push_back(-edge + d);
    }
    for (int i = 0; i < 2000; ++i) sums.push_back(lo + int64_t(rng() % uint64_t(hi - lo + 1)));
    for (size_t i = 0; i + 2 < sums.size(); i += 1) {
      const int64_t sum[3] = {sums[i], sums[i + 1], sums[i + 2]};
      int32_t mean[3];
      RoundedMean3(sum, count, mean);
      for (int c = 0; c < 3; ++c) {
        ASSERT_EQ(mean[c], RoundedMean(sum[c], count)) << "sum " << sum[c] << " count " << count;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 300000);
}

// Random subbands of every kind the coder meets (all-zero samples, sparse
// small residuals, smooth fields that the spatial predictors pick up, the
// full int32 range) coded and decoded back, with both predictors, as one
// subband and as several streams, quantized and dequantized.
// Quantized samples of every kind the coder meets, frames 1..frames-1 of
// `lanes` values `pitch` apart (frame 0, the key frame, zero): all-zero,
// sparse, smooth, and extremes (frame 3 starts with INT32_MIN, INT32_MAX).
std::vector<int32_t> MixedSamples(size_t lanes, size_t pitch, uint32_t frames) {
  std::mt19937 rng(20);
  std::vector<int32_t> q(frames * pitch, 0);
  for (uint32_t t = 1; t < frames; ++t) {
    int32_t* f = q.data() + t * pitch;
    std::uniform_int_distribution<int32_t> small(-3, 3), any(INT32_MIN, INT32_MAX);
    std::uniform_int_distribution<int> pick(0, 9);
    for (size_t i = 0; i < lanes; ++i) {
      switch (t % 4) {
        case 0:
          f[i] = 0;
          break;  // an all-zero sample
        case 1:
          f[i] = pick(rng) == 0 ? small(rng) : 0;
          break;  // sparse
        case 2:
          f[i] = int32_t(std::lround(400 * std::sin(0.05 * double(i / 3) + double(i % 3)))) +
                 small(rng);
          break;
        default:
          f[i] = pick(rng) < 3 ? any(rng) : small(rng);
          break;  // extremes
      }
    }
  }
  q[3 * pitch] = INT32_MIN;
  q[3 * pitch + 1] = INT32_MAX;
  return q;
}

// Two layouts of frames 1..9: one subband, and three.
std::vector<std::vector<Subband>> TwoLayouts() {
  std::vector<std::vector<Subband>> layouts(2);
  layouts[0].resize(1);
  layouts[0][0].positions = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  layouts[1].resize(3);
  layouts[1][0].positions = {1, 5, 9};
  layouts[1][1].positions = {2, 3, 4};
  layouts[1][2].positions = {6, 7, 8};
  return layouts;
}

TEST(CoefficientCoder, DecodeInvertsEncode) {
  const Sequence seq = test::MakeWaveSequence(12, 2);
  const Topology topo = BuildTopology(seq.mesh);
  const size_t lanes = size_t(topo.V) * 3, pitch = kernels::FramePitch(lanes);
  const uint32_t frames = 10;
  const std::vector<int32_t> q = MixedSamples(lanes, pitch, frames);
  const std::vector<std::vector<Subband>> layouts = TwoLayouts();
  const kernels::Kernels& k = kernels::HighwayKernels();
  for (Predictor predictor : {Predictor::kSpatial, Predictor::kNone}) {
    for (const std::vector<Subband>& subbands : layouts) {
      CoefficientCoder enc(topo, predictor, k);
      const std::vector<uint8_t> bytes = enc.Encode(subbands, q.data());
      std::vector<int32_t> back(frames * pitch, 77);
      CoefficientCoder dec(topo, predictor, k);
      ASSERT_TRUE(dec.Decode(subbands, bytes.data(), bytes.size(), back.data()).ok());
      const std::vector<int32_t> steps = {3, 5, 7};
      std::vector<int32_t> dq(frames * pitch, 77), expected(lanes);
      ASSERT_TRUE(dec.Decode(subbands, bytes.data(), bytes.size(), dq.data(), steps.data()).ok());
      for (size_t b = 0; b < subbands.size(); ++b) {
        for (uint32_t t : subbands[b].positions) {
          const int32_t* want = q.data() + t * pitch;
          for (size_t i = 0; i < lanes; ++i)
            ASSERT_EQ(back[t * pitch + i], want[i]) << "frame " << t << " lane " << i;
          EXPECT_TRUE(k.dequantize(want, expected.data(), lanes, steps[b]).ok());
          for (size_t i = 0; i < lanes; ++i)
            ASSERT_EQ(dq[t * pitch + i], expected[i]) << "dequantized frame " << t << " lane " << i;
        }
      }
      // A stream cut short is an error, not a crash.
      CoefficientCoder cut(topo, predictor, k);
      EXPECT_FALSE(cut.Decode(subbands, bytes.data(), bytes.size() / 2, back.data()).ok());
    }
  }
}

// The encoder keeps each subband's stream per step and joins them
// (GofQuantizer::Code): the joined streams must be Encode's section.
TEST(CoefficientCoder, JoinedSubbandStreamsAreTheSection) {
  const Sequence seq = test::MakeWaveSequence(12, 2);
  const Topology topo = BuildTopology(seq.mesh);
  const size_t lanes = size_t(topo.V) * 3, pitch = kernels::FramePitch(lanes);
  const std::vector<int32_t> q = MixedSamples(lanes, pitch, 10);
  const std::vector<std::vector<Subband>> layouts = TwoLayouts();
  const kernels::Kernels& k = kernels::HighwayKernels();
  for (const std::vector<Subband>& subbands : layouts) {
    CoefficientCoder whole(topo, Predictor::kSpatial, k);
    const std::vector<uint8_t> section = whole.Encode(subbands, q.data());
    // Streams coded in another order, by one coder, then joined in subband order.
    std::vector<std::vector<uint8_t>> streams(subbands.size());
    CoefficientCoder one(topo, Predictor::kSpatial, k);
    for (size_t b = subbands.size(); b-- > 0;)
      streams[b] = one.EncodeSubband(subbands[b], q.data());
    std::vector<const std::vector<uint8_t>*> parts;
    for (const auto& st : streams) parts.push_back(&st);
    EXPECT_EQ(CoefficientCoder::JoinStreams(parts), section) << subbands.size() << " subbands";
    EXPECT_TRUE(one.status().ok());
  }
}

}  // namespace
}  // namespace mcw::entropy
