// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The names of mcw.h's enums, as the settings line, the CLI and info print them.
#include "kernels/kernels.h"
#include "pipeline/kernel_enums.h"
#include "pipeline/mcw.h"

namespace mcw {

const char* TargetKindName(TargetKind k) {
  switch (k) {
    case TargetKind::kKg:
      return "kg";
    case TargetKind::kBpvf:
      return "bpvf";
    case TargetKind::kMaxError:
      return "max-error";
    case TargetKind::kLossless:
      return "lossless";
  }
  return "?";
}

const char* CompensationName(Compensation c) {
  switch (c) {
    case Compensation::kOff:
      return "off";
    case Compensation::kOn:
      return "on";
    case Compensation::kAuto:
      return "auto";
    case Compensation::kAffine:
      return "affine";
  }
  return "?";
}

const char* PredictorName(Predictor p) {
  switch (p) {
    case Predictor::kNone:
      return "none";
    case Predictor::kSpatial:
      return "spatial";
  }
  return "?";
}

const char* SchemeName(Scheme s) { return kernels::SchemeName(ToKernels(s)); }

const char* BackendName(Backend b) { return kernels::BackendName(ToKernels(b)); }

}  // namespace mcw
