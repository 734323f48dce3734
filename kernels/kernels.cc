// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Backend tables and names.
#include "kernels/kernels.h"

#include <sys/mman.h>

#include <cstring>

#include "kernels/highway/highway.h"
#include "kernels/opencl/opencl.h"
#include "kernels/scalar/scalar.h"

namespace mcw::kernels {

const char* SchemeName(Scheme s) {
  switch (s) {
    case Scheme::k20:
      return "2,0";
    case Scheme::k22:
      return "2,2";
    case Scheme::k42:
      return "4,2";
  }
  return "?";
}

const char* BackendName(Backend b) {
  switch (b) {
    case Backend::kScalar:
      return "scalar";
    case Backend::kHighway:
      return "highway";
    case Backend::kOpenCL:
      return "opencl";
  }
  return "?";
}

void AdviseHugePages(void* p, size_t bytes) {
#ifdef MADV_HUGEPAGE
  const uintptr_t begin =
      (reinterpret_cast<uintptr_t>(p) + kHugePageBytes - 1) / kHugePageBytes * kHugePageBytes;
  const uintptr_t end = (reinterpret_cast<uintptr_t>(p) + bytes) / kHugePageBytes * kHugePageBytes;
  // Advice only: where it fails (no THP, an old kernel), pages stay 4 KiB.
  if (end > begin) (void)::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)p;
  (void)bytes;
#endif
}

std::vector<int32_t> LaneIndex(const uint32_t* label, size_t V) {
  std::vector<int32_t> idx(3 * V);
  for (size_t v = 0; v < V; ++v)
    for (int c = 0; c < 3; ++c) idx[3 * v + c] = static_cast<int32_t>(3 * label[v] + c);
  return idx;
}

namespace {

// Frame t's compensation values (t >= 1).
const int32_t* DispOf(const GofArgs& a, size_t t) { return a.disp + (t - 1) * a.disp_stride; }

LiftArgs LevelArgs(const GofArgs& a, uint32_t level, size_t count) {
  return LiftArgs{a.scheme,   a.data,        a.lanes, count, size_t(1) << (level - 1),
                  a.boundary, a.fixed_first, a.pitch};
}

}  // namespace

Status ForwardGofWith(const Kernels& k, const GofArgs& a) {
  // Compensation, then the levels from the finest up.
  if (a.lane_index)
    for (size_t t = 1; t < a.n; ++t)
      MCW_RETURN_IF_ERROR(
          k.apply_displacement(a.data + t * a.pitch, a.lane_index, DispOf(a, t), a.lanes, -1));
  size_t count = a.n;
  for (uint32_t l = 1; l <= a.levels; ++l) {
    MCW_RETURN_IF_ERROR(k.lift_forward(LevelArgs(a, l, count)));
    count = (count + 1) / 2;
  }
  return Status::Ok();
}

Status InverseGofWith(const Kernels& k, const GofArgs& a) {
  // The source frames, then the levels from the coarsest down, then the compensation.
  if (a.src)
    for (size_t t = 0; t < a.n; ++t)
      std::memcpy(a.data + t * a.pitch, a.src + t * a.src_pitch, a.lanes * sizeof(int32_t));
  std::vector<size_t> counts(a.levels + 1);
  counts[0] = a.n;
  for (uint32_t l = 1; l <= a.levels; ++l) counts[l] = (counts[l - 1] + 1) / 2;
  for (uint32_t l = a.levels; l >= 1; --l)
    MCW_RETURN_IF_ERROR(k.lift_inverse(LevelArgs(a, l, counts[l - 1])));
  if (a.lane_index)
    for (size_t t = 1; t < a.n; ++t)
      MCW_RETURN_IF_ERROR(
          k.apply_displacement(a.data + t * a.pitch, a.lane_index, DispOf(a, t), a.lanes, +1));
  return Status::Ok();
}

