// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
#include "pipeline/model/cluster.h"

#include <dlfcn.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <numeric>
#include <string>
#include <vector>

#include "pipeline/model/refiner.h"

#include <tbb/parallel_for.h>

namespace mcw {
namespace {

// Solves M (A + mu D) = B + mu [I 0], D = diag(1, 1, 1, 0): least squares
// with a ridge pulling the linear part of M towards the identity.
Affine SolveNormals(const double* a10, const double* b12, double mu) {
  Eigen::Matrix4d A;
  int k = 0;
  for (int r = 0; r < 4; ++r)
    for (int c = r; c < 4; ++c) {
      A(r, c) = a10[k];
      A(c, r) = a10[k];
      ++k;
    }
  Eigen::Matrix<double, 3, 4> B;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) B(r, c) = b12[4 * r + c];
  for (int i = 0; i < 3; ++i) {
    A(i, i) += mu;
    B(i, i) += mu;
  }
  // M A = B  <=>  A^T M^T = B^T (A symmetric).
  Eigen::Matrix<double, 4, 3> Mt = A.ldlt().solve(B.transpose());
  Affine m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) m[4 * r + c] = Mt(c, r);
  if (!std::all_of(m.begin(), m.end(), [](double x) { return std::isfinite(x); })) {
    // Degenerate (e.g. all points equal): translation only.
    m = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
    // Translation = mean(p1) - mean(p0); a10[9] counts the points and
    // a10[3], a10[6], a10[8] hold the sums of p0's x, y, z.
    const double n = a10[9];
    const double sum0[3] = {a10[3], a10[6], a10[8]};
    for (int r = 0; r < 3; ++r) m[4 * r + 3] = n > 0 ? (b12[4 * r + 3] - sum0[r]) / n : 0;
  }
  return m;
}

// Ridge scale: 1e-3 of the spread of the points (trace of their centred
// second moment), so the ridge is scale-free and only matters when the points
// are (nearly) planar or collinear.
double RidgeFor(const double* a10) {
  const double n = a10[9];
  if (n <= 0) return 1e-9;
  const double sx = a10[3], sy = a10[6], sz = a10[8];
  const double spread = (a10[0] - sx * sx / n) + (a10[4] - sy * sy / n) + (a10[7] - sz * sz / n);
  return 1e-3 * std::max(spread, 0.0) + 1e-9;
}

void Accumulate(const double* p0, const double* p1, uint32_t j, double* a10, double* b12) {
  const double h[4] = {p0[3 * j], p0[3 * j + 1], p0[3 * j + 2], 1.0};
  int k = 0;
  for (int r = 0; r < 4; ++r)
    for (int c = r; c < 4; ++c) a10[k++] += h[r] * h[c];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) b12[4 * r + c] += p1[3 * j + r] * h[c];
}

}  // namespace

Affine FitAffine(const double* p0, const double* p1, const uint32_t* idx, size_t n, double ridge) {
  double a10[10] = {}, b12[12] = {};
  for (size_t i = 0; i < n; ++i) Accumulate(p0, p1, idx[i], a10, b12);
  return SolveNormals(a10, b12, ridge > 0 ? ridge : RidgeFor(a10));
}

double RobustAffineCost(const Affine& m, const double* p0, const double* p1, const uint32_t* idx,
                        size_t n, double scale) {
  const double d2 = scale * scale;
  double cost = 0;
  for (size_t i = 0; i < n; ++i) {
    const double s = AffineError(m, p0 + 3 * size_t(idx[i]), p1 + 3 * size_t(idx[i]));
    cost += d2 * std::log1p(s / d2);  // Cauchy, as ceres::CauchyLoss
  }
  return 0.5 * cost;
}

