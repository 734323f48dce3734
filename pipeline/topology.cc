#include "pipeline/topology.h"

#include <algorithm>
#include <array>

namespace mcw {

Topology BuildTopology(const Mesh& mesh) {
  Topology t;
  const uint32_t V = mesh.vertex_count;
  t.V = V;
  // Edges of every polygon (consecutive corners), both ways, bucketed by
  // their first vertex (a counting sort: a general sort of the edge list
  // took most of the decoder's set-up), then each small bucket sorted and
  // deduplicated in place.
  auto for_each_edge = [&](auto&& fn) {
    for (size_t f = 0; f < mesh.face_count(); ++f) {
      const uint32_t* c = mesh.face(f);
      const uint32_t n = mesh.face_size(f);
      for (uint32_t k = 0; k < n; ++k) {
        const uint32_t a = c[k], b = c[(k + 1) % n];
        if (a == b) continue;
        fn(a, b);
        fn(b, a);
      }
    }
  };
  std::vector<uint32_t> start(V + 1, 0);
  for_each_edge([&](uint32_t a, uint32_t) { ++start[a + 1]; });
  for (uint32_t v = 0; v < V; ++v) start[v + 1] += start[v];
  std::vector<uint32_t> all(start[V]);
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for_each_edge([&](uint32_t a, uint32_t b) { all[fill[a]++] = b; });
  }
  t.ring_offsets.assign(V + 1, 0);
  t.ring.resize(all.size());
  uint32_t out = 0;
  for (uint32_t v = 0; v < V; ++v) {
    uint32_t* b = all.data() + start[v];
    uint32_t* e = all.data() + start[v + 1];
    std::sort(b, e);
    e = std::unique(b, e);
    for (; b != e; ++b) t.ring[out++] = *b;
    t.ring_offsets[v + 1] = out;
  }
  t.ring.resize(out);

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
    for (uint32_t k = t.ring_offsets[v]; k < t.ring_offsets[v + 1]; ++k) count += t.rank[t.ring[k]] < t.rank[v];
    t.prior_offsets[v + 1] = t.prior_offsets[v] + count;
  }
  t.prior.resize(t.prior_offsets[V]);
  for (uint32_t v = 0; v < V; ++v) {
    uint32_t o = t.prior_offsets[v];
    for (uint32_t k = t.ring_offsets[v]; k < t.ring_offsets[v + 1]; ++k)
      if (t.rank[t.ring[k]] < t.rank[v]) t.prior[o++] = t.ring[k];
  }

  // Parallelograms: triangles (fans of polygons) around each edge. The
  // corners opposite each edge, in triangle order, bucketed by edge: an
  // undirected edge (a, b), a < b, is numbered by b's place in a's ring
  // (hash maps and a sort of the corner list both cost more than the rest
  // of the topology).
  std::vector<std::array<uint32_t, 3>> tris;
  tris.reserve(mesh.face_vertices.size());
  for (size_t f = 0; f < mesh.face_count(); ++f) {
    const uint32_t* c = mesh.face(f);
    for (uint32_t k = 1; k + 1 < mesh.face_size(f); ++k) tris.push_back({c[0], c[k], c[k + 1]});
  }
  // Triangle edges (the ring's, plus the fan diagonals of polygons) as
  // lists per lower vertex, sorted; an edge's number is its place there.
  std::vector<uint32_t> tri_start(V + 1, 0);
  for (auto& tri : tris)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = tri[(k + 1) % 3], b = tri[(k + 2) % 3];
      if (a != b) ++tri_start[std::min(a, b) + 1];
    }
  for (uint32_t v = 0; v < V; ++v) tri_start[v + 1] += tri_start[v];
  std::vector<uint32_t> tri_adj(tri_start[V]);
  {
    std::vector<uint32_t> fill(tri_start.begin(), tri_start.end() - 1);
    for (auto& tri : tris)
      for (int k = 0; k < 3; ++k) {
        const uint32_t a = tri[(k + 1) % 3], b = tri[(k + 2) % 3];
        if (a != b) tri_adj[fill[std::min(a, b)]++] = std::max(a, b);
      }
  }
  for (uint32_t v = 0; v < V; ++v) std::sort(tri_adj.begin() + tri_start[v], tri_adj.begin() + tri_start[v + 1]);
  // (Duplicates stay: lower_bound finds the first, a unique number per edge.)
  auto edge_id = [&](uint32_t a, uint32_t b) -> uint32_t {
    if (a > b) std::swap(a, b);
    const auto first = tri_adj.begin() + tri_start[a], last = tri_adj.begin() + tri_start[a + 1];
    return static_cast<uint32_t>(std::lower_bound(first, last, b) - tri_adj.begin());
  };
  // Degenerate corners (a == b) have no edge: they are skipped below too.
  std::vector<uint32_t> corner_start(tri_adj.size() + 1, 0);
  std::vector<uint32_t> tri_edges(tris.size() * 3, UINT32_MAX);
  for (size_t i = 0; i < tris.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = tris[i][(k + 1) % 3], b = tris[i][(k + 2) % 3];
      if (a == b) continue;
      tri_edges[3 * i + k] = edge_id(a, b);
      ++corner_start[tri_edges[3 * i + k] + 1];
    }
  }
  for (size_t e = 0; e < tri_adj.size(); ++e) corner_start[e + 1] += corner_start[e];
  std::vector<uint32_t> corners(corner_start.back());
  {
    std::vector<uint32_t> fill(corner_start.begin(), corner_start.end() - 1);
    for (size_t i = 0; i < tris.size(); ++i)
      for (int k = 0; k < 3; ++k)
        if (tri_edges[3 * i + k] != UINT32_MAX) corners[fill[tri_edges[3 * i + k]]++] = tris[i][k];
  }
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
    std::copy_n(slots.data() + size_t(v) * kMaxPara * 3, 3 * para_count[v], t.para.data() + size_t(t.para_offsets[v]) * 3);
  return t;
}

}  // namespace mcw
