// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
#include "pipeline/model/affine.h"

#include <Eigen/Sparse>
#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "pipeline/entropy/range_coder.h"

namespace mcw {
namespace {

using entropy::RangeDecoder;
using entropy::RangeEncoder;
using entropy::SIntModel;

// floor((2a + b) / 2b) for b > 0: a / b rounded half up, exact.
int64_t RoundDivHalfUp(int64_t a, int64_t b) {
  const int64_t num = 2 * a + b, den = 2 * b;
  return num >= 0 ? num / den : -((-num + den - 1) / den);
}

// floor((x + 2^(s-1)) / 2^s): x / 2^s rounded half up (x for s = 0).
int64_t RoundShift(int64_t x, uint32_t s) {
  return s == 0 ? x : (x + (int64_t(1) << (s - 1))) >> s;
}

// A vertex's nearest clusters: (hops, cluster), increasing.
struct Near {
  uint32_t hops, cluster;
  bool operator<(const Near& o) const {
    return hops != o.hops ? hops < o.hops : cluster < o.cluster;
  }
};

// The clusters within `radius` hops of every vertex, at most
// kMaxBlendClusters each, its own first (0 hops). Round r lists, for each
// vertex, its own cluster and the round r-1 lists of its 1-ring one hop
// further; a cluster met twice keeps its fewest hops; the list keeps the
// kMaxBlendClusters smallest (hops, cluster).
std::vector<Near> NearClusters(const Topology& topo, const std::vector<uint32_t>& label,
                               uint32_t radius) {
  const uint32_t V = topo.V, M = kMaxBlendClusters;
  std::vector<Near> cur(size_t(V) * M, Near{UINT32_MAX, UINT32_MAX}), next(cur.size());
  for (uint32_t v = 0; v < V; ++v) cur[size_t(v) * M] = {0, label[v]};
  std::vector<Near> cand;
  for (uint32_t r = 0; r < radius; ++r) {
    for (uint32_t v = 0; v < V; ++v) {
      cand.clear();
      cand.push_back({0, label[v]});
      for (uint32_t i = topo.ring_offsets[v]; i < topo.ring_offsets[v + 1]; ++i) {
        const Near* u = &cur[size_t(topo.ring[i]) * M];
        for (uint32_t j = 0; j < M && u[j].hops != UINT32_MAX; ++j)
          cand.push_back({u[j].hops + 1, u[j].cluster});
      }
      std::sort(cand.begin(), cand.end());
      Near* out = &next[size_t(v) * M];
      uint32_t kept = 0;
      for (const Near& c : cand) {
        if (kept == M) break;
        bool seen = false;
        for (uint32_t j = 0; j < kept; ++j) seen = seen || out[j].cluster == c.cluster;
        if (!seen) out[kept++] = c;
      }
      for (uint32_t j = kept; j < M; ++j) out[j] = {UINT32_MAX, UINT32_MAX};
    }
    cur.swap(next);
  }
  return cur;
}

}  // namespace

BlendSetup MakeBlendSetup(const Topology& topo, const std::vector<uint32_t>& label,
                          uint32_t clusters, uint32_t radius, const int32_t* key) {
  const uint32_t V = topo.V, M = kMaxBlendClusters;
  BlendSetup s;
  s.clusters = clusters;
  s.radius = radius;
  // Step 1: the clusters' centres, the rounded mean of their key positions.
  std::vector<int64_t> sum(size_t(clusters) * 3, 0), count(clusters, 0);
  for (uint32_t v = 0; v < V; ++v) {
    ++count[label[v]];
    for (int c = 0; c < 3; ++c) sum[3 * size_t(label[v]) + c] += key[3 * size_t(v) + c];
  }
  s.center.assign(size_t(clusters) * 3, 0);
  for (uint32_t k = 0; k < clusters; ++k)
    for (int c = 0; c < 3; ++c)
      if (count[k] > 0)
        s.center[3 * k + c] = static_cast<int32_t>(RoundDivHalfUp(sum[3 * k + c], count[k]));
  // Step 2: per vertex its near clusters and their weights radius + 1 - hops.
  const std::vector<Near> near = NearClusters(topo, label, radius);
  s.offsets.assign(V + 1, 0);
  s.total.assign(V, 0);
  for (uint32_t v = 0; v < V; ++v) {
    for (uint32_t j = 0; j < M; ++j) {
      const Near& n = near[size_t(v) * M + j];
      if (n.hops == UINT32_MAX) break;
      s.cluster.push_back(n.cluster);
      s.weight.push_back(int32_t(radius + 1 - n.hops));
      s.total[v] += radius + 1 - n.hops;
      for (int c = 0; c < 3; ++c)
        s.offset.push_back(int64_t(key[3 * size_t(v) + c]) - s.center[3 * size_t(n.cluster) + c]);
    }
    s.offsets[v + 1] = uint32_t(s.cluster.size());
  }
  return s;
}

bool BlendedDisplacement(const BlendSetup& s, const int32_t* params, int32_t disp_step,
                         uint32_t shift, int32_t* out) {
  const uint32_t V = uint32_t(s.offsets.size() - 1);
  bool ok = true;
  for (uint32_t v = 0; v < V; ++v) {
    if (s.offsets[v + 1] == s.offsets[v] + 1) {
      // One cluster: the blend of a single motion is that motion, exactly
      // (w d rounded over w is d), so neither weight nor division.
      const uint32_t k = s.cluster[s.offsets[v]];
      const int32_t* p = params + size_t(k) * kAffineParams;
      const int64_t* u = &s.offset[3 * size_t(s.offsets[v])];
      for (int c = 0; c < 3; ++c) {
        const int64_t lin = p[3 * c] * u[0] + p[3 * c + 1] * u[1] + p[3 * c + 2] * u[2];
        const int64_t d = int64_t(p[9 + c]) * disp_step + RoundShift(lin, shift);
        ok = ok && d >= -(int64_t(1) << 30) && d <= (int64_t(1) << 30);
        out[3 * size_t(v) + c] = ok ? static_cast<int32_t>(d) : 0;
      }
      continue;
    }
    int64_t acc[3] = {0, 0, 0};
    for (uint32_t e = s.offsets[v]; e < s.offsets[v + 1]; ++e) {
      const uint32_t k = s.cluster[e];
      const int32_t* p = params + size_t(k) * kAffineParams;
      const int64_t* u = &s.offset[3 * size_t(e)];
      for (int c = 0; c < 3; ++c) {
        const int64_t lin = p[3 * c] * u[0] + p[3 * c + 1] * u[1] + p[3 * c + 2] * u[2];
        acc[c] += s.weight[e] * (int64_t(p[9 + c]) * disp_step + RoundShift(lin, shift));
      }
    }
    for (int c = 0; c < 3; ++c) {
      const int64_t d = RoundDivHalfUp(acc[c], s.total[v]);
      ok = ok && d >= -(int64_t(1) << 30) && d <= (int64_t(1) << 30);
      out[3 * size_t(v) + c] = ok ? static_cast<int32_t>(d) : 0;
    }
  }
  return ok;
}

std::vector<uint8_t> EncodeAffineParams(const std::vector<int32_t>& params, uint32_t frames,
                                        uint32_t clusters) {
  RangeEncoder rc;
  SIntModel first[kAffineParams], rest[kAffineParams];
  for (uint32_t k = 0; k < clusters; ++k) {
    for (int a = 0; a < kAffineParams; ++a) {
      int64_t d1 = 0, d2 = 0;  // p_{t-1}, p_{t-2}; the key frame's is 0
      for (uint32_t t = 0; t < frames; ++t) {
        const int64_t d = params[(size_t(t) * clusters + k) * kAffineParams + a];
        const int64_t pred = t == 0 ? 0 : 2 * d1 - d2;
        (t == 0 ? first[a] : rest[a])
            .Encode(rc,
                    static_cast<int32_t>(std::clamp<int64_t>(d - pred, INT32_MIN + 1, INT32_MAX)));
        d2 = d1;
        d1 = d;
      }
    }
  }
  return rc.Finish();
}

Status DecodeAffineParams(const uint8_t* data, size_t size, uint32_t frames, uint32_t clusters,
                          std::vector<int32_t>* params) {
  params->assign(size_t(frames) * clusters * kAffineParams, 0);
  RangeDecoder rd(data, size);
  SIntModel first[kAffineParams], rest[kAffineParams];
  for (uint32_t k = 0; k < clusters; ++k) {
    for (int a = 0; a < kAffineParams; ++a) {
      int64_t d1 = 0, d2 = 0;
      for (uint32_t t = 0; t < frames; ++t) {
        const int64_t pred = t == 0 ? 0 : 2 * d1 - d2;
        const int64_t d = pred + (t == 0 ? first[a] : rest[a]).Decode(rd);
        const int64_t limit = a < 9 ? kMaxAffineLinear : (int64_t(1) << 30);
        if (d < -limit || d > limit) return CorruptError("affine parameter out of range");
        (*params)[(size_t(t) * clusters + k) * kAffineParams + a] = static_cast<int32_t>(d);
        d2 = d1;
        d1 = d;
      }
    }
  }
  if (rd.overrun() > 4) return CorruptError("affine parameter stream ends early");
  return Status::Ok();
}

AffineSolution SolveBlendedAffine(const BlendSetup& s, const int32_t* key,
                                  const std::vector<const int32_t*>& targets) {
  const uint32_t V = uint32_t(s.offsets.size() - 1), K = s.clusters;
  const size_t nd = targets.size(), N = size_t(K) * 4, R = 3 * nd;
  AffineSolution sol;
  sol.clusters = K;
  sol.frames = uint32_t(nd);
  // Step 1: the scale. Positions relative to the centres are divided by
  // their rms (conditioning).
  double r2 = 0;
  for (uint32_t v = 0; v < V; ++v) {
    const uint32_t k = s.cluster[s.offsets[v]];
    for (int c = 0; c < 3; ++c) {
      const double u = double(key[3 * size_t(v) + c]) - s.center[3 * k + c];
      r2 += u * u;
    }
  }
  const double rms = std::max(1.0, std::sqrt(r2 / std::max<uint32_t>(1, V)));
  sol.rms = rms;
  // Step 2: the normal equations. Unknowns per axis: per cluster the row of
  // L (scaled by rms) and b; vertex v's features are w_vk / W_v times
  // (u / rms, 1) for each of its clusters. One matrix for all axes and
  // frames; a small ridge on the linear parts keeps tiny or flat clusters
  // determined (they fall back towards a translation). The right-hand
  // sides are summed row by row (a row per unknown, contiguous over the
  // frames), each entry in vertex order.
  // The matrix is summed in 4 x 4 blocks, one per pair of clusters that
  // share a vertex, each entry in vertex order (as triplets would be).
  std::unordered_map<uint64_t, uint32_t> block_of;
  std::vector<uint32_t> block_row, block_col;
  std::vector<double> block_sum;
  std::vector<double> rhs_rows(N * R, 0.0), y(R);
  std::vector<double> phi;
  std::vector<uint32_t> col;
  double diag_sum = 0;
  for (uint32_t v = 0; v < V; ++v) {
    phi.clear();
    col.clear();
    const double W = double(s.total[v]);
    for (uint32_t e = s.offsets[v]; e < s.offsets[v + 1]; ++e) {
      const uint32_t k = s.cluster[e];
      const double w = s.weight[e] / W;
      for (int j = 0; j < 3; ++j) {
        phi.push_back(w * (double(key[3 * size_t(v) + j]) - s.center[3 * k + j]) / rms);
        col.push_back(4 * k + j);
      }
      phi.push_back(w);
      col.push_back(4 * k + 3);
    }
    for (size_t t = 0; t < nd; ++t)
      for (int c = 0; c < 3; ++c)
        y[3 * t + c] = double(targets[t][3 * size_t(v) + c]) - double(key[3 * size_t(v) + c]);
    const size_t nk = phi.size() / 4;
    for (size_t ka = 0; ka < nk; ++ka) {
      for (size_t kb = 0; kb < nk; ++kb) {
        const uint64_t pair = uint64_t(col[4 * ka] / 4) * K + col[4 * kb] / 4;
        auto [it, fresh] = block_of.try_emplace(pair, uint32_t(block_row.size()));
        if (fresh) {
          block_row.push_back(col[4 * ka]);
          block_col.push_back(col[4 * kb]);
          block_sum.resize(block_sum.size() + 16, 0.0);
        }
        double* blk = &block_sum[size_t(it->second) * 16];
        for (int i = 0; i < 4; ++i)
          for (int j = 0; j < 4; ++j) blk[4 * i + j] += phi[4 * ka + i] * phi[4 * kb + j];
      }
    }
    for (size_t a = 0; a < phi.size(); ++a) {
      diag_sum += phi[a] * phi[a];
      double* row = &rhs_rows[size_t(col[a]) * R];
      const double pa = phi[a];
      for (size_t r = 0; r < R; ++r) row[r] += pa * y[r];
    }
  }
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(block_sum.size() + N);
  for (size_t b = 0; b < block_row.size(); ++b)
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j)
        trip.emplace_back(block_row[b] + i, block_col[b] + j, block_sum[16 * b + 4 * i + j]);
  const double ridge = 1e-3 * diag_sum / double(N);
  for (uint32_t k = 0; k < K; ++k) {
    for (int j = 0; j < 3; ++j) trip.emplace_back(4 * k + j, 4 * k + j, ridge);
    trip.emplace_back(4 * k + 3, 4 * k + 3, 1e-9 * ridge);
  }
  const Eigen::Index dim = Eigen::Index(N);
  Eigen::SparseMatrix<double> A(dim, dim);
  A.setFromTriplets(trip.begin(), trip.end());
  // Step 3: solve (sparse Cholesky); all zero if the system is singular.
  const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>
      rhs_map(rhs_rows.data(), dim, Eigen::Index(R));
  const Eigen::MatrixXd rhs = rhs_map;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(A);
  sol.theta.assign(N * R, 0.0);
  if (solver.info() == Eigen::Success) {
    Eigen::Map<Eigen::MatrixXd>(sol.theta.data(), dim, Eigen::Index(R)) = solver.solve(rhs);
  }
  return sol;
}

