// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
#include "pipeline/gof.h"

#include <algorithm>
#include <cstring>

#include <tbb/parallel_for.h>

#include "base/first_error.h"

namespace mcw {

// x[i] += d[i] and x[i] -= d[i], wrapping (int32 modulo 2^32, as the kernels' displacements).
void AddLanes(int32_t* x, const int32_t* d, size_t lanes) {
  for (size_t i = 0; i < lanes; ++i) x[i] = static_cast<int32_t>(uint32_t(x[i]) + uint32_t(d[i]));
}
void SubtractLanes(int32_t* x, const int32_t* d, size_t lanes) {
  for (size_t i = 0; i < lanes; ++i) x[i] = static_cast<int32_t>(uint32_t(x[i]) - uint32_t(d[i]));
}

std::vector<LaneRange> LaneRanges(const CodecConfig& cfg) {
  const size_t lanes = cfg.lanes();
  // 1536 lanes (512 vertices): a 64-frame range is 384 KiB, within a core's
  // L2 cache on the machines measured.
  constexpr size_t kRange = 1536;
  static_assert(kRange % 48 == 0);
  std::vector<LaneRange> ranges;
  for (size_t b = 0; b < lanes; b += kRange) ranges.push_back({b, std::min(lanes, b + kRange)});
  return ranges;
}

StatusOr<ReconstructionPlan> PlanReconstruction(const CodecContext& ctx, const GofData& gof,
                                                const int32_t* next_key) {
  ReconstructionPlan plan;
  if (gof.affine) {
    // Per-lane displacements, added outside the kernels (ReconstructLanes).
    if (gof.boundary && next_key) {
      plan.boundary.assign(next_key, next_key + ctx.config.lanes());
      SubtractLanes(plan.boundary.data(),
                    gof.lane_disp.data() + size_t(gof.n - 1) * ctx.config.lanes(),
                    ctx.config.lanes());
    }
    return plan;
  }
  plan.lane_index = kernels::LaneIndex(gof.label.data(), ctx.config.vertices);
  plan.displaced = std::any_of(gof.disp.begin(), gof.disp.end(), [](int32_t d) { return d != 0; });
  if (gof.boundary && next_key) {
    plan.boundary.assign(next_key, next_key + ctx.config.lanes());
    // The boundary was compensated with d_n onto this GOF's key frame.
    const int32_t* dn = gof.disp.data() + size_t(gof.n - 1) * gof.clusters * 3;
    if (plan.displaced)
      MCW_RETURN_IF_ERROR(ctx.kernels.apply_displacement(
          plan.boundary.data(), plan.lane_index.data(), dn, ctx.config.lanes(), -1));
  }
  return plan;
}

Status ReconstructLanes(const CodecContext& ctx, const GofData& gof, const ReconstructionPlan& plan,
                        LaneRange r, int32_t* out, size_t out_pitch) {
  // One batched call: the range's coefficients in, every level inverse, the
  // compensation, the frames out.
  kernels::GofArgs a =
      TransformArgs(gof.layout, out, r.size(), out_pitch,
                    plan.boundary.empty() ? nullptr : plan.boundary.data() + r.begin);
  a.src = gof.coeff.data() + r.begin;
  a.src_pitch = ctx.config.pitch();
  if (plan.displaced) {
    a.lane_index = plan.lane_index.data() + r.begin;
    a.disp = gof.disp.data();
    a.disp_stride = size_t(gof.clusters) * 3;
  }
  MCW_RETURN_IF_ERROR(ctx.kernels.inverse_gof(a));
  if (gof.affine) {
    const size_t lanes = ctx.config.lanes();
    for (uint32_t t = 1; t < gof.n; ++t)
      AddLanes(out + size_t(t) * out_pitch, gof.lane_disp.data() + size_t(t - 1) * lanes + r.begin,
               r.size());
  }
  return Status::Ok();
}

Status ReconstructGof(const CodecContext& ctx, const GofData& gof, const int32_t* next_key,
                      int32_t* out) {
  MCW_ASSIGN_OR_RETURN(const ReconstructionPlan plan, PlanReconstruction(ctx, gof, next_key));
  const std::vector<LaneRange> ranges = LaneRanges(ctx.config);
  const size_t pitch = ctx.config.pitch();
  FirstError errors;
  tbb::parallel_for(size_t(0), ranges.size(), [&](size_t i) {
    if (!errors.failed())
      errors.Note(ReconstructLanes(ctx, gof, plan, ranges[i], out + ranges[i].begin, pitch));
  });
  return errors.status();
}

void PackFrames(int32_t* data, uint32_t n, size_t lanes, size_t pitch) {
  // Frame t moves down from t * pitch to t * lanes (<=): in increasing t, a
  // move never overwrites a frame still to be moved.
  for (uint32_t t = 1; t < n; ++t)
    std::memmove(data + size_t(t) * lanes, data + size_t(t) * pitch, lanes * sizeof(int32_t));
}

void PartSizes::AddGof(const GofInfo& gof) {
  key_frames += gof.key;
  labels += gof.labels;
  displacements += gof.displacements;
  coefficients += gof.coefficients;
  corrections += gof.corrections;
  gof_overhead +=
      gof.bytes - gof.key - gof.labels - gof.displacements - gof.coefficients - gof.corrections;
}

}  // namespace mcw
