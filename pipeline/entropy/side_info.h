// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Lossless coding of the per-GOF side information: cluster labels and the
// clusters' displacement vectors.
#pragma once

#include <cstdint>
#include <vector>

#include "base/status.h"
#include "pipeline/model/topology.h"

namespace mcw {

// Labels must be numbered by first appearance in topo.order (as
// ClusterVertices returns them). Each vertex is coded as "same label as the
// most common among its traversed neighbours", else "a new cluster", else the
// label explicitly; with canonical numbering a new cluster is always the next
// number, so region-grown clusters cost a fraction of a bit per vertex.
std::vector<uint8_t> EncodeLabels(const Topology& topo, const std::vector<uint32_t>& label,
                                  uint32_t clusters);
Status DecodeLabels(const Topology& topo, const uint8_t* data, size_t size, uint32_t clusters,
                    std::vector<uint32_t>* label);

// disp holds frames x clusters x 3 integers (multiples of nothing: already
// divided by the displacement step), frame 0 being the first compensated
// frame. Coded per cluster along time with a second-order predictor
// (2 d_{t-1} - d_{t-2}), which follows smooth motion. kInvalidArgument when
// a value lies beyond [INT32_MIN / 2, INT32_MAX / 2] or its residual beyond
// an int32 (the decoder would give other values).
StatusOr<std::vector<uint8_t>> EncodeDisplacements(const std::vector<int32_t>& disp,
                                                   uint32_t frames, uint32_t clusters);
Status DecodeDisplacements(const uint8_t* data, size_t size, uint32_t frames, uint32_t clusters,
                           std::vector<int32_t>* disp);

}  // namespace mcw
