// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Mesh topology derived from the faces, shared by encoder and decoder: the
// 1-ring of every vertex, a deterministic traversal order, and for each
// vertex the already-traversed neighbours and parallelograms that spatial
// prediction may use (the decoder has decoded exactly those).
#pragma once

#include <cstdint>
#include <vector>

#include "io/io.h"

namespace mcw {

struct Topology {
  uint32_t V = 0;
  // 1-ring (sorted, no duplicates), CSR.
  std::vector<uint32_t> ring_offsets, ring;
  // Traversal: breadth-first over each connected component, starting at its
  // lowest-numbered vertex, neighbours in increasing order.
  std::vector<uint32_t> order;      // order[i] = vertex visited i-th
  std::vector<uint32_t> rank;       // rank[v] = position of v in order
  std::vector<uint32_t> component;  // component id per vertex (in order of discovery)
  uint32_t components = 0;
  // Neighbours of v visited before v (CSR by vertex).
  std::vector<uint32_t> prior_offsets, prior;
  // Parallelograms for v: triples (a, b, c), all visited before v, with
  // triangles (v, a, b) and (a, b, c) sharing edge ab: pred = a + b - c.
  std::vector<uint32_t> para_offsets, para;  // para holds 3 entries per parallelogram

  uint32_t ring_size(uint32_t v) const { return ring_offsets[v + 1] - ring_offsets[v]; }
};

Topology BuildTopology(const Mesh& mesh);

}  // namespace mcw
