// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Kernel throughput per backend, beside memcpy of the same buffers.
//
// Sizes are those of a real GOF: 64 frames of 10000 vertices (samba) as int32
// xyz, 7.7 MB, in an aligned buffer as the codec allocates it. "lift" is one forward lifting level
// (predict + update) over the whole GOF, the level that touches every frame; bytes/s counts the GOF
// buffer once, items/s counts vertex-frames. For OpenCL two figures: the whole
// call (host buffers wrapped, kernels, results mapped back: "with
// transfers") and the kernels' own time from profiling events ("kernel").
#include <benchmark/benchmark.h>
#include <hwy/targets.h>

#include <cstring>
#include <random>
#include <vector>

#include "kernels/kernels.h"
#include "kernels/opencl/opencl.h"

namespace {

using namespace mcw::kernels;

constexpr size_t kFrames = 64, kVertices = 10000, kLanes = 3 * kVertices;

std::vector<int32_t>& Gof() {
  static std::vector<int32_t> g = [] {
    std::vector<int32_t> v(kFrames * kLanes);
    std::mt19937 rng(1);
    for (auto& x : v) x = int32_t(rng() % 20000) - 10000;
    return v;
  }();
  return g;
}

const Kernels* Backend(int b) {
  if (b == 0) return &ScalarKernels();
  if (b == 1) return &HighwayKernels();
  return GetKernels(mcw::kernels::Backend::kOpenCL);
}

void SetRates(benchmark::State& state, size_t bytes, size_t vertex_frames) {
  state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(bytes));
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(vertex_frames));
}

void BM_Memcpy(benchmark::State& state) {
  auto& src = Gof();
  std::vector<int32_t> dst(src.size());
  for (auto _ : state) {
    std::memcpy(dst.data(), src.data(), src.size() * 4);
    benchmark::DoNotOptimize(dst.data());
    benchmark::ClobberMemory();
  }
  SetRates(state, src.size() * 4, kFrames * kVertices);
}
BENCHMARK(BM_Memcpy)->UseRealTime();

// range(2): vertices; range(3): frames packed (0) or FramePitch apart (1),
// as the codec's GOF buffers hold them. With 10000 vertices (samba's size
// class) 12 V is a multiple of 64 and both are the same: every frame starts
// on a cache line. With 10001, packed frames sit at every alignment (the
// layout before GOF buffers were padded), padded ones on cache lines again.
void BM_Lift(benchmark::State& state) {
  const Kernels* k = Backend(int(state.range(0)));
  if (!k) {
    state.SkipWithError("backend unavailable");
    return;
  }
  const Scheme scheme = static_cast<Scheme>(state.range(1));
  const size_t lanes = 3 * size_t(state.range(2));
  const size_t pitch = state.range(3) ? FramePitch(lanes) : lanes;
  AlignedVector<int32_t> data(kFrames * pitch);
  for (size_t i = 0; i < data.size(); ++i) data[i] = Gof()[i % Gof().size()];
  std::vector<int32_t> boundary(lanes, 7);
  LiftArgs a{scheme, data.data(), lanes, kFrames, 1, boundary.data(), true, pitch};
  const double cl0 = state.range(0) == 2 ? opencl::KernelSeconds() : 0;
  for (auto _ : state) {
    if (!k->lift_forward(a).ok()) state.SkipWithError("the kernel call failed");
    benchmark::DoNotOptimize(data.data());
    benchmark::ClobberMemory();
  }
  if (state.range(0) == 2) {
    const double kernel = opencl::KernelSeconds() - cl0;
    state.counters["kernel_GBps"] =
        benchmark::Counter(double(state.iterations()) * kFrames * lanes * 4 / kernel / 1e9);
  }
  SetRates(state, kFrames * lanes * 4, kFrames * lanes / 3);
}
BENCHMARK(BM_Lift)
    ->ArgsProduct({{0, 1, 2}, {0, 1, 2}, {10000, 10001}, {1}})
    ->ArgsProduct({{0, 1, 2}, {0, 1, 2}, {10001}, {0}})
    ->ArgNames({"backend(0=scalar,1=highway,2=opencl)", "scheme(0=2.0,1=2.2,2=4.2)", "vertices",
                "frames(0=packed,1=padded)"})
    ->UseRealTime();