Status QuantizeFramesWith(const Kernels& k, const QuantizeFramesArgs& a) {
  for (size_t e = 0; e < a.count; ++e) {
    const size_t at = size_t(a.frames[e]) * a.pitch;
    if (a.c)
      MCW_RETURN_IF_ERROR(k.quantize(a.c + at, a.q + at, a.lanes, a.steps[e], a.roundings[e]));
    if (a.dq) MCW_RETURN_IF_ERROR(k.dequantize(a.q + at, a.dq + at, a.lanes, a.steps[e]));
  }
  return Status::Ok();
}

namespace {

// A kernel that cannot fail as a table entry: it runs, then reports Ok.
template <auto F>
struct AlwaysOk;
template <typename... A, void (*F)(A...)>
struct AlwaysOk<F> {
  static Status Call(A... a) {
    F(a...);
    return Status::Ok();
  }
};

// The batched calls of a per-call table, one by one.
template <const Kernels& (*Table)()>
Status ForwardGofOf(const GofArgs& a) {
  return ForwardGofWith(Table(), a);
}
template <const Kernels& (*Table)()>
Status InverseGofOf(const GofArgs& a) {
  return InverseGofWith(Table(), a);
}
template <const Kernels& (*Table)()>
Status QuantizeFramesOf(const QuantizeFramesArgs& a) {
  return QuantizeFramesWith(Table(), a);
}

}  // namespace

const Kernels& ScalarKernels() {
  static const Kernels k = {
      Backend::kScalar,
      AlwaysOk<scalar::LiftForward>::Call,
      AlwaysOk<scalar::LiftInverse>::Call,
      AlwaysOk<scalar::ApplyDisplacement>::Call,
      AlwaysOk<scalar::Quantize>::Call,
      AlwaysOk<scalar::Dequantize>::Call,
      AlwaysOk<scalar::AffineNormals>::Call,
      AlwaysOk<scalar::MeanResiduals>::Call,
      ForwardGofOf<ScalarKernels>,
      InverseGofOf<ScalarKernels>,
      QuantizeFramesOf<ScalarKernels>,
  };
  return k;
}

const Kernels& HighwayKernels() {
  static const Kernels k = {
      Backend::kHighway,
      AlwaysOk<highway::LiftForward>::Call,
      AlwaysOk<highway::LiftInverse>::Call,
      AlwaysOk<highway::ApplyDisplacement>::Call,
      AlwaysOk<highway::Quantize>::Call,
      AlwaysOk<highway::Dequantize>::Call,
      AlwaysOk<highway::AffineNormals>::Call,
      AlwaysOk<highway::MeanResiduals>::Call,
      ForwardGofOf<HighwayKernels>,
      InverseGofOf<HighwayKernels>,
      QuantizeFramesOf<HighwayKernels>,
  };
  return k;
}

const Kernels* GetKernels(Backend b, std::string* why, int device) {
  switch (b) {
    case Backend::kScalar:
      return &ScalarKernels();
    case Backend::kHighway:
      return &HighwayKernels();
    case Backend::kOpenCL:
      return opencl::Kernels(why, device);
  }
  return nullptr;
}

std::vector<BackendInfo> ListBackends() {
  std::vector<BackendInfo> out;
  out.push_back({Backend::kScalar, true, "reference C++"});
  out.push_back(
      {Backend::kHighway, true, std::string("SIMD target ") + highway::ChosenTargetName()});
  // Every device of every platform, usable or not (the detail says why not).
  std::string why;
  const std::vector<opencl::DeviceInfo> devices = opencl::Devices(&why);
  if (devices.empty()) out.push_back({Backend::kOpenCL, false, why});
  for (size_t i = 0; i < devices.size(); ++i) {
    std::string unusable;
    const bool ok = opencl::Kernels(&unusable, int(i)) != nullptr;
    out.push_back({Backend::kOpenCL, ok, ok ? devices[i].description : unusable, int(i)});
  }
  return out;
}

}  // namespace mcw::kernels