AffineFit QuantizeBlendedAffine(const AffineSolution& sol, int32_t disp_step) {
  const uint32_t K = sol.clusters;
  const size_t nd = sol.frames, N = size_t(K) * 4;
  AffineFit fit;
  // The linear parts are quantized in units of 2^-shift, so that a unit
  // moves a vertex at the rms distance from its centre by about one
  // displacement step; the translations in displacement steps.
  fit.shift =
      uint32_t(std::clamp(std::lround(std::log2(sol.rms / disp_step)), 0L, long(kMaxAffineShift)));
  fit.params.assign(nd * K * kAffineParams, 0);
  const double lin_unit = std::ldexp(1.0, int(fit.shift)) / sol.rms;
  auto theta = [&](size_t row, size_t column) { return sol.theta[column * N + row]; };
  for (size_t t = 0; t < nd; ++t) {
    for (uint32_t k = 0; k < K; ++k) {
      int32_t* p = &fit.params[(t * K + k) * kAffineParams];
      for (int c = 0; c < 3; ++c) {
        const size_t colc = 3 * t + c;
        for (int j = 0; j < 3; ++j) {
          const double a = theta(4 * k + j, colc) * lin_unit;
          p[3 * c + j] = std::isfinite(a)
                             ? int32_t(std::clamp(std::round(a), -double(kMaxAffineLinear),
                                                  double(kMaxAffineLinear)))
                             : 0;
        }
        const double b = theta(4 * k + 3, colc) / disp_step;
        const double bmax = double((int64_t(1) << 30) / disp_step);
        p[9 + c] = std::isfinite(b) ? int32_t(std::clamp(std::round(b), -bmax, bmax)) : 0;
      }
    }
  }
  return fit;
}

AffineFit FitBlendedAffine(const BlendSetup& s, const int32_t* key,
                           const std::vector<const int32_t*>& targets, int32_t disp_step) {
  return QuantizeBlendedAffine(SolveBlendedAffine(s, key, targets), disp_step);
}

}  // namespace mcw
