// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
#include "pipeline/model/topology.h"

#include <algorithm>
#include <array>

#include <tbb/parallel_invoke.h>

namespace mcw {

namespace {

// Counting sort into CSR: the values `each` yields with their keys
// (0 <= key < keys), grouped by key in the order they came. `each(fn)`
// calls fn(key, value) for every pair, the same pairs both times it runs.
// (General sorts of these lists took most of the decoder's set-up.)
template <class Each>
void Bucket(size_t keys, Each each, std::vector<uint32_t>* offsets, std::vector<uint32_t>* values) {
  offsets->assign(keys + 1, 0);
  each([&](uint32_t key, uint32_t) { ++(*offsets)[key + 1]; });
  for (size_t k = 0; k < keys; ++k) (*offsets)[k + 1] += (*offsets)[k];
  values->resize(offsets->back());
  std::vector<uint32_t> fill(offsets->begin(), offsets->end() - 1);
  each([&](uint32_t key, uint32_t value) { (*values)[fill[key]++] = value; });
}

// Each bucket of a CSR list (values < offsets.size() - 1) sorted and without
// repeats, in place. The repeats go first (last[u] == k: u is in bucket k
// already; an edge comes from each of its faces), which halves what is sorted.
void SortUniqueBuckets(std::vector<uint32_t>* offsets, std::vector<uint32_t>* values) {
  const size_t keys = offsets->size() - 1;
  std::vector<uint32_t> last(keys, UINT32_MAX);
  uint32_t* o = offsets->data();
  uint32_t* val = values->data();
  uint32_t out = 0, from = o[0];
  for (size_t k = 0; k < keys; ++k) {
    const uint32_t begin = out, to = o[k + 1];
    for (uint32_t i = from; i < to; ++i) {
      const uint32_t u = val[i];
      if (last[u] == k) continue;
      last[u] = uint32_t(k);
      val[out++] = u;
    }
    std::sort(val + begin, val + out);
    o[k] = begin;
    from = to;
  }
  o[keys] = out;
  values->resize(out);
}

// Rings, traversal and traversed neighbours.
void BuildRings(const Mesh& mesh, Topology& t) {
  const uint32_t V = mesh.vertex_count;
  // Edges of every polygon (consecutive corners), both ways, bucketed by
  // their first vertex; then each bucket sorted and deduplicated.
  std::vector<uint32_t> start, all;
  Bucket(
      V,
      [&](auto&& fn) {
        for (size_t f = 0; f < mesh.face_count(); ++f) {
          const uint32_t* c = mesh.face(f);
          const uint32_t n = mesh.face_size(f);
          for (uint32_t k = 0; k < n; ++k) {
            const uint32_t a = c[k], b = c[k + 1 < n ? k + 1 : 0];
            if (a == b) continue;
            fn(a, b);
            fn(b, a);
          }
        }
      },
      &start, &all);
  SortUniqueBuckets(&start, &all);
  t.ring_offsets = std::move(start);
  t.ring = std::move(all);

  // Breadth-first traversal per component.
  t.rank.assign(V, UINT32_MAX);
  t.component.assign(V, 0);
  t.order.reserve(V);
  for (uint32_t s = 0; s < V; ++s) {
    if (t.rank[s] != UINT32_MAX) continue;
    const uint32_t comp = t.components++;
    size_t head = t.order.size();
    t.rank[s] = static_cast<uint32_t>(t.order.size());
    t.order.push_back(s);
    t.component[s] = comp;
    while (head < t.order.size()) {
      const uint32_t v = t.order[head++];
      for (uint32_t k = t.ring_offsets[v]; k < t.ring_offsets[v + 1]; ++k) {
        const uint32_t u = t.ring[k];
        if (t.rank[u] != UINT32_MAX) continue;
        t.rank[u] = static_cast<uint32_t>(t.order.size());
        t.order.push_back(u);
        t.component[u] = comp;
      }
    }
  }

  // Neighbours traversed before each vertex.
  t.prior_offsets.assign(V + 1, 0);
  for (uint32_t v = 0; v < V; ++v) {
    uint32_t count = 0;
    for (uint32_t k = t.ring_offsets[v]; k < t.ring_offsets[v + 1]; ++k)
      count += t.rank[t.ring[k]] < t.rank[v];
    t.prior_offsets[v + 1] = t.prior_offsets[v] + count;
  }
  t.prior.resize(t.prior_offsets[V]);
  for (uint32_t v = 0; v < V; ++v) {
    uint32_t o = t.prior_offsets[v];
    for (uint32_t k = t.ring_offsets[v]; k < t.ring_offsets[v + 1]; ++k)
      if (t.rank[t.ring[k]] < t.rank[v]) t.prior[o++] = t.ring[k];
  }
}

// For the parallelograms: triangles (fans of polygons) and the corners
// opposite each of their edges in triangle order, bucketed by edge (hash
// maps and a sort of the corner list both cost more than the rest of the
// topology).
struct OppositeCorners {
  std::vector<std::array<uint32_t, 3>> tris;
  std::vector<uint32_t> tri_edges;  // per corner: the opposite edge's number (UINT32_MAX: none)
  std::vector<uint32_t> corner_start, corners;  // per edge number: the corners opposite it
};

OppositeCorners FindOppositeCorners(const Mesh& mesh) {
  const uint32_t V = mesh.vertex_count;
  OppositeCorners oc;
  auto& tris = oc.tris;
  tris.reserve(mesh.face_vertices.size());
  for (size_t f = 0; f < mesh.face_count(); ++f) {
    const uint32_t* c = mesh.face(f);
    for (uint32_t k = 1; k + 1 < mesh.face_size(f); ++k) tris.push_back({c[0], c[k], c[k + 1]});
  }
  // Triangle edges (the ring's, plus the fan diagonals of polygons) as
  // lists per lower vertex, sorted, each once; an edge's number is its place
  // there.
  std::vector<uint32_t> tri_start, tri_adj;
  Bucket(
      V,
      [&](auto&& fn) {
        for (auto& tri : tris)
          for (int k = 0; k < 3; ++k) {
            const uint32_t a = tri[(k + 1) % 3], b = tri[(k + 2) % 3];
            if (a != b) fn(std::min(a, b), std::max(a, b));
          }
      },
      &tri_start, &tri_adj);
  SortUniqueBuckets(&tri_start, &tri_adj);
  // The edge opposite each corner (none for a degenerate one, a == b: those
  // are skipped below too), and the corners opposite each edge in triangle order.
  auto& tri_edges = oc.tri_edges;
  tri_edges.assign(tris.size() * 3, UINT32_MAX);
  for (size_t i = 0; i < tris.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      uint32_t a = tris[i][(k + 1) % 3], b = tris[i][(k + 2) % 3];
      if (a == b) continue;
      if (a > b) std::swap(a, b);
      const auto first = tri_adj.begin() + tri_start[a], last = tri_adj.begin() + tri_start[a + 1];
      tri_edges[3 * i + k] =
          static_cast<uint32_t>(std::lower_bound(first, last, b) - tri_adj.begin());
    }
  }
  auto& corners = oc.corners;
  Bucket(
      tri_adj.size(),
      [&](auto&& fn) {
        for (size_t i = 0; i < tris.size(); ++i)
          for (int k = 0; k < 3; ++k)
            if (tri_edges[3 * i + k] != UINT32_MAX) fn(tri_edges[3 * i + k], tris[i][k]);
      },
      &oc.corner_start, &corners);
  return oc;
}

}  // namespace

