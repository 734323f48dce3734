// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The OpenCL backend (internal to kernels/): the kernels of kernels.cl run
// on one OpenCL device, chosen by its index among every platform's devices
// (Devices; GetKernels' `device`, else MCW_OPENCL_DEVICE=N, else 0): PoCL
// on the CPU here. Every call returns its Status: an OpenCL API call that
// failed gives kUnavailable, naming the call and the error code.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "kernels/kernels.h"

namespace mcw::kernels::opencl {

// Devices with an index at or past this one are listed but not used.
constexpr size_t kMaxDevices = 16;

struct DeviceInfo {
  std::string platform, name;
  std::string description;  // "PLATFORM / DEVICE (OpenCL C version)"
};
// Every device of every platform, in the order the indices count them
// (empty, and `why` set, when there is none).
std::vector<DeviceInfo> Devices(std::string* why);

// Null (and `why` set) when device `device` (-1: MCW_OPENCL_DEVICE or 0)
// does not exist or cannot run the kernels.
const mcw::kernels::Kernels* Kernels(std::string* why, int device = -1);
// "PLATFORM / DEVICE (OpenCL C version)" of that device.
std::string DeviceDescription(int device = -1);
// Seconds this thread's OpenCL kernels ran, transfers excluded: counted only
// with MCW_OPENCL_PROFILE=1 (command queues then ask for profiling events).
double KernelSeconds();
// The name of an OpenCL error code ("CL_OUT_OF_RESOURCES").
const char* ErrorName(int code);

}  // namespace mcw::kernels::opencl
