// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The ordered writer of one encoded file (see enc_writer.h).
#include "pipeline/enc_writer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace mcw {
namespace {

// How far a --bpvf result may land from its target without a warning.
constexpr double kBpvfTolerance = 0.05;

}  // namespace

Status FileWriter::Begin() {
  const CodecConfig& cfg = plan_.header.config;
  st_.vertices = cfg.vertices;
  st_.frames = cfg.frames;
  st_.gofs = cfg.gof_count();
  st_.sizes.header = plan_.header_size;
  st_.sizes.connectivity = plan_.connectivity_size;
  st_.sizes.attributes = plan_.attributes_size;
  st_.warnings = plan_.warnings;
  return job_.sink->Write(plan_.head_bytes.data(), plan_.head_bytes.size());
}

Status FileWriter::Add(uint32_t g, const GofOutput& o) {
  const CodecConfig& cfg = plan_.header.config;
  index_.push_back({job_.sink->written(), cfg.gof_first(g), cfg.gof_frames(g)});
  MCW_RETURN_IF_ERROR(job_.sink->Write(o.chunk.data(), o.chunk.size()));
  st_.sizes.AddGof(o.info);
  exact_error_ += o.error;
  max_err2_ = std::max(max_err2_, o.max_error2);
  clusters_ += o.info.clusters;
  st_.refine_seconds += o.refine_seconds;
  if (job_.options.progress) {
    Progress pr;
    pr.gofs_done = g + 1;
    pr.gofs_total = cfg.gof_count();
    pr.vertex_frames_done = uint64_t(cfg.gof_first(g) + cfg.gof_frames(g)) * cfg.vertices;
    pr.seconds = Now() - plan_.t_start;
    job_.options.progress(pr);
  }
  return Status::Ok();
}

Status FileWriter::Finish() {
  std::vector<uint8_t> tail;
  const uint64_t index_at = job_.sink->written();
  AppendChunk(&tail, kChunkIndex, SerializeIndex(index_));
  const std::vector<uint8_t> footer = MakeFooter(index_at);
  tail.insert(tail.end(), footer.begin(), footer.end());
  MCW_RETURN_IF_ERROR(job_.sink->Write(tail.data(), tail.size()));
  st_.sizes.index = tail.size();
  st_.sizes.total = job_.sink->written();
  const double vf = double(st_.vertices) * st_.frames;
  st_.bpvf_total = 8.0 * st_.sizes.total / vf;
  st_.bpvf_geometry = 8.0 * st_.sizes.geometry() / vf;
  WarnOfAMissedRate();
  st_.kg_percent = plan_.stats.kg_denominator > 0
                       ? 100.0 * std::sqrt(exact_error_ / plan_.stats.kg_denominator)
                       : 0;
  st_.max_error = std::sqrt(max_err2_);
  st_.mean_clusters = double(clusters_) / st_.gofs;
  st_.seconds = Now() - plan_.t_start;
  job_.stats = st_;
  return Status::Ok();
}

void FileWriter::WarnOfAMissedRate() {
  const CodecConfig& c = plan_.header.config;
  if (c.target != TargetKind::kBpvf || !(c.target_value > 0) || plan_.rate_out_of_reach) return;
  const double off = st_.bpvf_total / c.target_value - 1;
  if (std::abs(off) <= kBpvfTolerance) return;
  char buf[256];
  std::snprintf(buf, sizeof buf,
                off < 0 ? "target_value %g reached %.3g bpvf (%.0f %% under the target)"
                        : "target_value %g reached %.3g bpvf (%.0f %% over the target)",
                c.target_value, st_.bpvf_total, 100 * std::abs(off));
  st_.warnings.push_back(buf);
}

}  // namespace mcw