namespace {

// The refinement module's entry point, once LoadRefiner found it.
struct Refiner {
  std::once_flag once;
  McwRefineAffineFn fn = nullptr;
  std::string why;  // what failed, when fn is null
};
Refiner& TheRefiner() {
  static Refiner r;
  return r;
}

// The folder of the file this code was loaded from (libmcw.so, or the
// program it is linked into), with a trailing '/'; empty if unknown.
std::string OwnFolder() {
  Dl_info info;
  if (dladdr(reinterpret_cast<void*>(&TheRefiner), &info) == 0 || !info.dli_fname) return {};
  const std::string self = info.dli_fname;
  const size_t slash = self.rfind('/');
  return slash == std::string::npos ? std::string() : self.substr(0, slash + 1);
}

// Candidates, first found wins: beside the code's own file (an installed
// or built libmcw.so: the module is installed and built beside it), then
// where the build tree puts it (programs linking the static libraries, as
// the tests and benchmarks).
void FindRefiner(Refiner* r) {
  std::vector<std::string> paths;
  if (const std::string dir = OwnFolder(); !dir.empty()) paths.push_back(dir + MCW_REFINER_MODULE);
#ifdef MCW_REFINER_BUILD_PATH
  paths.push_back(MCW_REFINER_BUILD_PATH);
#endif
  for (const std::string& path : paths) {
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      r->why += (r->why.empty() ? "" : "; ") + std::string(dlerror());
      continue;
    }
    // Kept loaded for the life of the process (the pointer is used until exit).
    r->fn = reinterpret_cast<McwRefineAffineFn>(dlsym(handle, MCW_REFINER_SYMBOL_NAME));
    if (r->fn) return;
    r->why += (r->why.empty() ? "" : "; ") + path + ": no " + MCW_REFINER_SYMBOL_NAME;
    dlclose(handle);
  }
  if (paths.empty()) r->why = "no place to look for " MCW_REFINER_MODULE;
}

// The module, looked for by the first call only (later calls wait for it).
const Refiner& LoadedRefiner() {
  Refiner& r = TheRefiner();
  std::call_once(r.once, [&] { FindRefiner(&r); });
  return r;
}

}  // namespace

Status LoadRefiner() {
  const Refiner& r = LoadedRefiner();
  if (r.fn) return Status::Ok();
  return UnavailableError("the cluster refinement needs " MCW_REFINER_MODULE
                          " (Ceres), which cannot be loaded: " +
                          r.why);
}

Affine RefineAffineRobust(const double* p0, const double* p1, const uint32_t* idx, size_t n,
                          const Affine& init, double scale) {
  const McwRefineAffineFn refine = LoadedRefiner().fn;
  if (!refine) {
    // The contract (cluster.h) is broken: an encode checks LoadRefiner first.
    std::fprintf(stderr, "mcw: RefineAffineRobust called without %s\n", MCW_REFINER_MODULE);
    std::abort();
  }
  Affine m;
  return refine(p0, p1, idx, n, init.data(), scale, m.data()) ? m : init;
}