void BM_Quantize(benchmark::State& state) {
  const Kernels* k = Backend(int(state.range(0)));
  if (!k) {
    state.SkipWithError("backend unavailable");
    return;
  }
  auto& c = Gof();
  std::vector<int32_t> q(c.size());
  for (auto _ : state) {
    if (!k->quantize(c.data(), q.data(), c.size(), 27, 11).ok())
      state.SkipWithError("the kernel call failed");
    benchmark::DoNotOptimize(q.data());
  }
  SetRates(state, c.size() * 4, kFrames * kVertices);
}
BENCHMARK(BM_Quantize)->Arg(0)->Arg(1)->Arg(2)->UseRealTime();

void BM_Displacement(benchmark::State& state) {
  const Kernels* k = Backend(int(state.range(0)));
  if (!k) {
    state.SkipWithError("backend unavailable");
    return;
  }
  std::vector<int32_t> frame(Gof().begin(), Gof().begin() + kLanes), disp(3 * 64, 5);
  std::vector<uint32_t> label(kVertices);
  for (size_t v = 0; v < kVertices; ++v) label[v] = uint32_t(v % 64);
  const auto idx = LaneIndex(label.data(), kVertices);
  int sign = 1;
  for (auto _ : state) {
    if (!k->apply_displacement(frame.data(), idx.data(), disp.data(), kLanes, sign).ok())
      state.SkipWithError("the kernel call failed");
    sign = -sign;
    benchmark::DoNotOptimize(frame.data());
  }
  SetRates(state, kLanes * 4, kVertices);
}
BENCHMARK(BM_Displacement)->Arg(0)->Arg(1)->Arg(2)->UseRealTime();

// A grid mesh's traversed neighbours (about 3 per vertex) for the gathers.
void Grid(std::vector<uint32_t>* off, std::vector<uint32_t>* nb, bool closed_ring) {
  const size_t w = 100;
  off->assign(kVertices + 1, 0);
  nb->clear();
  for (size_t v = 0; v < kVertices; ++v) {
    const size_t x = v % w, y = v / w;
    auto add = [&](size_t u) { nb->push_back(uint32_t(u)); };
    if (x > 0) add(v - 1);
    if (y > 0) add(v - w);
    if (x > 0 && y > 0) add(v - w - 1);
    if (closed_ring) {
      if (x + 1 < w) add(v + 1);
      if (y + 1 < kVertices / w) add(v + w);
      if (x + 1 < w && y + 1 < kVertices / w) add(v + w + 1);
    }
    (*off)[v + 1] = uint32_t(nb->size());
  }
}

void BM_MeanResiduals(benchmark::State& state) {
  const Kernels* k = Backend(int(state.range(0)));
  if (!k) {
    state.SkipWithError("backend unavailable");
    return;
  }
  std::vector<uint32_t> off, nb;
  Grid(&off, &nb, false);
  std::vector<int32_t> q(Gof().begin(), Gof().begin() + kLanes), r(kLanes);
  for (auto _ : state) {
    if (!k->mean_residuals(q.data(), r.data(), off.data(), nb.data(), kVertices).ok())
      state.SkipWithError("the kernel call failed");
    benchmark::DoNotOptimize(r.data());
  }
  SetRates(state, kLanes * 4, kVertices);
}
BENCHMARK(BM_MeanResiduals)->Arg(0)->Arg(1)->Arg(2)->UseRealTime();

void BM_AffineNormals(benchmark::State& state) {
  const Kernels* k = Backend(int(state.range(0)));
  if (!k) {
    state.SkipWithError("backend unavailable");
    return;
  }
  std::vector<uint32_t> off, nb;
  Grid(&off, &nb, true);
  std::vector<double> p0(kLanes), p1(kLanes), out(kVertices * kAffineNormalsStride);
  for (size_t i = 0; i < kLanes; ++i) {
    p0[i] = double(Gof()[i]);
    p1[i] = p0[i] + 1.5;
  }
  for (auto _ : state) {
    if (!k->affine_normals(p0.data(), p1.data(), off.data(), nb.data(), kVertices, out.data()).ok())
      state.SkipWithError("the kernel call failed");
    benchmark::DoNotOptimize(out.data());
  }
  SetRates(state, kLanes * 16, kVertices);
}
BENCHMARK(BM_AffineNormals)->Arg(0)->Arg(1)->Arg(2)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::AddCustomContext("highway_target",
                              hwy::TargetName(hwy::SupportedAndGeneratedTargets().front()));
  std::string why;
  benchmark::AddCustomContext("opencl", GetKernels(mcw::kernels::Backend::kOpenCL, &why)
                                            ? opencl::DeviceDescription()
                                            : why);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
