// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Every backend against the scalar reference: every compiled Highway target
// and the OpenCL device, on random inputs (including the int32 extremes and
// lengths that are not multiples of any vector width), bit for bit.
#include <gtest/gtest.h>
#include <hwy/highway.h>
#include <hwy/targets.h>

#include <algorithm>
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
    std::fprintf(stderr, "OpenCL unavailable here (%s): only the Highway targets were compared\n",
                 why.c_str());
    return;
  }
  body(*cl, "opencl");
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
            LiftArgs a{s,
                       data.data(),
                       lanes,
                       n,
                       step,
                       (variant & 2) ? bnd.data() : nullptr,
                       (variant & 3) == 3,
                       pitch};
            LiftArgs e = a;
            e.base = expect.data();
            const std::string what = name + " " + SchemeName(s) + " n=" + std::to_string(n) +
                                     " lanes=" + std::to_string(lanes) +
                                     " pitch=" + std::to_string(pitch);
            EXPECT_TRUE(k.lift_forward(a).ok());
            EXPECT_TRUE(ref.lift_forward(e).ok());
            ASSERT_EQ(data, expect) << "forward " << what;
            for (size_t i = 0; i < data.size(); ++i) {
              ASSERT_TRUE(i % pitch < lanes || data[i] == orig[i])
                  << "padding at " << i << " written: " << what;
            }
            EXPECT_TRUE(k.lift_inverse(a).ok());
            EXPECT_TRUE(ref.lift_inverse(e).ok());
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
          EXPECT_TRUE(k.quantize(c.data(), q.data(), n, step, std::min(rounding, step - 1)).ok());
          EXPECT_TRUE(
              ref.quantize(c.data(), qr.data(), n, step, std::min(rounding, step - 1)).ok());
          ASSERT_EQ(q, qr) << name << " quantize step " << step;
          EXPECT_TRUE(k.dequantize(q.data(), d.data(), n, step).ok());
          EXPECT_TRUE(ref.dequantize(q.data(), dr.data(), n, step).ok());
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
        EXPECT_TRUE(k.apply_displacement(f.data(), idx.data(), disp.data(), lanes, sign).ok());
        EXPECT_TRUE(ref.apply_displacement(fr.data(), idx.data(), disp.data(), lanes, sign).ok());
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
      EXPECT_TRUE(k.mean_residuals(q.data(), r.data(), off.data(), nb.data(), V).ok());
      EXPECT_TRUE(ref.mean_residuals(q.data(), rr.data(), off.data(), nb.data(), V).ok());
      ASSERT_EQ(r, rr) << name << " mean residuals V=" << V;
      std::uniform_real_distribution<double> u(-1e4, 1e4);
      std::vector<double> p0(3 * V), p1(3 * V);
      for (auto& x : p0) x = u(rng);
      for (auto& x : p1) x = u(rng) * 1e-3 + 0.1;
      std::vector<double> o(V * kAffineNormalsStride), orf(V * kAffineNormalsStride);
      EXPECT_TRUE(k.affine_normals(p0.data(), p1.data(), off.data(), nb.data(), V, o.data()).ok());
      EXPECT_TRUE(
          ref.affine_normals(p0.data(), p1.data(), off.data(), nb.data(), V, orf.data()).ok());
      ASSERT_EQ(0, std::memcmp(o.data(), orf.data(), o.size() * sizeof(double)))
          << name << " affine V=" << V;
    }
  });
}