namespace {

// 3. Robust refinement of each cluster's motion, then border reassignment
// (labels as they come, not renumbered).
void RefineStep(const Topology& topo, const double* p0, const double* p1, double eps,
                Clustering* clp, ClusterReport* report) {
  Clustering& cl = *clp;
  const uint32_t V = topo.V;
  if (cl.count <= 1) return;
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::vector<uint32_t>> members(cl.count);
  for (uint32_t v = 0; v < V; ++v) members[cl.label[v]].push_back(v);
  std::vector<Affine> CM(cl.count);
  const double scale = std::sqrt(eps);
  // The clusters' solves are independent (each writes its own CM[c]), so
  // they run in parallel: where a GOF's search waits on its refinement,
  // the other threads take clusters instead of idling.
  tbb::parallel_for(uint32_t(0), cl.count, [&](uint32_t c) {
    const auto& mem = members[c];
    Affine init = FitAffine(p0, p1, mem.data(), mem.size(), 0);
    // Small clusters have too few points for a meaningful robust fit.
    CM[c] =
        mem.size() >= 8 ? RefineAffineRobust(p0, p1, mem.data(), mem.size(), init, scale) : init;
  });
  uint32_t moved = 0;
  // Clusters too small to carry a motion of their own (a few border
  // vertices) join the neighbouring cluster that predicts them best.
  const size_t min_size = 4;
  for (uint32_t v : topo.order) {
    const uint32_t own = cl.label[v];
    if (members[own].size() >= min_size) continue;
    double best = INFINITY;
    uint32_t best_c = own;
    for (uint32_t e = topo.ring_offsets[v]; e < topo.ring_offsets[v + 1]; ++e) {
      const uint32_t c = cl.label[topo.ring[e]];
      if (c == own || members[c].size() < min_size) continue;
      const double err = AffineError(CM[c], p0 + 3 * size_t(v), p1 + 3 * size_t(v));
      if (err < best) {
        best = err;
        best_c = c;
      }
    }
    if (best_c != own) {
      cl.label[v] = best_c;
      ++moved;
    }
  }
  for (int pass = 0; pass < 2; ++pass) {
    for (uint32_t v : topo.order) {
      const uint32_t own = cl.label[v];
      double best = AffineError(CM[own], p0 + 3 * size_t(v), p1 + 3 * size_t(v));
      uint32_t best_c = own;
      for (uint32_t e = topo.ring_offsets[v]; e < topo.ring_offsets[v + 1]; ++e) {
        const uint32_t c = cl.label[topo.ring[e]];
        if (c == best_c) continue;
        const double err = AffineError(CM[c], p0 + 3 * size_t(v), p1 + 3 * size_t(v));
        // Hysteresis: move only for a clear gain, so noise does not shuffle borders.
        if (err < 0.5 * best) {
          best = err;
          best_c = c;
        }
      }
      if (best_c != own) {
        cl.label[v] = best_c;
        ++moved;
      }
    }
  }
  if (report) {
    report->moved_vertices = moved;
    report->refine_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
}

void Renumber(const Topology& topo, Clustering* clp) {
  Clustering& cl = *clp;
  const uint32_t V = topo.V;
  // Canonical numbering: by first appearance in traversal order (drops empty clusters).
  std::vector<uint32_t> remap(cl.count, UINT32_MAX);
  uint32_t next = 0;
  for (uint32_t v : topo.order) {
    uint32_t& r = remap[cl.label[v]];
    if (r == UINT32_MAX) r = next++;
  }
  for (uint32_t v = 0; v < V; ++v) cl.label[v] = remap[cl.label[v]];
  cl.count = next;
}

}  // namespace

StatusOr<VertexMotions> FitVertexMotions(const Topology& topo, const double* p0, const double* p1,
                                         const kernels::Kernels* kernels) {
  const uint32_t V = topo.V;
  const kernels::Kernels& k = kernels ? *kernels : kernels::ScalarKernels();
  VertexMotions m;
  // 1. Per-vertex affine motion over the closed 1-ring.
  std::vector<double> normals(size_t(V) * kernels::kAffineNormalsStride);
  MCW_RETURN_IF_ERROR(
      k.affine_normals(p0, p1, topo.ring_offsets.data(), topo.ring.data(), V, normals.data()));
  m.M.resize(V);
  for (uint32_t v = 0; v < V; ++v) {
    const double* a = &normals[size_t(v) * kernels::kAffineNormalsStride];
    m.M[v] = SolveNormals(a, a + 10, RidgeFor(a));
  }
  // The residual of each vertex's own fit over its ring (the seeds' order).
  m.fit.assign(V, 0);
  for (uint32_t v = 0; v < V; ++v) {
    double e = AffineError(m.M[v], p0 + 3 * size_t(v), p1 + 3 * size_t(v));
    for (uint32_t k2 = topo.ring_offsets[v]; k2 < topo.ring_offsets[v + 1]; ++k2)
      e += AffineError(m.M[v], p0 + 3 * size_t(topo.ring[k2]), p1 + 3 * size_t(topo.ring[k2]));
    m.fit[v] = e / (1 + topo.ring_size(v));
  }
  // Default threshold: (0.1 * mean edge length)^2 in frame 0, at least 4
  // squared grid steps so that grid rounding never splits a rigid part.
  double sum = 0;
  size_t edges = 0;
  for (uint32_t v = 0; v < V; ++v) {
    for (uint32_t e = topo.ring_offsets[v]; e < topo.ring_offsets[v + 1]; ++e) {
      const uint32_t u = topo.ring[e];
      if (u < v) continue;
      double d2 = 0;
      for (int c = 0; c < 3; ++c)
        d2 += (p0[3 * v + c] - p0[3 * u + c]) * (p0[3 * v + c] - p0[3 * u + c]);
      sum += std::sqrt(d2);
      ++edges;
    }
  }
  const double mean_edge = edges ? sum / edges : 1.0;
  m.default_eps = std::max(4.0, (0.1 * mean_edge) * (0.1 * mean_edge));
  return m;
}

StatusOr<Clustering> ClusterVertices(const Topology& topo, const double* p0, const double* p1,
                                     const ClusterOptions& options, ClusterReport* report) {
  if (topo.V == 0) return Clustering();
  MCW_ASSIGN_OR_RETURN(const VertexMotions motions,
                       FitVertexMotions(topo, p0, p1, options.kernels));
  return ClusterFromMotions(topo, p0, p1, motions, options, report);
}

Clustering ClusterFromMotions(const Topology& topo, const double* p0, const double* p1,
                              const VertexMotions& motions, const ClusterOptions& options,
                              ClusterReport* report) {
  const uint32_t V = topo.V;
  Clustering cl;
  cl.label.assign(V, UINT32_MAX);
  if (V == 0) return cl;
  const std::vector<Affine>& M = motions.M;
  const std::vector<double>& fit = motions.fit;
  const double eps = options.eps > 0 ? options.eps : motions.default_eps;
  if (report) report->eps = eps;

  // 2. Region growing (eq. 11). Seeds are taken by increasing residual of
  // their own fit, so clusters start inside regions that move coherently and
  // vertices on motion borders (whose 1-ring mixes two motions) are absorbed
  // by a neighbouring cluster instead of seeding one of their own.
  std::vector<uint32_t> seeds = topo.order;
  std::stable_sort(seeds.begin(), seeds.end(),
                   [&](uint32_t a, uint32_t b) { return fit[a] < fit[b]; });
  std::vector<uint32_t> queue;
  for (uint32_t s : seeds) {
    if (cl.label[s] != UINT32_MAX) continue;
    const uint32_t id = cl.count++;
    cl.label[s] = id;
    queue.assign(1, s);
    for (size_t head = 0; head < queue.size(); ++head) {
      const uint32_t u = queue[head];
      for (uint32_t e = topo.ring_offsets[u]; e < topo.ring_offsets[u + 1]; ++e) {
        const uint32_t w = topo.ring[e];
        if (cl.label[w] != UINT32_MAX) continue;
        if (AffineError(M[s], p0 + 3 * size_t(w), p1 + 3 * size_t(w)) < eps) {
          cl.label[w] = id;
          queue.push_back(w);
        }
      }
    }
  }
  if (report) report->clusters_before_refine = cl.count;
  if (options.refine) RefineStep(topo, p0, p1, eps, &cl, report);
  Renumber(topo, &cl);
  return cl;
}

void RefineClusters(const Topology& topo, const double* p0, const double* p1, double eps,
                    Clustering* cl, ClusterReport* report) {
  RefineStep(topo, p0, p1, eps, cl, report);
  Renumber(topo, cl);
}

}  // namespace mcw
