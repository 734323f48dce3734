// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Every backend against the scalar reference: every compiled Highway target
// and the OpenCL device, on random inputs (including the int32 extremes and
// lengths that are not multiples of any vector width), bit for bit.
#include <gtest/gtest.h>
#include <hwy/highway.h>
#include <hwy/targets.h>

#include <cstdlib>
#include <functional>
#include <random>
#include <cstring>
#include <string>

#include "kernels/kernels.h"

namespace mcw::kernels {
namespace {

// Runs `body` once per backend to test: each Highway target, then OpenCL.
void ForEachBackend(const std::function<void(const Kernels&, const std::string&)>& body) {
  for (int64_t target : hwy::SupportedAndGeneratedTargets()) {
    hwy::SetSupportedTargetsForTest(target);
    body(HighwayKernels(), std::string("highway/") + hwy::TargetName(target));
  }
  hwy::SetSupportedTargetsForTest(0);
  std::string why;
  const Kernels* cl = GetKernels(Backend::kOpenCL, &why);
  if (!cl) {
    // CI installs PoCL: there the OpenCL backend must be tested, not skipped.
    if (std::getenv("CI")) FAIL() << "OpenCL unavailable in CI: " << why;
    std::fprintf(stderr, "OpenCL unavailable here (%s): only the Highway targets were compared\n", why.c_str());
    return;
  }
  body(*cl, "opencl");
  EXPECT_EQ(cl->take_error(), "");
}

std::vector<int32_t> Random(size_t n, uint32_t seed, bool extremes = true) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int32_t> wide(INT32_MIN, INT32_MAX), small(-5000, 5000);
  std::vector<int32_t> v(n);
  for (size_t i = 0; i < n; ++i) {
    const int kind = int(rng() % 8);
    v[i] = (extremes && kind == 0) ? wide(rng) : small(rng);
    if (extremes && kind == 1) v[i] = (rng() & 1) ? INT32_MIN : INT32_MAX;
  }
  return v;
}

TEST(Backends, LiftingMatchesTheScalarReference) {
  const Kernels& ref = ScalarKernels();
  ForEachBackend([&](const Kernels& k, const std::string& name) {
    for (Scheme s : {Scheme::k20, Scheme::k22, Scheme::k42}) {
      for (size_t n : {2u, 3u, 4u, 5u, 6u, 7u, 8u, 9u, 16u, 17u, 64u}) {
        // 2500 lanes: more than one Highway block of lanes (kLiftBlock).
        for (size_t lanes : {1u, 7u, 37u, 300u, 2500u}) {
          // Variants: step 1 or 2, boundary or mirror, fixed first sample;
          // frames packed, padded to a cache line (FramePitch), or 3 apart more.
          for (int variant = 0; variant < 12; ++variant) {
            const size_t step = (variant & 1) ? 2 : 1;
            const int layout = variant / 4;
            const size_t pitch = layout == 0 ? lanes : layout == 1 ? FramePitch(lanes) : lanes + 3;
            auto data = Random(n * step * pitch, uint32_t(n * 1000 + lanes * 10 + variant));
            auto bnd = Random(lanes, 99);
            const auto orig = data;
            auto expect = data;
            LiftArgs a{s, data.data(), lanes, n, step, (variant & 2) ? bnd.data() : nullptr, (variant & 3) == 3, pitch};
            LiftArgs e = a;
            e.base = expect.data();
            const std::string what = name + " " + SchemeName(s) + " n=" + std::to_string(n) + " lanes=" +
                                     std::to_string(lanes) + " pitch=" + std::to_string(pitch);
            k.lift_forward(a);
            ref.lift_forward(e);
            ASSERT_EQ(data, expect) << "forward " << what;
            for (size_t i = 0; i < data.size(); ++i) {
              ASSERT_TRUE(i % pitch < lanes || data[i] == orig[i]) << "padding at " << i << " written: " << what;
            }
            k.lift_inverse(a);
            ref.lift_inverse(e);
            ASSERT_EQ(data, expect) << "inverse " << what;
            ASSERT_EQ(data, orig) << "round trip " << what;
          }
        }
      }
    }
  });
}

TEST(Backends, ElementwiseKernelsMatchTheScalarReference) {
  const Kernels& ref = ScalarKernels();
  ForEachBackend([&](const Kernels& k, const std::string& name) {
    for (size_t n : {1u, 5u, 33u, 1000u, 3001u}) {
      const auto c = Random(n, uint32_t(n));
      for (int32_t step : {1, 2, 3, 7, 64, 1000, 1 << 20, INT32_MAX}) {
        for (int32_t frac : {0, 5, 8}) {
          const int32_t rounding = int32_t((int64_t(step) * frac) / 16);
          std::vector<int32_t> q(n), qr(n), d(n), dr(n);
          k.quantize(c.data(), q.data(), n, step, std::min(rounding, step - 1));
          ref.quantize(c.data(), qr.data(), n, step, std::min(rounding, step - 1));
          ASSERT_EQ(q, qr) << name << " quantize step " << step;
          k.dequantize(q.data(), d.data(), n, step);
          ref.dequantize(q.data(), dr.data(), n, step);
          ASSERT_EQ(d, dr) << name << " dequantize step " << step;
        }
      }
      // Displacements: random labels over 5 clusters.
      const size_t V = n, lanes = 3 * V;
      std::vector<uint32_t> label(V);
      for (size_t v = 0; v < V; ++v) label[v] = uint32_t((v * 7919) % 5);
      const auto idx = LaneIndex(label.data(), V);
      const auto disp = Random(15, 3);
      auto f = Random(lanes, 4), fr = f;
      for (int sign : {+1, -1}) {
        k.apply_displacement(f.data(), idx.data(), disp.data(), lanes, sign);
        ref.apply_displacement(fr.data(), idx.data(), disp.data(), lanes, sign);
        ASSERT_EQ(f, fr) << name << " displacement";
      }
    }
  });
}

TEST(Backends, GatherKernelsMatchTheScalarReference) {
  const Kernels& ref = ScalarKernels();
  std::mt19937 rng(7);
  ForEachBackend([&](const Kernels& k, const std::string& name) {
    for (size_t V : {1u, 6u, 13u, 257u, 1000u}) {
      // A random neighbour structure: 0..12 entries per vertex.
      std::vector<uint32_t> off(V + 1, 0), nb;
      for (size_t v = 0; v < V; ++v) {
        const uint32_t count = rng() % 13;
        for (uint32_t j = 0; j < count; ++j) nb.push_back(uint32_t(rng() % V));
        off[v + 1] = uint32_t(nb.size());
      }
      const auto q = Random(3 * V, uint32_t(V));
      std::vector<int32_t> r(3 * V), rr(3 * V);
      k.mean_residuals(q.data(), r.data(), off.data(), nb.data(), V);
      ref.mean_residuals(q.data(), rr.data(), off.data(), nb.data(), V);
      ASSERT_EQ(r, rr) << name << " mean residuals V=" << V;
      std::uniform_real_distribution<double> u(-1e4, 1e4);
      std::vector<double> p0(3 * V), p1(3 * V);
      for (auto& x : p0) x = u(rng);
      for (auto& x : p1) x = u(rng) * 1e-3 + 0.1;
      std::vector<double> o(V * kAffineNormalsStride), orf(V * kAffineNormalsStride);
      k.affine_normals(p0.data(), p1.data(), off.data(), nb.data(), V, o.data());
      ref.affine_normals(p0.data(), p1.data(), off.data(), nb.data(), V, orf.data());
      ASSERT_EQ(0, std::memcmp(o.data(), orf.data(), o.size() * sizeof(double))) << name << " affine V=" << V;
    }
  });
}

TEST(Backends, OpenClReportsWhatItIs) {
  bool found = false;
  for (const BackendInfo& b : ListBackends()) {
    if (b.backend != Backend::kOpenCL) continue;
    found = true;
    if (b.available) EXPECT_FALSE(b.detail.empty());
    else if (std::getenv("CI")) ADD_FAILURE() << "OpenCL unavailable in CI: " << b.detail;
  }
  EXPECT_TRUE(found);
}

}  // namespace
}  // namespace mcw::kernels
