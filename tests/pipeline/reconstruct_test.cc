// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// GOF reconstruction by lane ranges (ReconstructGof) against one pass over
// all lanes at once, on every backend.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <random>

#include "pipeline/gof.h"
#include "tests/test_util.h"

namespace mcw {
namespace {

TEST(LaneRanges, CoverEveryLaneInWholeVerticesAndCacheLines) {
  for (uint32_t V : {1u, 16u, 512u, 513u, 9971u}) {
    CodecConfig cfg;
    cfg.vertices = V;
    const std::vector<LaneRange> ranges = LaneRanges(cfg);
    ASSERT_FALSE(ranges.empty());
    size_t next = 0;
    for (const LaneRange& r : ranges) {
      EXPECT_EQ(r.begin, next);
      EXPECT_EQ(r.begin % 48, 0u);  // 16 int32 per line, 3 per vertex
      EXPECT_GT(r.size(), 0u);
      next = r.end;
    }
    EXPECT_EQ(next, cfg.lanes());
    if (V >= 1024) {
      EXPECT_GT(ranges.size(), 1u);
    }
  }
}

TEST(ReconstructGof, ByLaneRangesEqualsAllLanesAtOnce) {
  // 1000 vertices: two ranges, the second not a whole multiple of 48 lanes.
  const Sequence s = test::MakeWaveSequence(10, 2);
  const Topology topo = BuildTopology(s.mesh);
  CodecConfig cfg;
  cfg.vertices = 1000;
  cfg.frames = 17;
  cfg.gof_size = 17;
  const size_t lanes = cfg.lanes(), pitch = cfg.pitch();
  std::mt19937 rng(7);
  std::uniform_int_distribution<int32_t> value(-5000, 5000), disp(-40, 40);
  std::uniform_int_distribution<uint32_t> cluster(0, 2);
  GofData g;
  g.n = 17;
  g.boundary = true;
  g.layout = MakeLayout(g.n, true, 0, kernels::Scheme::k42);
  g.clusters = 3;
  for (uint32_t v = 0; v < cfg.vertices; ++v) g.label.push_back(cluster(rng));
  for (size_t i = 0; i < size_t(g.n) * g.clusters * 3; ++i) g.disp.push_back(disp(rng));
  g.coeff.resize(size_t(g.n) * pitch);
  for (int32_t& c : g.coeff) c = value(rng);
  std::vector<int32_t> next_key(lanes);
  for (int32_t& c : next_key) c = value(rng);

  for (kernels::Backend b :
       {kernels::Backend::kScalar, kernels::Backend::kHighway, kernels::Backend::kOpenCL}) {
    std::string why;
    const kernels::Kernels* k = kernels::GetKernels(b, &why);
    if (!k) {
      // CI installs PoCL: there the OpenCL backend must be tested, not skipped.
      if (std::getenv("CI"))
        ADD_FAILURE() << kernels::BackendName(b) << " unavailable in CI: " << why;
      else
        std::fprintf(stderr, "%s unavailable here (%s): not compared\n", kernels::BackendName(b),
                     why.c_str());
      continue;
    }
    const CodecContext ctx{cfg, topo, *k};
    const int32_t* const keys[] = {next_key.data(), nullptr};
    for (const int32_t* key : keys) {
      Buffer whole(size_t(g.n) * pitch, 0), ranged(size_t(g.n) * pitch, 0);
      const StatusOr<ReconstructionPlan> plan = PlanReconstruction(ctx, g, key);
      ASSERT_TRUE(plan.ok()) << plan.status().ToString();
      ASSERT_TRUE(ReconstructLanes(ctx, g, *plan, LaneRange{0, lanes}, whole.data(), pitch).ok());
      ASSERT_TRUE(ReconstructGof(ctx, g, key, ranged.data()).ok());
      for (uint32_t t = 0; t < g.n; ++t)
        for (size_t i = 0; i < lanes; ++i)
          ASSERT_EQ(ranged[t * pitch + i], whole[t * pitch + i])
              << kernels::BackendName(b) << " frame " << t << " lane " << i
              << (key ? " (boundary)" : "");
    }
  }
}

}  // namespace
}  // namespace mcw
