// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Distortion metrics between an original and a decoded sequence.
//
//   KG (Karni & Gotsman 2004):  100 ||A - A'||_F / ||A - E(A)||_F, E(A) the
//                                per-frame centroid repeated at every vertex.
//   RMSE: per coordinate; PSNR = 20 log10(bbox diagonal / RMSE).
//   Max error: largest vertex distance, also relative to the bbox diagonal
//                                (of the original, over all frames).
//   STED (Vasa & Skala 2011), coordinates divided by frame 0's bbox diagonal:
//     spatial  STED_s: for every vertex and frame, the relative edge-length
//       differences ed = (l' - l) / l of the edges at the vertex (1-ring
//       window), their standard deviation weighted by l; averaged over
//       vertices and frames.
//     temporal STED_t: for every vertex and pair of consecutive frames, the
//       space-time edge of length sqrt(|v(f+1) - v(f)|^2 + dt^2), dt = 1/30 of
//       the unit; the RMS of its relative length difference.
// Frames are streamed, two at a time for the temporal term.
#include <algorithm>
#include <cmath>
#include <vector>

#include "pipeline/mcw.h"
#include "pipeline/model/topology.h"

namespace mcw {

namespace {

// STED_t's time step between frames: 1/30 of the unit (frame 0's diagonal).
constexpr double kStedFrameTime = 1.0 / 30;

// The distortion terms summed frame by frame: the squared error, the KG
// denominator, the largest vertex distance and the bounding box.
struct ErrorSums {
  double err2 = 0, den = 0, max_d2 = 0;
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};

  // One frame: `a` the original's V x 3 floats, `b` the decoded ones.
  void AddFrame(const float* a, const float* b, uint32_t V) {
    double sum[3] = {0, 0, 0}, sq = 0;
    for (uint32_t v = 0; v < V; ++v) {
      double d2 = 0;
      for (int c = 0; c < 3; ++c) {
        const double x = a[3 * v + c], d = double(b[3 * v + c]) - x;
        d2 += d * d;
        sum[c] += x;
        sq += x * x;
        lo[c] = std::min(lo[c], x);
        hi[c] = std::max(hi[c], x);
      }
      err2 += d2;
      max_d2 = std::max(max_d2, d2);
    }
    double csq = 0;
    for (int c = 0; c < 3; ++c) csq += (sum[c] / V) * (sum[c] / V);
    den += std::max(0.0, sq - V * csq);
  }

  // The squared diagonal of the box of the frames so far.
  double Diagonal2() const {
    double diag2 = 0;
    for (int c = 0; c < 3; ++c) diag2 += (hi[c] - lo[c]) * (hi[c] - lo[c]);
    return diag2;
  }
};

// The STED terms summed frame by frame, coordinates times `scale` (one over
// frame 0's box diagonal).
struct StedSums {
  double s_sum = 0, t_sum = 0;
  uint64_t s_n = 0, t_n = 0;

  // Spatial: each vertex's l-weighted deviation of the relative edge-length
  // differences over its 1-ring, in frame `a` (original) against `b`.
  void AddSpatial(const Topology& topo, const float* a, const float* b, uint32_t V, double scale) {
    for (uint32_t v = 0; v < V; ++v) {
      double wsum = 0, wm = 0, wm2 = 0;
      for (uint32_t k = topo.ring_offsets[v]; k < topo.ring_offsets[v + 1]; ++k) {
        const uint32_t u = topo.ring[k];
        double l = 0, l2 = 0;
        for (int c = 0; c < 3; ++c) {
          const double d = (double(a[3 * v + c]) - a[3 * u + c]) * scale;
          const double e = (double(b[3 * v + c]) - b[3 * u + c]) * scale;
          l += d * d;
          l2 += e * e;
        }
        l = std::sqrt(l);
        l2 = std::sqrt(l2);
        if (!(l > 0)) continue;
        const double ed = (l2 - l) / l;
        wsum += l;
        wm += l * ed;
        wm2 += l * ed * ed;
      }
      if (wsum > 0) {
        const double mean = wm / wsum;
        s_sum += std::sqrt(std::max(0.0, wm2 / wsum - mean * mean));
        ++s_n;
      }
    }
  }

