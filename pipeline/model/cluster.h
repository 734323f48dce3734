// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Motion-based vertex clustering (paper section 2.1), from the first two
// frames of a GOF.
//
// 1. Per vertex v, the affine map M_v (3x4) that best carries v and its 1-ring
//    from frame 0 to frame 1 (eq. 9-10), by least squares with a small ridge
//    towards the identity (a 1-ring is nearly planar, so the plain normal
//    equations are ill-conditioned).
// 2. Clusters grow breadth-first from seeds taken by increasing residual of
//    their own fit: a neighbour k joins the seed s's cluster when
//    ||M_s h0_k - p1_k||^2 < eps (eq. 11). Every vertex ends in exactly one
//    cluster (eq. 13).
// 3. Refinement: each cluster's motion is re-estimated over all its vertices
//    with Ceres under a Cauchy loss (robust to the vertices that do not
//    follow it: their influence fades instead of growing with their error);
//    clusters of a few vertices join the neighbouring cluster whose refined
//    motion predicts them best, and vertices on cluster borders move to the
//    neighbouring cluster that predicts them clearly better. One solve per
//    cluster, not per vertex, keeps the cost proportional to the number of
//    clusters.
// Labels are numbered by first appearance in the traversal order, which is
// what the label coder expects.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "base/status.h"
#include "kernels/kernels.h"
#include "pipeline/model/topology.h"

namespace mcw {

// Row-major 3x4 affine map: p1 ~ M [p0; 1].
using Affine = std::array<double, 12>;

struct Clustering {
  uint32_t count = 0;
  std::vector<uint32_t> label;  // per vertex
};

struct ClusterOptions {
  double eps = 0;      // threshold of eq. 11 (squared distance); <= 0: default from the mesh
  bool refine = true;  // Ceres refinement + border reassignment
  const kernels::Kernels* kernels = nullptr;
};

struct ClusterReport {
  double eps = 0;
  double refine_seconds = 0;
  uint32_t clusters_before_refine = 0;
  uint32_t moved_vertices = 0;
};

// p0, p1: V x 3 positions (any unit; the grid's in the codec).
// Fails only where options.kernels do (kUnavailable).
StatusOr<Clustering> ClusterVertices(const Topology& topo, const double* p0, const double* p1,
                                     const ClusterOptions& options,
                                     ClusterReport* report = nullptr);

// Step 1 alone: what does not depend on the threshold, so that clusterings
// of the same frames at several thresholds share it.
struct VertexMotions {
  std::vector<Affine> M;    // per vertex, its motion over the closed 1-ring
  std::vector<double> fit;  // per vertex, that motion's mean residual over the ring
  double default_eps = 0;   // the threshold used where options.eps <= 0
};
StatusOr<VertexMotions> FitVertexMotions(const Topology& topo, const double* p0, const double* p1,
                                         const kernels::Kernels* kernels);
// Steps 2 and 3 (where options.refine) from them: the same clustering as
// ClusterVertices with the same frames and options (options.kernels unused).
Clustering ClusterFromMotions(const Topology& topo, const double* p0, const double* p1,
                              const VertexMotions& motions, const ClusterOptions& options,
                              ClusterReport* report = nullptr);

// Step 3 alone, on a clustering made without it (options.refine false; eps:
// the threshold it used, ClusterReport::eps): the same labels as one call
// with refinement would have given.
void RefineClusters(const Topology& topo, const double* p0, const double* p1, double eps,
                    Clustering* cl, ClusterReport* report = nullptr);

// The pieces, for tests and tools.
Affine FitAffine(const double* p0, const double* p1, const uint32_t* idx, size_t n, double ridge);
// Loads libmcw_ceres.so (pipeline/model/refiner.h), the module holding the
// Ceres solve, once per process: Ok when it is loaded, else kUnavailable
// saying why. Every encode that refines clusters calls it first (PlanFile),
// so that only encodes load Ceres and its libraries.
Status LoadRefiner();
// Minimises 1/2 sum_j rho(||M h0_j - p1_j||^2), rho the Cauchy loss of
// scale `scale` (rho(s) = scale^2 log(1 + s / scale^2)), from `init`, with
// Ceres (in libmcw_ceres.so). Needs LoadRefiner() to have succeeded (else
// the process aborts: a broken contract, not a runtime condition).
Affine RefineAffineRobust(const double* p0, const double* p1, const uint32_t* idx, size_t n,
                          const Affine& init, double scale);
// The robust cost that RefineAffineRobust minimises (same 1/2 factor as Ceres).
double RobustAffineCost(const Affine& m, const double* p0, const double* p1, const uint32_t* idx,
                        size_t n, double scale);
inline double AffineError(const Affine& m, const double* p0, const double* p1) {
  double e = 0;
  for (int r = 0; r < 3; ++r) {
    const double pr = m[4 * r] * p0[0] + m[4 * r + 1] * p0[1] + m[4 * r + 2] * p0[2] + m[4 * r + 3];
    e += (pr - p1[r]) * (pr - p1[r]);
  }
  return e;
}

}  // namespace mcw
