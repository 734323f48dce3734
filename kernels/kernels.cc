// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Backend tables and names.
#include "kernels/kernels.h"

#include "kernels/highway/highway.h"
#include "kernels/opencl/opencl.h"
#include "kernels/scalar/scalar.h"

namespace mcw::kernels {

const char* SchemeName(Scheme s) {
  switch (s) {
    case Scheme::k20: return "2,0";
    case Scheme::k22: return "2,2";
    case Scheme::k42: return "4,2";
  }
  return "?";
}

const char* BackendName(Backend b) {
  switch (b) {
    case Backend::kScalar: return "scalar";
    case Backend::kHighway: return "highway";
    case Backend::kOpenCL: return "opencl";
  }
  return "?";
}

std::vector<int32_t> LaneIndex(const uint32_t* label, size_t V) {
  std::vector<int32_t> idx(3 * V);
  for (size_t v = 0; v < V; ++v)
    for (int c = 0; c < 3; ++c) idx[3 * v + c] = static_cast<int32_t>(3 * label[v] + c);
  return idx;
}

namespace {
std::string NoError() { return {}; }
}  // namespace

const Kernels& ScalarKernels() {
  static const Kernels k = {
      Backend::kScalar,       scalar::LiftForward, scalar::LiftInverse,   scalar::ApplyDisplacement,
      scalar::Quantize,       scalar::Dequantize,  scalar::AffineNormals, scalar::MeanResiduals,
      NoError,
  };
  return k;
}

const Kernels& HighwayKernels() {
  static const Kernels k = {
      Backend::kHighway,       highway::LiftForward, highway::LiftInverse,   highway::ApplyDisplacement,
      highway::Quantize,       highway::Dequantize,  highway::AffineNormals, highway::MeanResiduals,
      NoError,
  };
  return k;
}

const Kernels* GetKernels(Backend b, std::string* why) {
  switch (b) {
    case Backend::kScalar: return &ScalarKernels();
    case Backend::kHighway: return &HighwayKernels();
    case Backend::kOpenCL: return opencl::Kernels(why);
  }
  return nullptr;
}

std::vector<BackendInfo> ListBackends() {
  std::vector<BackendInfo> out;
  out.push_back({Backend::kScalar, true, "reference C++"});
  out.push_back({Backend::kHighway, true, std::string("SIMD target ") + highway::ChosenTargetName()});
  std::string why;
  const bool cl = opencl::Kernels(&why) != nullptr;
  out.push_back({Backend::kOpenCL, cl, cl ? opencl::DeviceDescription() : why});
  return out;
}

}  // namespace mcw::kernels
