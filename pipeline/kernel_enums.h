// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The public enums of mcw.h as the kernels' own. mcw.h keeps its own copies
// so that it does not expose the kernel table or its allocator; the values
// are the same (checked here), and the format stores them as they are.
#pragma once

#include "kernels/kernels.h"
#include "pipeline/mcw.h"

namespace mcw {

static_assert(uint8_t(Scheme::k20) == uint8_t(kernels::Scheme::k20) &&
              uint8_t(Scheme::k22) == uint8_t(kernels::Scheme::k22) &&
              uint8_t(Scheme::k42) == uint8_t(kernels::Scheme::k42));
static_assert(uint8_t(Backend::kScalar) == uint8_t(kernels::Backend::kScalar) &&
              uint8_t(Backend::kHighway) == uint8_t(kernels::Backend::kHighway) &&
              uint8_t(Backend::kOpenCL) == uint8_t(kernels::Backend::kOpenCL));

inline kernels::Scheme ToKernels(Scheme s) { return static_cast<kernels::Scheme>(s); }
inline Scheme FromKernels(kernels::Scheme s) { return static_cast<Scheme>(s); }
inline kernels::Backend ToKernels(Backend b) { return static_cast<kernels::Backend>(b); }

}  // namespace mcw
