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

// SamplesNeeded: whatever the subbands hold past the prefixes it names, the
// inverse transform gives the frames asked exactly (every scheme, level
// count, GOF length, with and without the boundary; single frames and
// ranges), on the scalar reference and Highway; and the prefixes are tight
// (changing the last sample of one changes some frame asked).
TEST(SamplesNeeded, PrefixesRebuildTheFramesAskedExactly) {
  const size_t lanes = 6, pitch = kernels::FramePitch(lanes);
  std::mt19937 rng(11);
  auto random = [&] { return int32_t(rng() % (1u << 20)) - (1 << 19); };
  // A last sample read whose change leaves every frame asked as it was: its
  // paths through the lifting cancel (seen for 4,2 n 64 frame 3: H_4), not
  // a read the index logic could drop. Allowed in at most 1 in 200.
  size_t last_reads = 0;
  std::vector<std::string> loose;
  for (kernels::Backend backend : {kernels::Backend::kScalar, kernels::Backend::kHighway}) {
    const kernels::Kernels* k = kernels::GetKernels(backend);
    ASSERT_NE(k, nullptr);
    for (kernels::Scheme scheme :
         {kernels::Scheme::k20, kernels::Scheme::k22, kernels::Scheme::k42}) {
      for (uint32_t levels : {0u, 1u, 2u, 3u}) {
        for (uint32_t n :
             {1u, 2u, 3u, 4u, 5u, 6u, 7u, 8u, 9u, 11u, 13u, 16u, 17u, 31u, 32u, 33u, 64u}) {
          for (bool boundary : {false, true}) {
            const GofLayout L = MakeLayout(n, boundary, levels, scheme);
            std::vector<int32_t> coeff(n * pitch), bound(lanes);
            for (int32_t& x : coeff) x = random();
            for (int32_t& x : bound) x = random();
            std::vector<int32_t> full = coeff;
            ASSERT_TRUE(InverseTransform(*k, L, full.data(), lanes, pitch, bound.data()).ok());
            std::vector<std::pair<uint32_t, uint32_t>> ranges;
            for (uint32_t t = 0; t < n; ++t) ranges.push_back({t, t + 1});
            ranges.push_back({0, n});
            ranges.push_back({n / 2, n});
            ranges.push_back({n / 3, std::min(n, n / 3 + 3)});
            for (auto [a, b] : ranges) {
              const std::vector<uint32_t> counts = SamplesNeeded(L, a, b);
              ASSERT_EQ(counts.size(), L.subbands.size());
              // Rebuilds with the samples past the prefixes (and, when
              // `tight` names a subband, its last sample read) changed.
              auto rebuilt_equal = [&](int tight) {
                std::vector<int32_t> part = coeff;
                for (size_t i = 0; i < L.subbands.size(); ++i) {
                  const std::vector<uint32_t>& pos = L.subbands[i].positions;
                  for (size_t j = counts[i]; j < pos.size(); ++j)
                    for (size_t c = 0; c < lanes; ++c) part[pos[j] * pitch + c] = random();
                  if (int(i) == tight)
                    for (size_t c = 0; c < lanes; ++c)
                      part[pos[counts[i] - 1] * pitch + c] += 1 << 16;
                }
                EXPECT_TRUE(InverseTransform(*k, L, part.data(), lanes, pitch, bound.data()).ok());
                for (uint32_t t = a; t < b; ++t)
                  for (size_t c = 0; c < lanes; ++c)
                    if (part[t * pitch + c] != full[t * pitch + c]) return false;
                return true;
              };
              const std::string where = std::string(kernels::SchemeName(scheme)) + " levels " +
                                        std::to_string(levels) + " n " + std::to_string(n) +
                                        (boundary ? " boundary" : " mirror") + " frames " +
                                        std::to_string(a) + ":" + std::to_string(b);
              EXPECT_TRUE(rebuilt_equal(-1)) << where;
              for (size_t i = 0; i < counts.size(); ++i) {
                ASSERT_LE(counts[i], L.subbands[i].positions.size()) << where;
                if (counts[i] > 0) {
                  ++last_reads;
                  if (rebuilt_equal(int(i)))
                    loose.push_back(where + " subband " + std::to_string(i));
                }
              }
            }
          }
        }
      }
    }
  }
  EXPECT_LE(loose.size() * 200, last_reads)
      << loose.size() << " of " << last_reads << ", first " << (loose.empty() ? "" : loose[0]);
}

}  // namespace
}  // namespace mcw
