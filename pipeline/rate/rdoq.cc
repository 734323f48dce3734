// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
#include "pipeline/rate/rdoq.h"

#include <algorithm>
#include <cmath>

#include <tbb/parallel_for.h>

#include "base/first_error.h"
#include "pipeline/entropy/coefficients.h"

namespace mcw {

RdoqQuantizer::RdoqQuantizer(const Topology& topo, Predictor predictor, const kernels::Kernels& k,
                             const std::vector<Subband>& subbands, const int32_t* c)
    : topo_(topo),
      predictor_(predictor),
      // Frame by frame on the host: the OpenCL backend would cost a device
      // round trip per frame, and every backend is bit-identical to the scalar one.
      k_(k.backend == kernels::Backend::kOpenCL ? kernels::ScalarKernels() : k),
      subbands_(subbands),
      c_(c),
      lanes_(size_t(topo.V) * 3),
      pitch_(kernels::FramePitch(size_t(topo.V) * 3)),
      kept_(subbands.size()) {}

double RdoqQuantizer::Kappa() { return std::log(2.0) / 6.0; }

Status RdoqQuantizer::Quantize(const std::vector<int32_t>& steps,
                               const std::vector<int32_t>& roundings, int32_t* q, int32_t* dq) {
  const double kappa = Kappa();
  // Subbands share no models or contexts: each on its own, in parallel.
  FirstError errors;
  tbb::parallel_for(size_t(0), subbands_.size(), [&](size_t s) {
    const Subband& sb = subbands_[s];
    const int32_t step = steps[s];
    // Step 1: a step met before: its samples as they were optimised.
    for (const auto& [kept_step, samples] : kept_[s]) {
      if (kept_step != step) continue;
      for (size_t i = 0; i < sb.positions.size(); ++i) {
        const size_t at = size_t(sb.positions[i]) * pitch_;
        std::copy(samples.begin() + i * lanes_, samples.begin() + (i + 1) * lanes_, q + at);
        errors.Note(k_.dequantize(q + at, dq + at, lanes_, step));
      }
      return;
    }
    // Step 2: a new one: quantized, optimised, and kept.
    for (uint32_t p : sb.positions)
      errors.Note(
          k_.quantize(c_ + size_t(p) * pitch_, q + size_t(p) * pitch_, lanes_, step, roundings[s]));
    CoefficientCoder coder(topo_, predictor_, k_);
    coder.OptimiseSubband(sb, c_, q, step, kappa);
    if (!errors.Note(coder.status())) return;
    std::vector<int32_t> samples(sb.positions.size() * lanes_);
    for (size_t i = 0; i < sb.positions.size(); ++i) {
      const size_t at = size_t(sb.positions[i]) * pitch_;
      std::copy(q + at, q + at + lanes_, samples.begin() + i * lanes_);
      errors.Note(k_.dequantize(q + at, dq + at, lanes_, step));
    }
    kept_[s].push_back({step, std::move(samples)});
  });
  return errors.status();
}

}  // namespace mcw
