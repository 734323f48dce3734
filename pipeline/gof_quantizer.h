// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The quantization stage of a GOF's encode: the deadzone quantizer of a
// subband, and the state that quantizes a whole GOF at a set of steps,
// rebuilds it as the decoder will and measures its error, or entropy-codes
// it. The rate control (pipeline/rate/closed_loop.h) drives it through
// StepsTrial. Internal to the encoder.
#pragma once

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "pipeline/entropy/coefficients.h"
#include "base/first_error.h"
#include "pipeline/gof.h"
#include "pipeline/rate/closed_loop.h"
#include "pipeline/rate/rdoq.h"

namespace mcw {

// Rounding offset of the deadzone quantizer, in 1/16 of the step: plain
// rounding for the key frame and low band, a slight deadzone for the details
// (7/16, measured best of 4..8/16 on all six development sequences: with
// spatial prediction, a wider deadzone costs more error than it saves bits).
int32_t RoundingFor(const Subband& s, int32_t step);

// The samples `positions` of subband s quantized at `step`: c and q hold
// frames `pitch` apart, `lanes` each.
Status QuantizeSubband(const kernels::Kernels& k, const Subband& s, int32_t step, const int32_t* c,
                       int32_t* q, size_t lanes, size_t pitch,
                       const std::vector<uint32_t>& positions);

// One GOF quantized at a set of steps per subband. `enc` is the GOF being
// coded, its variant adopted (enc->data's layout, clusters, displacements
// and, for an affine GOF, lane_disp set; enc->data.coeff holds the key
// frame at sample 0); `C` the variant's lifted coefficients, n frames
// pitch() apart. Both must outlive the quantizer. It writes
// enc->data.steps, the other samples of enc->data.coeff (the dequantized
// coefficients, what the decoder will have), enc->error and
// enc->max_error2 (when it measures) and enc->coefficients (when it codes).
// With `use_rdoq`, quantizing goes through RDOQ (rdoq.h).
//
// Quantizing, rebuilding and measuring go by lane ranges in parallel (see
// LaneRanges): each range is quantized, rebuilt and measured while it is in
// cache; the partial sums are added in range order, the same whatever the
// threads. The error is the squared error (input units^2) of the decoded
// GOF, exact, since both lifting ends are the decoder's own key frames.
class GofQuantizer final : public StepsTrial {
 public:
  GofQuantizer(const CodecContext& ctx, const float* frames, const EncodedKey* next_key,
               const Buffer& C, bool use_rdoq, EncodedGof* enc);

  // The GOF quantized at `steps` (one per subband), not rebuilt.
  void Quantize(const std::vector<int32_t>& steps);
  // The error of what was quantized last, measured unless it was already.
  void Measure();
  // enc->coefficients: the GOF coded at `steps`, quantized first unless it
  // is at them already; nothing is done if they were the last coded. Each
  // subband's stream is kept per step it was coded at, so a later Code
  // codes only the subbands whose step is new (the bytes are the same).
  void Code(const std::vector<int32_t>& steps);
  // The steps enc->coefficients holds (empty before any Code).
  const std::vector<int32_t>& coded_steps() const { return coded_steps_; }
  // OK, or the kernels' first failure in any step so far (kUnavailable):
  // then enc's coefficients and error are not usable.
  Status status() const { return errors_.status(); }

  // StepsTrial: quantized at `steps`, rebuilt and measured; the squared error.
  double MeasuredError(const std::vector<int32_t>& steps) override;
  // StepsTrial: coded at `steps` (Code); the coefficients' bits.
  double CodedBits(const std::vector<int32_t>& steps) override;

 private:
  // Each subband's samples with their step and rounding, in subband order:
  // one batched quantize call per range.
  struct FrameSteps {
    std::vector<uint32_t> positions;
    std::vector<int32_t> steps, roundings;
  };
  FrameSteps StepsByFrame(const std::vector<int32_t>& steps) const;
  // Quantizes at `steps` first (null: rebuilds enc->data.coeff as it is);
  // with `rebuild`, rebuilds and measures (sets enc->error and
  // enc->max_error2, returns the error), else returns -1.
  double Run(const std::vector<int32_t>* steps, bool rebuild);
  // Each subband's stream at `steps` (quantized there): those kept in
  // streams_, the others coded and kept.
  std::vector<const std::vector<uint8_t>*> StreamsAt(const std::vector<int32_t>& steps);
  // Range i rebuilt and measured: its squared error and largest squared
  // vertex distance into range_e_[i] and range_m_[i].
  void MeasureRange(size_t i);

  const CodecContext& ctx_;
  const float* frames_;
  const Buffer& C_;
  EncodedGof& enc_;
  const uint32_t n_;
  ScopedBuffer q_;  // the quantized GOF (only the subbands' positions are written)
  std::vector<LaneRange> ranges_;
  FirstError errors_;  // before plan_, which may note one
  ReconstructionPlan plan_;
  Pool<Buffer> range_buffers_;       // a range's reconstruction, one per range at work
  std::vector<double> lane_origin_;  // the grid origin of each lane of a range
  std::vector<double> range_e_, range_m_;
  std::unique_ptr<RdoqQuantizer> rdoq_;
  // Per subband, its streams coded so far, by step.
  std::vector<std::vector<std::pair<int32_t, std::vector<uint8_t>>>> streams_;
  bool quantized_ = false, coded_ = false;
  std::vector<int32_t> coded_steps_;     // the steps enc->coefficients holds
  std::vector<int32_t> measured_steps_;  // the steps enc->error was measured at
};

}  // namespace mcw
