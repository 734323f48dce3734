// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Motion-based clustering: the partition property (eq. 13), rigid parts, and
// what the Ceres refinement buys.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "pipeline/model/cluster.h"
#include "pipeline/model/topology.h"
#include "tests/test_util.h"

namespace mcw {
namespace {

void ExpectPartition(const Clustering& cl, const Topology& topo) {
  ASSERT_EQ(cl.label.size(), topo.V);
  std::vector<uint32_t> size(cl.count, 0);
  for (uint32_t l : cl.label) {
    ASSERT_LT(l, cl.count);  // every vertex in exactly one cluster
    ++size[l];
  }
  for (uint32_t s : size) EXPECT_GT(s, 0u);  // no empty cluster
  // Canonical numbering: first appearances in traversal order are 0, 1, 2, ...
  uint32_t next = 0;
  for (uint32_t v : topo.order) {
    if (cl.label[v] == next)
      ++next;
    else
      EXPECT_LT(cl.label[v], next);
  }
  EXPECT_EQ(next, cl.count);
}

// Frames `first` and first + 1 of a real sequence (positions as doubles) and its topology.
struct TwoFrames {
  std::vector<double> p0, p1;
  Topology topo;
};
TwoFrames ReadTwoFrames(const char* name, uint32_t first) {
  TwoFrames t;
  auto r = OpenSequence(test::DataPath(name));
  EXPECT_TRUE(r.ok()) << name;
  if (!r.ok()) return t;
  const size_t lanes = size_t((*r)->vertex_count()) * 3;
  std::vector<float> f(2 * lanes);
  EXPECT_TRUE((*r)->ReadFrames(first, 2, f.data()).ok()) << name;
  t.p0.assign(f.begin(), f.begin() + lanes);
  t.p1.assign(f.begin() + lanes, f.end());
  t.topo = BuildTopology((*r)->mesh());
  return t;
}

// The value of a clustering call that must succeed (the scalar kernels
// cannot fail), or an empty one and a test failure.
template <typename T>
T Ok(StatusOr<T> r) {
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  return r.ok() ? std::move(r).value() : T();
}

TEST(Cluster, TwoRigidHalvesGiveTwoClusters) {
  Sequence s = test::MakeWaveSequence(12, 2);
  Topology topo = BuildTopology(s.mesh);
  std::vector<double> p0(s.vertex_count * 3), p1(s.vertex_count * 3);
  for (uint32_t v = 0; v < s.vertex_count; ++v) {
    const double x = (v % 12) * 10.0, y = (v / 12) * 10.0;
    p0[3 * v] = x;
    p0[3 * v + 1] = y;
    p0[3 * v + 2] = 0;
    // Left half translates, right half rotates about the z axis.
    if (v % 12 < 6) {
      p1[3 * v] = x + 3;
      p1[3 * v + 1] = y;
    } else {
      p1[3 * v] = std::cos(0.3) * x - std::sin(0.3) * y;
      p1[3 * v + 1] = std::sin(0.3) * x + std::cos(0.3) * y;
    }
    p1[3 * v + 2] = 0;
  }
  ClusterOptions o;
  o.eps = 0.5;
  for (bool refine : {false, true}) {
    o.refine = refine;
    Clustering cl = Ok(ClusterVertices(topo, p0.data(), p1.data(), o));
    ExpectPartition(cl, topo);
    EXPECT_LE(cl.count, 4u) << "refine=" << refine;
    EXPECT_NE(cl.label[0], cl.label[11]);
  }
}

TEST(Cluster, PartitionHoldsOnRealMotion) {
  MCW_REQUIRE_DATA();
  const auto [p0, p1, topo] = ReadTwoFrames("cow.pc2", 100);
  ASSERT_FALSE(p0.empty());
  for (double eps : {1e-6, 1e-4, 1e-2}) {
    ClusterOptions o;
    o.eps = eps;
    ClusterReport rep;
    Clustering cl = Ok(ClusterVertices(topo, p0.data(), p1.data(), o, &rep));
    ExpectPartition(cl, topo);
    EXPECT_GE(cl.count, 1u);
  }
}

// The encoder clusters without refinement first and refines only where
// compensation may pay: that must give the labels of one refined call.
TEST(Cluster, RefiningLaterGivesTheSameLabelsAsRefiningAtOnce) {
  MCW_REQUIRE_DATA();
  int changed = 0;  // cases where the refinement moved labels (else the check says little)
  for (const char* name : {"cow.pc2", "fox.pc2", "soldier-walk.pc2"}) {
    const auto [p0, p1, topo] = ReadTwoFrames(name, 10);
    ASSERT_FALSE(p0.empty()) << name;
    for (double eps : {1e-6, 1e-4}) {
      ClusterOptions o;
      o.eps = eps;
      Clustering at_once = Ok(ClusterVertices(topo, p0.data(), p1.data(), o));
      o.refine = false;
      ClusterReport rep;
      Clustering later = Ok(ClusterVertices(topo, p0.data(), p1.data(), o, &rep));
      const uint32_t before = later.count;
      const std::vector<uint32_t> unrefined = later.label;
      RefineClusters(topo, p0.data(), p1.data(), rep.eps, &later);
      ExpectPartition(later, topo);
      EXPECT_EQ(later.count, at_once.count) << name << " eps " << eps;
      EXPECT_EQ(later.label, at_once.label) << name << " eps " << eps;
      EXPECT_GT(before, 1u) << name << ": nothing for the refinement to do at eps " << eps;
      changed += later.label != unrefined;
    }
  }
  EXPECT_GT(changed, 0);
}

// The encoder's search fits the per-vertex motions once and grows clusters
// from them at several thresholds: each must equal a clustering from scratch.
TEST(Cluster, OneSetOfVertexMotionsServesEveryThreshold) {
  MCW_REQUIRE_DATA();
  const auto [p0, p1, topo] = ReadTwoFrames("cow.pc2", 10);
  ASSERT_FALSE(p0.empty());
  const VertexMotions motions = Ok(FitVertexMotions(topo, p0.data(), p1.data(), nullptr));
  std::vector<uint32_t> counts;
  for (bool refine : {false, true}) {
    for (double eps : {0.0, 1e-6, 1e-4}) {
      ClusterOptions o;
      o.eps = eps;
      o.refine = refine;
      ClusterReport shared_report, fresh_report;
      const Clustering shared =
          ClusterFromMotions(topo, p0.data(), p1.data(), motions, o, &shared_report);
      const Clustering fresh = Ok(ClusterVertices(topo, p0.data(), p1.data(), o, &fresh_report));
      ExpectPartition(shared, topo);
      EXPECT_EQ(shared.label, fresh.label) << "eps " << eps << " refine " << refine;
      EXPECT_EQ(shared_report.eps, fresh_report.eps) << "eps " << eps;
      counts.push_back(shared.count);
    }
  }
  // The thresholds give different clusterings (else the check says little).
  EXPECT_NE(counts[1], counts[2]);
}

TEST(Cluster, CeresRefinementLowersTheRobustCostOnNoisyNeighbourhoods) {
  // Points moved by a known affine map, with noise and 20% gross outliers.
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.01);
  std::uniform_real_distribution<double> u(-1, 1);
  const Affine truth = {1.05, 0.1, 0, 0.5, -0.1, 0.95, 0.02, -0.2, 0, 0.03, 1.0, 0.1};
  const size_t n = 200;
  std::vector<double> p0(3 * n), p1(3 * n);
  std::vector<uint32_t> idx(n);
  for (size_t i = 0; i < n; ++i) {
    idx[i] = uint32_t(i);
    for (int c = 0; c < 3; ++c) p0[3 * i + c] = u(rng);
    for (int r = 0; r < 3; ++r) {
      p1[3 * i + r] = truth[4 * r] * p0[3 * i] + truth[4 * r + 1] * p0[3 * i + 1] +
                      truth[4 * r + 2] * p0[3 * i + 2] + truth[4 * r + 3] + noise(rng);
      if (i % 5 == 0) p1[3 * i + r] += 2 * u(rng);  // outlier
    }
  }
  const double scale = 0.05;
  const Affine ls = FitAffine(p0.data(), p1.data(), idx.data(), n, 1e-12);
  const Affine robust = RefineAffineRobust(p0.data(), p1.data(), idx.data(), n, ls, scale);
  const double c_ls = RobustAffineCost(ls, p0.data(), p1.data(), idx.data(), n, scale);
  const double c_robust = RobustAffineCost(robust, p0.data(), p1.data(), idx.data(), n, scale);
  EXPECT_LT(c_robust, 0.8 * c_ls);
  // And it recovers the true motion better than least squares.
  double e_ls = 0, e_robust = 0;
  for (int i = 0; i < 12; ++i) {
    e_ls += (ls[i] - truth[i]) * (ls[i] - truth[i]);
    e_robust += (robust[i] - truth[i]) * (robust[i] - truth[i]);
  }
  EXPECT_LT(e_robust, e_ls);
}

}  // namespace
}  // namespace mcw