// The per-call kernels keep their device buffers from call to call (and the
// neighbour lists while unchanged): calls of falling and rising sizes, a
// list changed in place between calls (the same pointers, other values),
// and means of extreme values, which round at half-integers of either sign.
TEST(Backends, RepeatedCallsMatchTheScalarReference) {
  const Kernels& ref = ScalarKernels();
  ForEachBackend([&](const Kernels& k, const std::string& name) {
    for (size_t V : {2000u, 3u, 700u, 700u}) {
      std::vector<uint32_t> off(V + 1, 0), nb;
      for (size_t v = 0; v < V; ++v) {
        for (uint32_t j = 0; j < uint32_t(v % 4); ++j) nb.push_back(uint32_t((v + 5 * j + 1) % V));
        off[v + 1] = uint32_t(nb.size());
      }
      std::vector<int32_t> q = Random(3 * V, uint32_t(V) + 11);
      for (size_t i = 0; i < q.size(); i += 5) q[i] = (i & 1) ? INT32_MIN : INT32_MAX;
      for (size_t i = 2; i < q.size(); i += 7) q[i] = -int32_t(i % 3) - 1;
      for (int round = 0; round < 2; ++round) {
        std::vector<int32_t> r(3 * V), rr(3 * V);
        ASSERT_TRUE(k.mean_residuals(q.data(), r.data(), off.data(), nb.data(), V).ok());
        ASSERT_TRUE(ref.mean_residuals(q.data(), rr.data(), off.data(), nb.data(), V).ok());
        ASSERT_EQ(r, rr) << name << " mean residuals V=" << V << " round " << round;
        // The same arrays with other neighbours for the second round.
        for (auto& u : nb) u = uint32_t((u * 3 + 1) % V);
      }
      std::vector<int32_t> c = Random(5 * V, uint32_t(V)), qk(5 * V), qr(5 * V);
      ASSERT_TRUE(k.quantize(c.data(), qk.data(), c.size(), 7, 3).ok());
      ASSERT_TRUE(ref.quantize(c.data(), qr.data(), c.size(), 7, 3).ok());
      ASSERT_EQ(qk, qr) << name << " quantize V=" << V;
    }
  });
}

// The batched GOF calls level by level through the scalar reference's
// per-call kernels (written out here, apart from ForwardGofWith).
void ReferenceForward(const GofArgs& a) {
  const Kernels& ref = ScalarKernels();
  if (a.lane_index) {
    for (size_t t = 1; t < a.n; ++t)
      EXPECT_TRUE(ref.apply_displacement(a.data + t * a.pitch, a.lane_index,
                                         a.disp + (t - 1) * a.disp_stride, a.lanes, -1)
                      .ok());
  }
  size_t count = a.n;
  for (uint32_t l = 1; l <= a.levels; ++l) {
    EXPECT_TRUE(ref.lift_forward({a.scheme, a.data, a.lanes, count, size_t(1) << (l - 1),
                                  a.boundary, a.fixed_first, a.pitch})
                    .ok());
    count = (count + 1) / 2;
  }
}
void ReferenceInverse(const GofArgs& a) {
  const Kernels& ref = ScalarKernels();
  if (a.src)
    for (size_t t = 0; t < a.n; ++t)
      for (size_t i = 0; i < a.lanes; ++i) a.data[t * a.pitch + i] = a.src[t * a.src_pitch + i];
  std::vector<size_t> counts = {a.n};
  for (uint32_t l = 1; l <= a.levels; ++l) counts.push_back((counts.back() + 1) / 2);
  for (uint32_t l = a.levels; l >= 1; --l)
    EXPECT_TRUE(ref.lift_inverse({a.scheme, a.data, a.lanes, counts[l - 1], size_t(1) << (l - 1),
                                  a.boundary, a.fixed_first, a.pitch})
                    .ok());
  if (a.lane_index) {
    for (size_t t = 1; t < a.n; ++t)
      EXPECT_TRUE(ref.apply_displacement(a.data + t * a.pitch, a.lane_index,
                                         a.disp + (t - 1) * a.disp_stride, a.lanes, +1)
                      .ok());
  }
}

// Levels whose sample counts are all 2 or more.
uint32_t MaxLevels(size_t n) {
  uint32_t l = 0;
  for (size_t count = n; count >= 2; count = (count + 1) / 2) ++l;
  return l;
}

// The scalar table itself, then every other backend.
void ForEveryBackend(const std::function<void(const Kernels&, const std::string&)>& body) {
  body(ScalarKernels(), "scalar");
  ForEachBackend(body);
}

