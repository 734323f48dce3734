// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
#include "pipeline/gof_quantizer.h"

#include <algorithm>

#include <tbb/parallel_for.h>

namespace mcw {

int32_t RoundingFor(const Subband& s, int32_t step) {
  const int64_t num = (s.key || s.low) ? 8 : 7;
  return static_cast<int32_t>(std::min<int64_t>(step - 1, (int64_t(step) * num) / 16));
}

Status QuantizeSubband(const kernels::Kernels& k, const Subband& s, int32_t step, const int32_t* c,
                       int32_t* q, size_t lanes, size_t pitch,
                       const std::vector<uint32_t>& positions) {
  const int32_t r = RoundingFor(s, step);
  for (uint32_t p : positions)
    MCW_RETURN_IF_ERROR(k.quantize(c + size_t(p) * pitch, q + size_t(p) * pitch, lanes, step, r));
  return Status::Ok();
}

namespace {

// The plan, or an empty one with its failure noted in *errors.
ReconstructionPlan PlanOrNote(StatusOr<ReconstructionPlan> plan, FirstError* errors) {
  if (!errors->Note(plan.status())) return ReconstructionPlan();
  return std::move(plan).value();
}

}  // namespace

GofQuantizer::GofQuantizer(const CodecContext& ctx, const float* frames, const EncodedKey* next_key,
                           const Buffer& C, bool use_rdoq, EncodedGof* enc)
    : ctx_(ctx),
      frames_(frames),
      C_(C),
      enc_(*enc),
      n_(enc->data.n),
      q_(ctx.buffers, size_t(enc->data.n) * ctx.config.pitch()),
      ranges_(LaneRanges(ctx.config)),
      plan_(PlanOrNote(PlanReconstruction(ctx, enc->data,
                                          enc->data.boundary ? next_key->decoded.data() : nullptr),
                       &errors_)) {
  lane_origin_.resize(ranges_.empty() ? 0 : ranges_[0].size());
  for (size_t j = 0; j < lane_origin_.size(); ++j) lane_origin_[j] = ctx.config.grid.origin[j % 3];
  range_e_.resize(ranges_.size());
  range_m_.resize(ranges_.size());
  if (use_rdoq)
    rdoq_ = std::make_unique<RdoqQuantizer>(ctx.topo, ctx.config.predictor, ctx.kernels,
                                            enc->data.layout.subbands, C.data());
}

void GofQuantizer::Quantize(const std::vector<int32_t>& steps) { Run(&steps, false); }

void GofQuantizer::Measure() {
  if (measured_steps_.empty() || measured_steps_ != enc_.data.steps) Run(nullptr, true);
}

void GofQuantizer::Code(const std::vector<int32_t>& steps) {
  if (coded_ && coded_steps_ == steps) return;
  if (!quantized_ || enc_.data.steps != steps) Quantize(steps);
  enc_.coefficients = CoefficientCoder::JoinStreams(StreamsAt(steps));
  coded_steps_ = steps;
  coded_ = true;
}

std::vector<const std::vector<uint8_t>*> GofQuantizer::StreamsAt(
    const std::vector<int32_t>& steps) {
  const std::vector<Subband>& subbands = enc_.data.layout.subbands;
  streams_.resize(subbands.size());
  // The streams kept; a slot for each subband new at its step.
  std::vector<const std::vector<uint8_t>*> parts(subbands.size(), nullptr);
  std::vector<size_t> missing;
  for (size_t s = 0; s < subbands.size(); ++s) {
    for (const auto& [step, bytes] : streams_[s])
      if (step == steps[s]) parts[s] = &bytes;
    if (!parts[s]) {
      missing.push_back(s);
      streams_[s].emplace_back(steps[s], std::vector<uint8_t>());
    }
  }
  // Those coded from the quantized GOF, in parallel (as CoefficientCoder::Encode).
  std::vector<Status> failures(missing.size());
  tbb::parallel_for(size_t(0), missing.size(), [&](size_t i) {
    CoefficientCoder coder(ctx_.topo, ctx_.config.predictor, ctx_.kernels);
    streams_[missing[i]].back().second = coder.EncodeSubband(subbands[missing[i]], q_.get().data());
    failures[i] = coder.status();
  });
  for (size_t i = 0; i < missing.size(); ++i) {
    errors_.Note(failures[i]);
    parts[missing[i]] = &streams_[missing[i]].back().second;
  }
  return parts;
}

double GofQuantizer::MeasuredError(const std::vector<int32_t>& steps) { return Run(&steps, true); }

double GofQuantizer::CodedBits(const std::vector<int32_t>& steps) {
  Code(steps);
  return 8.0 * enc_.coefficients.size();
}

GofQuantizer::FrameSteps GofQuantizer::StepsByFrame(const std::vector<int32_t>& steps) const {
  const std::vector<Subband>& subbands = enc_.data.layout.subbands;
  FrameSteps f;
  for (size_t s = 0; s < subbands.size(); ++s) {
    const int32_t step = steps[s], rounding = RoundingFor(subbands[s], step);
    for (uint32_t p : subbands[s].positions) {
      f.positions.push_back(p);
      f.steps.push_back(step);
      f.roundings.push_back(rounding);
    }
  }
  return f;
}

double GofQuantizer::Run(const std::vector<int32_t>* steps, bool rebuild) {
  GofData& g = enc_.data;
  const std::vector<Subband>& subbands = g.layout.subbands;
  const size_t pitch = ctx_.config.pitch();
  int32_t* q = q_.get().data();
  FrameSteps f;
  if (steps) {
    g.steps = *steps;
    quantized_ = true;
    f = StepsByFrame(*steps);
  }
  // RDOQ goes by subband, over whole samples, before any range is rebuilt.
  if (steps && rdoq_) {
    std::vector<int32_t> roundings(subbands.size());
    for (size_t s = 0; s < subbands.size(); ++s)
      roundings[s] = RoundingFor(subbands[s], (*steps)[s]);
    errors_.Note(rdoq_->Quantize(*steps, roundings, q, g.coeff.data()));
  }
  tbb::parallel_for(size_t(0), ranges_.size(), [&](size_t i) {
    const LaneRange r = ranges_[i];
    if (steps && !rdoq_)
      errors_.Note(ctx_.kernels.quantize_frames(
          {r.size(), pitch, C_.data() + r.begin, q + r.begin, g.coeff.data() + r.begin,
           f.positions.size(), f.positions.data(), f.steps.data(), f.roundings.data()}));
    if (rebuild) MeasureRange(i);
  });
  if (!rebuild) return -1.0;
  double e = 0, m = 0;
  for (size_t i = 0; i < ranges_.size(); ++i) {
    e += range_e_[i];
    m = std::max(m, range_m_[i]);
  }
  enc_.error = e;
  enc_.max_error2 = m;
  measured_steps_ = g.steps;
  return e;
}

void GofQuantizer::MeasureRange(size_t i) {
  const LaneRange r = ranges_[i];
  const size_t lanes = ctx_.config.lanes();
  const size_t rp = kernels::FramePitch(r.size());
  Buffer rec = GetBuffer(&range_buffers_, size_t(n_) * rp);
  if (errors_.failed() ||
      !errors_.Note(ReconstructLanes(ctx_, enc_.data, plan_, r, rec.data(), rp))) {
    range_e_[i] = range_m_[i] = 0;  // not usable: status() says so
    PutBuffer(&range_buffers_, std::move(rec));
    return;
  }
  // Per lane the decoded float (Grid::ToFloat) minus the input, squared,
  // in a loop that vectorizes (the axis of lane j is j % 3: ranges start
  // on whole vertices); then per vertex, for the sum and the largest.
  double es[4] = {0, 0, 0, 0}, ms[4] = {0, 0, 0, 0};
  std::vector<double> sq(r.size());
  const double gs = ctx_.config.grid.step;
  for (uint32_t t = 0; t < n_; ++t) {
    const int32_t* rt = &rec[size_t(t) * rp];
    const float* ft = frames_ + size_t(t) * lanes + r.begin;
    for (size_t j = 0; j < r.size(); ++j) {
      const double d =
          double(static_cast<float>(lane_origin_[j] + double(rt[j]) * gs)) - double(ft[j]);
      sq[j] = d * d;
    }
    // Four partial sums and maxima: one chain through every vertex was a
    // twentieth of the encoder's time.
    size_t j = 0;
    for (; j + 12 <= r.size(); j += 12) {
      for (int u = 0; u < 4; ++u) {
        const double d2 = (sq[j + 3 * u] + sq[j + 3 * u + 1]) + sq[j + 3 * u + 2];
        es[u] += d2;
        ms[u] = ms[u] > d2 ? ms[u] : d2;
      }
    }
    for (; j < r.size(); j += 3) {
      const double d2 = (sq[j] + sq[j + 1]) + sq[j + 2];
      es[0] += d2;
      ms[0] = ms[0] > d2 ? ms[0] : d2;
    }
  }
  PutBuffer(&range_buffers_, std::move(rec));
  range_e_[i] = (es[0] + es[1]) + (es[2] + es[3]);
  range_m_[i] = std::max(std::max(ms[0], ms[1]), std::max(ms[2], ms[3]));
}

}  // namespace mcw
