// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Rate-distortion optimised quantization (encoder only; the format and the
// decoder are untouched).
//
// The plain quantizer rounds every coefficient on its own. RDOQ then
// revisits each subband in coding order and lets a residual stay, move one
// toward its prediction, or become zero, whichever minimises
//     (x - q step)^2 + lambda * bits,
// bits priced by the coefficient coder's own adaptive models (see
// CoefficientCoder::OptimiseSubband). lambda follows the step: at high rate
// a uniform quantizer's error is step^2 / 12 and halving the step costs one
// bit per coefficient, so -dD/dR = 2 ln 2 step^2 / 12, i.e.
// lambda = (ln 2 / 6) step^2, the slope the bit allocation equalises across
// subbands (weights cancel: both terms of a subband scale by its weight).
//
// Experimental and off by default: it costs encode time (bench/README.md,
// "Rate-distortion optimised quantization"). EncodeOptions::rdoq (`mcw
// encode --rdoq`) turns it on for error targets (--kg); the settings line in
// the file's metadata then says rdoq=1.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "kernels/kernels.h"
#include "pipeline/mcw.h"
#include "pipeline/model/topology.h"
#include "pipeline/model/transform.h"

namespace mcw {

// The subbands of one GOF quantized with RDOQ, at any steps asked for. A
// subband's result depends on its own step alone (its models and contexts
// start fresh), and the bit allocation's closed loop asks again and again
// for steps that differ in a few subbands: each (subband, step) is
// optimised once and kept.
class RdoqQuantizer {
 public:
  // c: the GOF's coefficients, frames FramePitch(3V) apart (outlives this).
  RdoqQuantizer(const Topology& topo, Predictor predictor, const kernels::Kernels& k,
                const std::vector<Subband>& subbands, const int32_t* c);

  // Every subband s at steps[s] with rounding offsets roundings[s] (as the
  // quantize kernel's) then RDOQ: its samples into q, and q * step into dq.
  // Fails only where the kernels do (kUnavailable).
  Status Quantize(const std::vector<int32_t>& steps, const std::vector<int32_t>& roundings,
                  int32_t* q, int32_t* dq);

  // lambda / step^2, the multiplier every subband is optimised with (above).
  static double Kappa();

 private:
  const Topology& topo_;
  Predictor predictor_;
  const kernels::Kernels& k_;
  const std::vector<Subband>& subbands_;
  const int32_t* c_;
  size_t lanes_, pitch_;
  // Per subband: the steps optimised so far and their samples (positions in order, lanes_ each).
  std::vector<std::vector<std::pair<int32_t, std::vector<int32_t>>>> kept_;
};

}  // namespace mcw