Topology BuildTopology(const Mesh& mesh) {
  Topology t;
  const uint32_t V = mesh.vertex_count;
  t.V = V;
  // The two halves share nothing until the parallelograms need both (the
  // caller's task arena bounds the threads).
  OppositeCorners oc;
  tbb::parallel_invoke([&] { BuildRings(mesh, t); }, [&] { oc = FindOppositeCorners(mesh); });
  // Parallelograms of v: triangles (v, a, b) and (a, b, c) sharing edge ab,
  // a, b, c traversed before v; the first c in triangle order for each.
  const auto& [tris, tri_edges, corner_start, corners] = oc;
  constexpr uint32_t kMaxPara = 4;  // per vertex
  std::vector<uint32_t> para_count(V, 0), slots(size_t(V) * 3 * kMaxPara);
  for (size_t i = 0; i < tris.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = tris[i][k], a = tris[i][(k + 1) % 3], b = tris[i][(k + 2) % 3];
      if (v == a || v == b || a == b) continue;
      if (t.rank[a] > t.rank[v] || t.rank[b] > t.rank[v]) continue;
      const uint32_t e = tri_edges[3 * i + k];
      for (uint32_t j = corner_start[e]; j < corner_start[e + 1]; ++j) {
        const uint32_t c = corners[j];
        if (c == v || c == a || c == b || t.rank[c] > t.rank[v]) continue;
        if (para_count[v] < kMaxPara) {
          uint32_t* slot = slots.data() + (size_t(v) * kMaxPara + para_count[v]++) * 3;
          slot[0] = a, slot[1] = b, slot[2] = c;
        }
        break;
      }
    }
  }
  t.para_offsets.assign(V + 1, 0);
  for (uint32_t v = 0; v < V; ++v) t.para_offsets[v + 1] = t.para_offsets[v] + para_count[v];
  t.para.resize(size_t(t.para_offsets[V]) * 3);
  for (uint32_t v = 0; v < V; ++v)
    std::copy_n(slots.data() + size_t(v) * kMaxPara * 3, 3 * para_count[v],
                t.para.data() + size_t(t.para_offsets[v]) * 3);
  return t;
}

}  // namespace mcw
