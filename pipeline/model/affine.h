// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Blended affine compensation (format version 2, docs/format.md 6.8).
//
// Per cluster k and compensated frame t, an affine motion from the GOF's
// decoded key frame: x -> x + b_k + L_k (x - c_k), c_k the cluster's centre
// in the key frame, L_k a 3x3 matrix (the motion's linear part minus the
// identity). Each vertex blends the motions of its own cluster and of up to
// three clusters within `radius` hops of it on the mesh, with integer
// weights radius + 1 - hops: the decoder derives them from the connectivity
// and the labels alone, and a vertex on a cluster border moves about half
// with each side, so the residual the wavelet codes has no seams.
//
// Everything the decoder computes here is integer arithmetic (int64), so
// every backend and platform rebuilds the same displacements.
#pragma once

#include <cstdint>
#include <vector>

#include "base/status.h"
#include "pipeline/model/topology.h"

namespace mcw {

constexpr uint32_t kMaxBlendRadius = 7;        // hops
constexpr uint32_t kMaxBlendClusters = 4;      // clusters blended per vertex (its own first)
constexpr uint32_t kMaxAffineShift = 24;       // linear parts in units of 2^-shift
constexpr int32_t kMaxAffineLinear = 1 << 22;  // |linear part| in those units
constexpr int32_t kAffineParams = 12;          // per cluster and frame: L row-major (9), then b (3)

// What the blend of a GOF needs besides the parameters: per vertex its
// clusters and weights (CSR), and the clusters' centres (grid units).
struct BlendSetup {
  uint32_t clusters = 0, radius = 0;
  std::vector<uint32_t> offsets;  // V + 1
  std::vector<uint32_t> cluster;  // per entry
  std::vector<int32_t> weight;    // per entry, 1 .. radius + 1
  std::vector<int64_t> total;     // per vertex, the sum of its weights
  std::vector<int32_t> center;    // clusters x 3
  std::vector<int64_t> offset;    // per entry x 3: the vertex's key position minus the centre
};

// `key`: the GOF's decoded key frame (3V grid ints); labels in 0 .. clusters-1.
BlendSetup MakeBlendSetup(const Topology& topo, const std::vector<uint32_t>& label,
                          uint32_t clusters, uint32_t radius, const int32_t* key);

// Per-lane displacements (3V, grid units) of one frame from its parameters
// (clusters x 12: L in units of 2^-shift, b in units of disp_step), about
// the key frame given to MakeBlendSetup (setup.offset). False if a
// displacement falls outside -2^30 .. 2^30 (corrupt data).
bool BlendedDisplacement(const BlendSetup& setup, const int32_t* params, int32_t disp_step,
                         uint32_t shift, int32_t* out);

// Parameters frames x clusters x 12, coded per cluster and parameter along
// time with the displacements' second-order predictor (2 p_{t-1} - p_{t-2},
// the key frame's motion being 0), one adaptive model per parameter index.
std::vector<uint8_t> EncodeAffineParams(const std::vector<int32_t>& params, uint32_t frames,
                                        uint32_t clusters);
Status DecodeAffineParams(const uint8_t* data, size_t size, uint32_t frames, uint32_t clusters,
                          std::vector<int32_t>* params);

// Encoder: the parameters (quantized) of every compensated frame that
// minimise the squared error of the blended prediction of `targets` (nd
// frames of 3V grid ints, `pitch` apart, frame t - 1 at index t - 1) from
// the key frame, all clusters fitted jointly (one sparse least-squares
// system per GOF, shared by the three axes and all frames).
struct AffineFit {
  uint32_t shift = 0;
  std::vector<int32_t> params;  // nd x clusters x 12
};
AffineFit FitBlendedAffine(const BlendSetup& setup, const int32_t* key,
                           const std::vector<const int32_t*>& targets, int32_t disp_step);

// The same fit in two steps, so that one least-squares solution serves
// several precisions: SolveBlendedAffine does not depend on the
// displacement step, and QuantizeBlendedAffine(SolveBlendedAffine(...),
// step) equals FitBlendedAffine(..., step) exactly.
struct AffineSolution {
  uint32_t clusters = 0, frames = 0;
  double rms = 1;             // of the key positions about their centres, grid units
  std::vector<double> theta;  // clusters x 4 rows, 3 x frames columns, column-major
};
AffineSolution SolveBlendedAffine(const BlendSetup& setup, const int32_t* key,
                                  const std::vector<const int32_t*>& targets);
AffineFit QuantizeBlendedAffine(const AffineSolution& solution, int32_t disp_step);

}  // namespace mcw
