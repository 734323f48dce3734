// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
#include "pipeline/model/grid.h"

#include <algorithm>
#include <vector>

#include <tbb/parallel_for.h>

namespace mcw {

Status ScanSequence(FrameReader& reader, SequenceStats* stats) {
  const uint32_t V = reader.vertex_count(), F = reader.frame_count();
  stats->vertices = V;
  stats->frames = F;
  const uint32_t chunk =
      std::max<uint32_t>(1, std::min<uint32_t>(64, (1u << 24) / std::max<uint32_t>(1, V * 3)));
  std::vector<float> buf(size_t(chunk) * V * 3);
  // Each frame's sums in parallel (the scan precedes all GOF work: serial, it
  // left the other cores idle), folded in frame order: the same result
  // whatever the threads.
  struct FrameStats {
    double lo[3], hi[3], max_abs, kg;
  };
  std::vector<FrameStats> fs(chunk);
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  double max_abs = 0, kg_denominator = 0;
  for (uint32_t f0 = 0; f0 < F; f0 += chunk) {
    const uint32_t n = std::min(chunk, F - f0);
    MCW_RETURN_IF_ERROR(reader.ReadFrames(f0, n, buf.data()));
    tbb::parallel_for(uint32_t(0), n, [&](uint32_t f) {
      const float* p = buf.data() + size_t(f) * V * 3;
      FrameStats st = {{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}, 0, 0};
      double sum[3] = {0, 0, 0}, sq = 0;
      for (uint32_t v = 0; v < V; ++v) {
        for (int c = 0; c < 3; ++c) {
          const double x = p[3 * v + c];
          sum[c] += x;
          sq += x * x;
          st.lo[c] = std::min(st.lo[c], x);
          st.hi[c] = std::max(st.hi[c], x);
          st.max_abs = std::max(st.max_abs, std::abs(x));
        }
      }
      // sum ||v - c||^2 = sum ||v||^2 - V ||c||^2
      double csq = 0;
      for (int c = 0; c < 3; ++c) csq += (sum[c] / V) * (sum[c] / V);
      st.kg = std::max(0.0, sq - V * csq);
      fs[f] = st;
    });
    for (uint32_t f = 0; f < n; ++f) {
      for (int c = 0; c < 3; ++c) {
        lo[c] = std::min(lo[c], fs[f].lo[c]);
        hi[c] = std::max(hi[c], fs[f].hi[c]);
      }
      max_abs = std::max(max_abs, fs[f].max_abs);
      kg_denominator += fs[f].kg;
    }
  }
  for (int c = 0; c < 3; ++c) {
    stats->lo[c] = lo[c];
    stats->hi[c] = hi[c];
  }
  stats->max_abs = max_abs;
  stats->kg_denominator = kg_denominator;
  return Status::Ok();
}

void Grid::ToInts(const float* x, int32_t* out, size_t lanes) const {
  // 48 lanes (16 vertices) at a time against their axes' origins: a loop
  // that vectorizes, where ToInt per lane (its axis i % 3) did not.
  double o[48];
  for (int j = 0; j < 48; ++j) o[j] = origin[j % 3];
  for (size_t b = 0; b < lanes; b += 48) {
    const size_t w = std::min<size_t>(48, lanes - b);
    for (size_t j = 0; j < w; ++j) out[b + j] = ToIntFrom(x[b + j], o[j]);
  }
}

Grid ChooseGrid(const SequenceStats& stats, TargetKind target, double value,
                double* per_coordinate_rms, int bpvf_grid_bits) {
  Grid g;
  for (int c = 0; c < 3; ++c) g.origin[c] = 0.5 * (stats.lo[c] + stats.hi[c]);
  double extent = 0;
  for (int c = 0; c < 3; ++c) extent = std::max(extent, stats.hi[c] - stats.lo[c]);
  if (!(extent > 0)) extent = std::max(1.0, stats.max_abs);
  // Finest useful grid: 2^24 steps across the box, float32's own resolution.
  const double finest = std::ldexp(extent, -kFinestGridBits);
  *per_coordinate_rms = 0;
  switch (target) {
    case TargetKind::kKg: {
      const double n = 3.0 * stats.vertices * stats.frames;
      const double rms = value / 100.0 * std::sqrt(stats.kg_denominator / std::max(1.0, n));
      *per_coordinate_rms = rms;
      // Grid rounding adds step^2 / 12 per coordinate: with step = rms / 8
      // that is 0.13% of the budget. A short set's error is mostly its key
      // frame's, whose step (about 3.5 rms) is a whole number of grid steps:
      // at rms / 8 one step more or less moves its error by 7 % or more, as
      // much as the 5 % window under a KG target allows (10 % of the squared
      // error), so its grid is 4x finer. Only for tiny sets (kTinySetFrames).
      g.step = stats.frames < kTinySetFrames ? rms / 32 : rms / 8;
      break;
    }
    case TargetKind::kMaxError:
      *per_coordinate_rms = value / std::sqrt(3.0);
      g.step = value / 8;
      break;
    case TargetKind::kBpvf:
      g.step = std::ldexp(extent, -std::clamp(bpvf_grid_bits, 1, kFinestGridBits));
      break;
    case TargetKind::kLossless: {
      // The float grid: ulp of the largest magnitude, origin 0, so that every
      // grid point is an exact float and |q| < 2^24 (see lossless.h).
      int e = 0;
      std::frexp(stats.max_abs, &e);  // max_abs < 2^e
      for (int c = 0; c < 3; ++c) g.origin[c] = 0;
      g.step = stats.max_abs > 0 ? std::ldexp(1.0, e - 24) : 1.0;
      return g;
    }
  }
  if (!(g.step > finest)) g.step = finest;
  return g;
}

}  // namespace mcw
