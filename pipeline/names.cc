// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The names of mcw.h's enums, as the settings line, the CLI and info print them.
#include "kernels/kernels.h"
#include "pipeline/kernel_enums.h"
#include "pipeline/mcw.h"

namespace mcw {

const char* SchemeName(Scheme s) { return kernels::SchemeName(ToKernels(s)); }

const char* BackendName(Backend b) { return kernels::BackendName(ToKernels(b)); }

}  // namespace mcw