  // Temporal: each vertex's space-time edge from the previous frame (`pa`,
  // `pb`) to this one (`a`, `b`), dt apart.
  void AddTemporal(const float* a, const float* b, const float* pa, const float* pb, uint32_t V,
                   double scale, double dt) {
    for (uint32_t v = 0; v < V; ++v) {
      double l = dt * dt, l2 = dt * dt;
      for (int c = 0; c < 3; ++c) {
        const double d = (double(a[3 * v + c]) - pa[3 * v + c]) * scale;
        const double e = (double(b[3 * v + c]) - pb[3 * v + c]) * scale;
        l += d * d;
        l2 += e * e;
      }
      const double r = (std::sqrt(l2) - std::sqrt(l)) / std::sqrt(l);
      t_sum += r * r;
      ++t_n;
    }
  }
};

Status CheckSameShape(const FrameReader& original, const FrameReader& decoded) {
  const uint32_t V = original.vertex_count(), F = original.frame_count();
  if (decoded.vertex_count() == V && decoded.frame_count() == F) return Status::Ok();
  return BadInputError(decoded.path() + ": " + std::to_string(decoded.frame_count()) +
                       " frames x " + std::to_string(decoded.vertex_count()) + " vertices, but " +
                       original.path() + " has " + std::to_string(F) + " x " + std::to_string(V));
}

// The metrics from the sums over every frame of V vertices.
Metrics Summarise(const ErrorSums& e, const StedSums& sted, uint32_t V, uint32_t F) {
  Metrics out;
  out.vertices = V;
  out.frames = F;
  out.bbox_diagonal = std::sqrt(e.Diagonal2());
  out.kg_percent = e.den > 0 ? 100.0 * std::sqrt(e.err2 / e.den) : (e.err2 > 0 ? INFINITY : 0.0);
  out.max_error = std::sqrt(e.max_d2);
  out.max_error_relative = out.bbox_diagonal > 0 ? out.max_error / out.bbox_diagonal : 0;
  out.rmse = std::sqrt(e.err2 / (3.0 * V * F));
  out.psnr_db = out.rmse > 0 ? 20.0 * std::log10(out.bbox_diagonal / out.rmse) : INFINITY;
  out.rmse_vertex = std::sqrt(e.err2 / (double(V) * F));
  out.psnr_vertex_db =
      out.rmse_vertex > 0 ? 20.0 * std::log10(out.bbox_diagonal / out.rmse_vertex) : INFINITY;
  out.sted_s = sted.s_n ? sted.s_sum / sted.s_n : 0;
  out.sted_t = sted.t_n ? std::sqrt(sted.t_sum / sted.t_n) : 0;
  return out;
}

}  // namespace

StatusOr<Metrics> Evaluate(FrameReader& original, FrameReader& decoded, const Mesh* mesh) {
  MCW_RETURN_IF_ERROR(CheckSameShape(original, decoded));
  const uint32_t V = original.vertex_count(), F = original.frame_count();
  const Mesh* m = mesh ? mesh
                       : (original.has_mesh() ? &original.mesh()
                                              : (decoded.has_mesh() ? &decoded.mesh() : nullptr));
  Topology topo;
  if (m) topo = BuildTopology(*m);
  const size_t lanes = size_t(V) * 3;
  std::vector<float> a(lanes), b(lanes), pa(lanes), pb(lanes);  // this frame, the previous one
  ErrorSums error;
  StedSums sted;
  double scale = 1;
  for (uint32_t f = 0; f < F; ++f) {
    MCW_RETURN_IF_ERROR(original.ReadFrames(f, 1, a.data()));
    MCW_RETURN_IF_ERROR(decoded.ReadFrames(f, 1, b.data()));
    error.AddFrame(a.data(), b.data(), V);
    if (f == 0) {
      const double diag2 = error.Diagonal2();
      scale = diag2 > 0 ? 1.0 / std::sqrt(diag2) : 1.0;
    }
    if (m) sted.AddSpatial(topo, a.data(), b.data(), V, scale);
    if (f > 0) sted.AddTemporal(a.data(), b.data(), pa.data(), pb.data(), V, scale, kStedFrameTime);
    std::swap(a, pa);
    std::swap(b, pb);
  }
  return Summarise(error, sted, V, F);
}

}  // namespace mcw