TEST(Backends, BatchedGofTransformMatchesTheLevelByLevelReference) {
  ForEveryBackend([&](const Kernels& k, const std::string& name) {
    for (Scheme s : {Scheme::k20, Scheme::k22, Scheme::k42}) {
      for (size_t n : {1u, 2u, 3u, 5u, 8u, 9u, 17u, 33u, 64u}) {
        // 2500 lanes: more than one Highway block and several OpenCL work-items.
        for (size_t lanes : {1u, 37u, 2500u}) {
          // Variants: boundary or mirror; fixed first sample or not;
          // compensation or not; frames packed or padded; all levels or one.
          for (int variant = 0; variant < 32; ++variant) {
            const bool boundary = variant & 1, fixed_first = variant & 2, compensate = variant & 4;
            const size_t pitch = (variant & 8) ? FramePitch(lanes) + 16 : lanes;
            const uint32_t levels =
                (variant & 16) ? std::min<uint32_t>(1, MaxLevels(n)) : MaxLevels(n);
            const uint32_t seed = uint32_t(n * 1000 + lanes * 10 + variant);
            auto data = Random(n * pitch, seed);
            const auto bnd = Random(lanes, seed + 1);
            // Compensation: 5 clusters, lane index 3 * label + c.
            std::vector<int32_t> lane_index(lanes), disp = Random(n * 15, seed + 2);
            for (size_t i = 0; i < lanes; ++i)
              lane_index[i] = int32_t(3 * ((i / 3 * 7) % 5) + i % 3);
            const auto orig = data;
            auto expect = data;
            GofArgs a{s, levels, n, lanes, data.data(), pitch};
            a.boundary = boundary ? bnd.data() : nullptr;
            a.fixed_first = fixed_first;
            if (compensate) {
              a.lane_index = lane_index.data();
              a.disp = disp.data();
              a.disp_stride = 15;
            }
            GofArgs e = a;
            e.data = expect.data();
            const std::string what = name + " " + SchemeName(s) + " n=" + std::to_string(n) +
                                     " lanes=" + std::to_string(lanes) +
                                     " variant=" + std::to_string(variant);
            EXPECT_TRUE(k.forward_gof(a).ok());
            ReferenceForward(e);
            ASSERT_EQ(data, expect) << "forward " << what;
            for (size_t i = 0; i < data.size(); ++i)
              ASSERT_TRUE(i % pitch < lanes || data[i] == orig[i])
                  << "padding at " << i << " written: " << what;
            // Inverse in place, then from a separate source into other frames.
            const auto coeff = data;
            EXPECT_TRUE(k.inverse_gof(a).ok());
            ReferenceInverse(e);
            ASSERT_EQ(data, expect) << "inverse " << what;
            ASSERT_EQ(data, orig) << "round trip " << what;
            const size_t out_pitch = FramePitch(lanes);
            std::vector<int32_t> out(n * out_pitch, 7), out_ref = out;
            auto src = coeff;
            a.src = src.data();
            a.src_pitch = pitch;
            a.data = out.data();
            a.pitch = out_pitch;
            e = a;
            e.data = out_ref.data();
            EXPECT_TRUE(k.inverse_gof(a).ok());
            ReferenceInverse(e);
            ASSERT_EQ(out, out_ref) << "inverse from src " << what;
            ASSERT_EQ(src, coeff) << "src written: " << what;
            for (size_t t = 0; t < n; ++t)
              for (size_t i = 0; i < lanes; ++i)
                ASSERT_EQ(out[t * out_pitch + i], orig[t * pitch + i]) << what;
          }
        }
      }
    }
  });
}

