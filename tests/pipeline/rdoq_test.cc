// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Rate-distortion optimised quantization: what it may change, that its
// values code and decode as they are, that a (subband, step) met again gives
// the same values, and end to end that EncodeOptions::rdoq meets the KG target in
// fewer bits.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <random>

#include "pipeline/entropy/coefficients.h"
#include "pipeline/mcw.h"
#include "pipeline/rate/rdoq.h"
#include "tests/test_util.h"

namespace mcw {
namespace {

struct Field {
  Topology topo;
  size_t lanes = 0, pitch = 0;
  std::vector<int32_t> c;  // frames 0..frames-1, frame 0 unused
};

// Smooth coefficients with noise of about a step: the predictors find the
// field, and many residuals sit near the rounding thresholds.
Field MakeField(uint32_t frames, int32_t step) {
  Field f;
  const Sequence seq = test::MakeWaveSequence(16, 2);
  f.topo = BuildTopology(seq.mesh);
  f.lanes = size_t(f.topo.V) * 3;
  f.pitch = kernels::FramePitch(f.lanes);
  f.c.assign(frames * f.pitch, 0);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 1.5 * step);
  for (uint32_t t = 1; t < frames; ++t)
    for (size_t i = 0; i < f.lanes; ++i)
      f.c[t * f.pitch + i] = int32_t(std::lround(
          20.0 * step * std::sin(0.07 * double(i / 3) + double(i % 3) + 0.3 * t) + noise(rng)));
  return f;
}

double SquaredError(const Field& f, const std::vector<Subband>& subbands,
                    const std::vector<int32_t>& dq) {
  double e = 0;
  for (const Subband& s : subbands)
    for (uint32_t p : s.positions)
      for (size_t i = 0; i < f.lanes; ++i) {
        const double d = double(f.c[p * f.pitch + i]) - double(dq[p * f.pitch + i]);
        e += d * d;
      }
  return e;
}

TEST(Rdoq, TradesErrorForBitsAndCodesAsItIs) {
  const int32_t step = 16;
  const uint32_t frames = 9;
  const Field f = MakeField(frames, step);
  std::vector<Subband> subbands(2);
  subbands[0].positions = {1, 3, 5, 7};
  subbands[1].positions = {2, 4, 6, 8};
  const std::vector<int32_t> steps = {step, step}, roundings = {step / 2, step / 2};
  const kernels::Kernels& k = kernels::HighwayKernels();
  for (Predictor predictor : {Predictor::kSpatial, Predictor::kNone}) {
    // The plain quantizer (round to nearest), and RDOQ from it.
    std::vector<int32_t> plain(frames * f.pitch, 0), plain_dq(frames * f.pitch, 0);
    for (const Subband& s : subbands)
      for (uint32_t p : s.positions) {
        ASSERT_TRUE(
            k.quantize(&f.c[p * f.pitch], &plain[p * f.pitch], f.lanes, step, step / 2).ok());
        ASSERT_TRUE(k.dequantize(&plain[p * f.pitch], &plain_dq[p * f.pitch], f.lanes, step).ok());
      }
    RdoqQuantizer rdoq(f.topo, predictor, k, subbands, f.c.data());
    std::vector<int32_t> q(frames * f.pitch, 0), dq(frames * f.pitch, 0);
    ASSERT_TRUE(rdoq.Quantize(steps, roundings, q.data(), dq.data()).ok());
    // dq is q dequantized.
    size_t changed = 0;
    for (const Subband& s : subbands)
      for (uint32_t p : s.positions)
        for (size_t i = 0; i < f.lanes; ++i) {
          ASSERT_EQ(dq[p * f.pitch + i], q[p * f.pitch + i] * step);
          changed += q[p * f.pitch + i] != plain[p * f.pitch + i];
        }
    EXPECT_GT(changed, 0u) << "RDOQ changed nothing";
    // More error than rounding to nearest, fewer bits, and less of both
    // together at lambda = (ln 2 / 6) step^2.
    CoefficientCoder coder(f.topo, predictor, k);
    double plain_bits = 0, bits = 0;
    for (const Subband& s : subbands) {
      plain_bits += coder.EstimateBits(s.positions, plain.data());
      bits += coder.EstimateBits(s.positions, q.data());
    }
    const double plain_e = SquaredError(f, subbands, plain_dq), e = SquaredError(f, subbands, dq);
    const double lambda = std::log(2.0) / 6.0 * step * step;
    EXPECT_GT(e, plain_e);
    EXPECT_LT(bits, plain_bits);
    EXPECT_LT(e + lambda * bits, plain_e + lambda * plain_bits);
    // The values decode as they are (the format is untouched).
    const std::vector<uint8_t> bytes = coder.Encode(subbands, q.data());
    std::vector<int32_t> back(frames * f.pitch, 0);
    CoefficientCoder dec(f.topo, predictor, k);
    ASSERT_TRUE(dec.Decode(subbands, bytes.data(), bytes.size(), back.data()).ok());
    for (const Subband& s : subbands)
      for (uint32_t p : s.positions)
        for (size_t i = 0; i < f.lanes; ++i) ASSERT_EQ(back[p * f.pitch + i], q[p * f.pitch + i]);
    // Other steps, then the first again: the same values as the first time.
    std::vector<int32_t> q2(frames * f.pitch, 0), dq2(frames * f.pitch, 0);
    ASSERT_TRUE(rdoq.Quantize({step, 2 * step}, {step / 2, step}, q2.data(), dq2.data()).ok());
    ASSERT_TRUE(rdoq.Quantize(steps, roundings, q2.data(), dq2.data()).ok());
    for (const Subband& s : subbands)
      for (uint32_t p : s.positions)
        for (size_t i = 0; i < f.lanes; ++i) {
          ASSERT_EQ(q2[p * f.pitch + i], q[p * f.pitch + i]);
          ASSERT_EQ(dq2[p * f.pitch + i], dq[p * f.pitch + i]);
        }
  }
}

TEST(Rdoq, KgTargetHoldsInFewerBits) {
  auto in = OpenSequence(test::SamplePath("fox.pc2"));
  ASSERT_TRUE(in.ok()) << in.status().ToString();
  for (double kg : {0.5, 0.1}) {
    EncodeOptions o;
    o.target_value = kg;
    EncodeStats plain, rdoq;
    auto a = EncodeToMemory(**in, o, &plain);
    o.rdoq = true;
    auto b = EncodeToMemory(**in, o, &rdoq);
    ASSERT_TRUE(a.ok() && b.ok());
    auto dec = OpenMcwBytes(*b);
    ASSERT_TRUE(dec.ok());
    auto m = Evaluate(**in, **dec);
    ASSERT_TRUE(m.ok());
    EXPECT_LE(m->kg_percent, kg);
    EXPECT_GE(m->kg_percent, 0.85 * kg) << "far under the target wastes bits";
    EXPECT_LT(b->size(), a->size()) << "kg " << kg;
  }
}

// RDOQ is an error-target tool: asked with any other target it is refused,
// not silently ignored.
TEST(Rdoq, OnlyForKgTargets) {
  EncodeOptions o;
  o.rdoq = true;
  EXPECT_TRUE(ValidateEncodeOptions(o).ok());
  o.target = TargetKind::kBpvf;
  o.target_value = 2;
  Status s = ValidateEncodeOptions(o);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("rdoq"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace mcw
