// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The OpenCL backend (internal to kernels/): the kernels of kernels.cl run
// through the first OpenCL platform and device found (MCW_OPENCL_DEVICE=N
// picks another), on PoCL here. Errors of the OpenCL API are kept per thread
// and returned by the table's take_error.
#pragma once

#include <string>

#include "kernels/kernels.h"

namespace mcw::kernels::opencl {

// Null (and `why` set) when no OpenCL platform/device works here.
const mcw::kernels::Kernels* Kernels(std::string* why);
// "PLATFORM / DEVICE (OpenCL C version)".
std::string DeviceDescription();
// Seconds this thread's OpenCL kernels ran (profiling events), transfers excluded.
double KernelSeconds();
// The name of an OpenCL error code ("CL_OUT_OF_RESOURCES").
const char* ErrorName(int code);

}  // namespace mcw::kernels::opencl