TEST(Backends, BatchedQuantizeFramesMatchesTheReference) {
  const Kernels& ref = ScalarKernels();
  ForEveryBackend([&](const Kernels& k, const std::string& name) {
    for (size_t lanes : {1u, 5u, 33u, 1000u, 3001u}) {
      const size_t n = 17, pitch = FramePitch(lanes);
      const auto c = Random(n * pitch, uint32_t(lanes));
      // Frames out of order, with gaps (0, 4, 9 and 10 are not listed).
      const std::vector<uint32_t> frames = {16, 1, 2, 3, 8, 7, 5, 6, 11, 12, 13, 14, 15};
      std::vector<int32_t> steps, roundings;
      for (size_t e = 0; e < frames.size(); ++e) {
        const int32_t step = int32_t(1 + e * e * 37);
        steps.push_back(step);
        roundings.push_back(std::min<int32_t>(int32_t(e * 11), step - 1));
      }
      const std::vector<int32_t> fill(n * pitch, -3);
      for (int mode = 0; mode < 3;
           ++mode) {  // quantize and dequantize; quantize only; dequantize only
        auto q = fill, dq = fill, q_ref = fill, dq_ref = fill;
        if (mode == 2) q = q_ref = Random(n * pitch, uint32_t(lanes + 5), false);
        const QuantizeFramesArgs a{lanes,
                                   pitch,
                                   mode == 2 ? nullptr : c.data(),
                                   q.data(),
                                   mode == 1 ? nullptr : dq.data(),
                                   frames.size(),
                                   frames.data(),
                                   steps.data(),
                                   mode == 2 ? nullptr : roundings.data()};
        QuantizeFramesArgs e = a;
        e.q = q_ref.data();
        e.dq = mode == 1 ? nullptr : dq_ref.data();
        EXPECT_TRUE(k.quantize_frames(a).ok());
        // The reference: per-call kernels, frame by frame.
        for (size_t i = 0; i < frames.size(); ++i) {
          const size_t at = size_t(frames[i]) * pitch;
          if (e.c) {
            EXPECT_TRUE(ref.quantize(e.c + at, e.q + at, lanes, steps[i], roundings[i]).ok());
          }
          if (e.dq) {
            EXPECT_TRUE(ref.dequantize(e.q + at, e.dq + at, lanes, steps[i]).ok());
          }
        }
        const std::string what =
            name + " lanes=" + std::to_string(lanes) + " mode=" + std::to_string(mode);
        ASSERT_EQ(q, q_ref) << what;
        ASSERT_EQ(dq, dq_ref) << what;
        // Unlisted frames and the padding are untouched.
        for (uint32_t t : {0u, 4u, 9u, 10u})
          for (size_t i = 0; i < pitch; ++i)
            ASSERT_EQ(dq[t * pitch + i], -3) << what << " frame " << t;
      }
    }
  });
}

TEST(Backends, OpenClDevicesAreListedAndAnUnknownOneIsAnError) {
  std::string why;
  EXPECT_EQ(GetKernels(Backend::kOpenCL, &why, 999), nullptr);
  EXPECT_NE(why.find("999"), std::string::npos) << why;
  // Every listed device, by its index, is what GetKernels gives for it.
  int next = 0;
  for (const BackendInfo& b : ListBackends()) {
    if (b.backend != Backend::kOpenCL || b.device < 0) continue;
    EXPECT_EQ(b.device, next++);
    std::string w;
    EXPECT_EQ(GetKernels(Backend::kOpenCL, &w, b.device) != nullptr, b.available)
        << b.detail << " " << w;
  }
}

TEST(Backends, OpenClReportsWhatItIs) {
  bool found = false;
  for (const BackendInfo& b : ListBackends()) {
    if (b.backend != Backend::kOpenCL) continue;
    found = true;
    if (b.available)
      EXPECT_FALSE(b.detail.empty());
    else if (std::getenv("CI"))
      ADD_FAILURE() << "OpenCL unavailable in CI: " << b.detail;
  }
  EXPECT_TRUE(found);
}

// An OpenCL call that cannot be made (a buffer past any device's largest
// allocation) returns kUnavailable naming the call, and leaves the thread's
// next call unaffected.
TEST(Backends, OpenClFailureIsTheCallsStatus) {
  const Kernels* cl = GetKernels(Backend::kOpenCL);
  if (!cl) GTEST_SKIP() << "OpenCL unavailable here";
  int32_t c = 5, q = 0;
  const Status s = cl->quantize(&c, &q, size_t(1) << 40, 2, 0);
  EXPECT_EQ(s.code(), StatusCode::kUnavailable);
  EXPECT_NE(s.message().find("clCreateBuffer"), std::string::npos) << s.message();
  EXPECT_TRUE(cl->quantize(&c, &q, 1, 2, 0).ok());
  EXPECT_EQ(q, 2);
}

}  // namespace
}  // namespace mcw::kernels
