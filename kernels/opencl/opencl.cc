// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The OpenCL runtime wrapper and the backend's kernel calls.
//
// One context and program per process (built on first use from the embedded
// kernels.cl); one in-order command queue and one set of cl_kernel objects per
// thread, since clSetKernelArg on a shared kernel is not thread-safe. Host
// arrays are wrapped with CL_MEM_USE_HOST_PTR: on a CPU device (PoCL) the
// kernels then work in place, and mapping the buffer after the kernel makes
// the results visible to the host as the OpenCL memory model requires.
#define CL_TARGET_OPENCL_VERSION 120
#include "kernels/opencl/opencl.h"

#include <CL/cl.h>

#include <cstdlib>
#include <mutex>
#include <vector>

#include "kernels/lifting_plan.h"
#include "kernels/opencl/kernels_cl.h"

namespace mcw::kernels::opencl {

const char* ErrorName(int code) {
  switch (code) {
#define MCW_CL_ERROR(e) \
  case e: return #e;
    MCW_CL_ERROR(CL_SUCCESS)
    MCW_CL_ERROR(CL_DEVICE_NOT_FOUND)
    MCW_CL_ERROR(CL_DEVICE_NOT_AVAILABLE)
    MCW_CL_ERROR(CL_COMPILER_NOT_AVAILABLE)
    MCW_CL_ERROR(CL_MEM_OBJECT_ALLOCATION_FAILURE)
    MCW_CL_ERROR(CL_OUT_OF_RESOURCES)
    MCW_CL_ERROR(CL_OUT_OF_HOST_MEMORY)
    MCW_CL_ERROR(CL_PROFILING_INFO_NOT_AVAILABLE)
    MCW_CL_ERROR(CL_MEM_COPY_OVERLAP)
    MCW_CL_ERROR(CL_IMAGE_FORMAT_MISMATCH)
    MCW_CL_ERROR(CL_IMAGE_FORMAT_NOT_SUPPORTED)
    MCW_CL_ERROR(CL_BUILD_PROGRAM_FAILURE)
    MCW_CL_ERROR(CL_MAP_FAILURE)
    MCW_CL_ERROR(CL_MISALIGNED_SUB_BUFFER_OFFSET)
    MCW_CL_ERROR(CL_EXEC_STATUS_ERROR_FOR_EVENTS_IN_WAIT_LIST)
    MCW_CL_ERROR(CL_COMPILE_PROGRAM_FAILURE)
    MCW_CL_ERROR(CL_LINKER_NOT_AVAILABLE)
    MCW_CL_ERROR(CL_LINK_PROGRAM_FAILURE)
    MCW_CL_ERROR(CL_DEVICE_PARTITION_FAILED)
    MCW_CL_ERROR(CL_KERNEL_ARG_INFO_NOT_AVAILABLE)
    MCW_CL_ERROR(CL_INVALID_VALUE)
    MCW_CL_ERROR(CL_INVALID_DEVICE_TYPE)
    MCW_CL_ERROR(CL_INVALID_PLATFORM)
    MCW_CL_ERROR(CL_INVALID_DEVICE)
    MCW_CL_ERROR(CL_INVALID_CONTEXT)
    MCW_CL_ERROR(CL_INVALID_QUEUE_PROPERTIES)
    MCW_CL_ERROR(CL_INVALID_COMMAND_QUEUE)
    MCW_CL_ERROR(CL_INVALID_HOST_PTR)
    MCW_CL_ERROR(CL_INVALID_MEM_OBJECT)
    MCW_CL_ERROR(CL_INVALID_IMAGE_FORMAT_DESCRIPTOR)
    MCW_CL_ERROR(CL_INVALID_IMAGE_SIZE)
    MCW_CL_ERROR(CL_INVALID_SAMPLER)
    MCW_CL_ERROR(CL_INVALID_BINARY)
    MCW_CL_ERROR(CL_INVALID_BUILD_OPTIONS)
    MCW_CL_ERROR(CL_INVALID_PROGRAM)
    MCW_CL_ERROR(CL_INVALID_PROGRAM_EXECUTABLE)
    MCW_CL_ERROR(CL_INVALID_KERNEL_NAME)
    MCW_CL_ERROR(CL_INVALID_KERNEL_DEFINITION)
    MCW_CL_ERROR(CL_INVALID_KERNEL)
    MCW_CL_ERROR(CL_INVALID_ARG_INDEX)
    MCW_CL_ERROR(CL_INVALID_ARG_VALUE)
    MCW_CL_ERROR(CL_INVALID_ARG_SIZE)
    MCW_CL_ERROR(CL_INVALID_KERNEL_ARGS)
    MCW_CL_ERROR(CL_INVALID_WORK_DIMENSION)
    MCW_CL_ERROR(CL_INVALID_WORK_GROUP_SIZE)
    MCW_CL_ERROR(CL_INVALID_WORK_ITEM_SIZE)
    MCW_CL_ERROR(CL_INVALID_GLOBAL_OFFSET)
    MCW_CL_ERROR(CL_INVALID_EVENT_WAIT_LIST)
    MCW_CL_ERROR(CL_INVALID_EVENT)
    MCW_CL_ERROR(CL_INVALID_OPERATION)
    MCW_CL_ERROR(CL_INVALID_GL_OBJECT)
    MCW_CL_ERROR(CL_INVALID_BUFFER_SIZE)
    MCW_CL_ERROR(CL_INVALID_MIP_LEVEL)
    MCW_CL_ERROR(CL_INVALID_GLOBAL_WORK_SIZE)
    MCW_CL_ERROR(CL_INVALID_PROPERTY)
    MCW_CL_ERROR(CL_INVALID_IMAGE_DESCRIPTOR)
    MCW_CL_ERROR(CL_INVALID_COMPILER_OPTIONS)
    MCW_CL_ERROR(CL_INVALID_LINKER_OPTIONS)
    MCW_CL_ERROR(CL_INVALID_DEVICE_PARTITION_COUNT)
#undef MCW_CL_ERROR
    case -1001: return "CL_PLATFORM_NOT_FOUND_KHR";
  }
  return "CL_UNKNOWN_ERROR";
}

namespace {

std::string InfoString(cl_platform_id p, cl_platform_info what) {
  size_t n = 0;
  clGetPlatformInfo(p, what, 0, nullptr, &n);
  std::string s(n, '\0');
  clGetPlatformInfo(p, what, n, s.data(), nullptr);
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}
std::string InfoString(cl_device_id d, cl_device_info what) {
  size_t n = 0;
  clGetDeviceInfo(d, what, 0, nullptr, &n);
  std::string s(n, '\0');
  clGetDeviceInfo(d, what, n, s.data(), nullptr);
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

// The process-wide part: platform, device, context, built program.
struct Runtime {
  bool ok = false;
  std::string why, description;
  cl_device_id device = nullptr;
  cl_context context = nullptr;
  cl_program program = nullptr;

  static Runtime& Get() {
    static Runtime rt;
    static std::once_flag once;
    std::call_once(once, [] { rt.Init(); });
    return rt;
  }

  void Init() {
    cl_uint np = 0;
    cl_int err = clGetPlatformIDs(0, nullptr, &np);
    if (err != CL_SUCCESS || np == 0) {
      why = std::string("no OpenCL platform (") + (err == CL_SUCCESS ? "none installed" : ErrorName(err)) +
            "): install an OpenCL driver such as pocl-opencl-icd";
      return;
    }
    std::vector<cl_platform_id> platforms(np);
    clGetPlatformIDs(np, platforms.data(), nullptr);
    // Every device of every platform, in order; MCW_OPENCL_DEVICE picks one.
    std::vector<std::pair<cl_platform_id, cl_device_id>> all;
    for (cl_platform_id p : platforms) {
      cl_uint nd = 0;
      if (clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, 0, nullptr, &nd) != CL_SUCCESS || nd == 0) continue;
      std::vector<cl_device_id> devs(nd);
      clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, nd, devs.data(), nullptr);
      for (cl_device_id d : devs) all.emplace_back(p, d);
    }
    if (all.empty()) {
      why = "no OpenCL device on any of the " + std::to_string(np) + " platforms";
      return;
    }
    size_t pick = 0;
    if (const char* e = std::getenv("MCW_OPENCL_DEVICE")) pick = std::strtoul(e, nullptr, 10);
    if (pick >= all.size()) {
      why = "MCW_OPENCL_DEVICE=" + std::to_string(pick) + " but only " + std::to_string(all.size()) + " devices";
      return;
    }
    device = all[pick].second;
    cl_device_fp_config fp64 = 0;
    clGetDeviceInfo(device, CL_DEVICE_DOUBLE_FP_CONFIG, sizeof fp64, &fp64, nullptr);
    description = InfoString(all[pick].first, CL_PLATFORM_NAME) + " / " + InfoString(device, CL_DEVICE_NAME) + " (" +
                  InfoString(device, CL_DEVICE_OPENCL_C_VERSION) + ")";
    if (!fp64) {
      why = description + ": no double precision (cl_khr_fp64), which the affine kernel needs";
      return;
    }
    context = clCreateContext(nullptr, 1, &device, nullptr, nullptr, &err);
    if (err != CL_SUCCESS) {
      why = std::string("clCreateContext: ") + ErrorName(err);
      return;
    }
    const char* src = kKernelsCl;
    program = clCreateProgramWithSource(context, 1, &src, nullptr, &err);
    if (err != CL_SUCCESS) {
      why = std::string("clCreateProgramWithSource: ") + ErrorName(err);
      return;
    }
    err = clBuildProgram(program, 1, &device, "-cl-std=CL1.2", nullptr, nullptr);
    if (err != CL_SUCCESS) {
      size_t n = 0;
      clGetProgramBuildInfo(program, device, CL_PROGRAM_BUILD_LOG, 0, nullptr, &n);
      std::string log(n, '\0');
      clGetProgramBuildInfo(program, device, CL_PROGRAM_BUILD_LOG, n, log.data(), nullptr);
      why = std::string("building the kernels: ") + ErrorName(err) + ": " + log;
      return;
    }
    ok = true;
  }
};

// Per thread: queue, kernels, the first error not yet taken, kernel time.
struct ThreadState {
  cl_command_queue queue = nullptr;
  cl_kernel lift = nullptr, disp = nullptr, quant = nullptr, dequant = nullptr, mean = nullptr,
            affine = nullptr;
  std::string error;
  double kernel_seconds = 0;
  std::vector<cl_event> pending;
  bool ready = false;

  ~ThreadState() {
    for (cl_kernel k : {lift, disp, quant, dequant, mean, affine})
      if (k) clReleaseKernel(k);
    if (queue) clReleaseCommandQueue(queue);
  }

  bool Init() {
    if (ready) return true;
    Runtime& rt = Runtime::Get();
    if (!rt.ok) return Fail("OpenCL unavailable: " + rt.why);
    cl_int err = CL_SUCCESS;
    queue = clCreateCommandQueue(rt.context, rt.device, CL_QUEUE_PROFILING_ENABLE, &err);
    if (err != CL_SUCCESS) return Fail(std::string("clCreateCommandQueue: ") + ErrorName(err));
    struct {
      cl_kernel* k;
      const char* name;
    } list[] = {{&lift, "lift_level"}, {&disp, "apply_displacement"},
                {&quant, "quantize"},       {&dequant, "dequantize"},  {&mean, "mean_residuals"},
                {&affine, "affine_normals"}};
    for (auto& e : list) {
      *e.k = clCreateKernel(rt.program, e.name, &err);
      if (err != CL_SUCCESS) return Fail(std::string("clCreateKernel ") + e.name + ": " + ErrorName(err));
    }
    ready = true;
    return true;
  }

  bool Fail(const std::string& what) {
    if (error.empty()) error = what;
    return false;
  }
  bool Check(cl_int err, const char* what) {
    if (err == CL_SUCCESS) return true;
    return Fail(std::string("OpenCL ") + what + ": " + ErrorName(err));
  }
};

ThreadState& State() {
  thread_local ThreadState st;
  return st;
}

// A host array wrapped as a buffer for one call.
class Buffer {
 public:
  Buffer(ThreadState& st, const void* host, size_t bytes, bool writable) : st_(st), bytes_(bytes) {
    if (bytes == 0) return;
    cl_int err = CL_SUCCESS;
    const cl_mem_flags flags = (writable ? CL_MEM_READ_WRITE : CL_MEM_READ_ONLY) | CL_MEM_USE_HOST_PTR;
    mem_ = clCreateBuffer(Runtime::Get().context, flags, bytes, const_cast<void*>(host), &err);
    st.Check(err, "clCreateBuffer");
  }
  ~Buffer() {
    if (mem_) clReleaseMemObject(mem_);
  }
  Buffer(const Buffer&) = delete;
  cl_mem* arg() { return &mem_; }
  bool ok() const { return bytes_ == 0 || mem_ != nullptr; }
  // Queues the map and unmap that make the device's writes visible in the
  // host array (after the kernels before them on the in-order queue); the
  // caller's Finish waits for them, so one call waits once.
  bool Sync() {
    if (!mem_) return true;
    cl_int err = CL_SUCCESS;
    void* p = clEnqueueMapBuffer(st_.queue, mem_, CL_FALSE, CL_MAP_READ, 0, bytes_, 0, nullptr, nullptr, &err);
    if (!st_.Check(err, "clEnqueueMapBuffer")) return false;
    return st_.Check(clEnqueueUnmapMemObject(st_.queue, mem_, p, 0, nullptr, nullptr), "clEnqueueUnmapMemObject");
  }

 private:
  ThreadState& st_;
  size_t bytes_;
  cl_mem mem_ = nullptr;
};

template <typename T>
bool Arg(ThreadState& st, cl_kernel k, cl_uint i, const T& v) {
  return st.Check(clSetKernelArg(k, i, sizeof(T), &v), "clSetKernelArg");
}

// Enqueues a kernel over a 1-D range of g items in work-groups of `local`
// (32 by default, which PoCL runs as SIMD loops over the items), without
// waiting: calls on the in-order queue run one after the other, and Finish
// waits for them all.
bool Enqueue(ThreadState& st, cl_kernel k, size_t g, size_t local = 32) {
  if (g == 0) return true;
  size_t global = (g + local - 1) / local * local;
  cl_event ev = nullptr;
  if (!st.Check(clEnqueueNDRangeKernel(st.queue, k, 1, nullptr, &global, &local, 0, nullptr, &ev),
                "clEnqueueNDRangeKernel"))
    return false;
  st.pending.push_back(ev);
  return true;
}

// Waits for everything queued and adds the kernels' run time (profiling events).
bool Finish(ThreadState& st) {
  bool ok = st.Check(clFinish(st.queue), "clFinish");
  for (cl_event ev : st.pending) {
    cl_ulong t0 = 0, t1 = 0;
    if (clGetEventProfilingInfo(ev, CL_PROFILING_COMMAND_START, sizeof t0, &t0, nullptr) == CL_SUCCESS &&
        clGetEventProfilingInfo(ev, CL_PROFILING_COMMAND_END, sizeof t1, &t1, nullptr) == CL_SUCCESS && t1 > t0) {
      st.kernel_seconds += (t1 - t0) * 1e-9;
    }
    clReleaseEvent(ev);
  }
  st.pending.clear();
  return ok;
}

// LIFT_ITEM_LANES in kernels.cl.
constexpr size_t kLiftItemLanes = 256;

void Lift(const LiftArgs& a, bool forward) {
  if (a.n < 2) return;
  ThreadState& st = State();
  if (!st.Init()) return;
  const LevelPlan plan(a.n, a.boundary != nullptr);
  // Row table (see lift_level): the predict neighbours, then the update's
  // details; one spare entry so that the buffer is never empty.
  const size_t first = plan.FirstUpdated(a.fixed_first);
  const bool update = a.scheme != Scheme::k20 && plan.h > 0 && first < plan.m;
  const size_t updates = update ? plan.m - first : 0;
  std::vector<cl_int> rows(4 * plan.h + 2 * updates + 1);
  for (size_t k = 0; k < plan.h; ++k) {
    const ptrdiff_t sk = static_cast<ptrdiff_t>(k);
    rows[4 * k] = cl_int(plan.Even(sk));
    rows[4 * k + 1] = cl_int(plan.Even(sk + 1));
    rows[4 * k + 2] = cl_int(plan.Even(sk - 1));
    rows[4 * k + 3] = cl_int(plan.Even(sk + 2));
  }
  for (size_t u = 0; u < updates; ++u) {
    const ptrdiff_t j = static_cast<ptrdiff_t>(first + u);
    rows[4 * plan.h + 2 * u] = cl_int(plan.Detail(j - 1));
    rows[4 * plan.h + 2 * u + 1] = cl_int(plan.Detail(j));
  }
  const size_t span = (a.n - 1) * a.step * a.frame_pitch() + a.lanes;
  static const int32_t kNoBoundary = 0;
  Buffer data(st, a.base, span * sizeof(int32_t), true);
  Buffer bnd(st, plan.use_boundary ? a.boundary : &kNoBoundary,
             plan.use_boundary ? a.lanes * sizeof(int32_t) : sizeof(int32_t), false);
  Buffer tbl(st, rows.data(), rows.size() * sizeof(cl_int), false);
  if (!data.ok() || !bnd.ok() || !tbl.ok()) return;
  // Neighbour index n stands for the boundary (the plan yields it only when used).
  const cl_uint lanes = cl_uint(a.lanes), pitch = cl_uint(a.frame_pitch()), step = cl_uint(a.step), n = cl_uint(a.n),
                h = cl_uint(plan.h), f = cl_uint(first), nu = cl_uint(updates);
  const cl_int scheme = cl_int(a.scheme), fwd = forward ? 1 : 0;
  cl_kernel k = st.lift;
  if (Arg(st, k, 0, *data.arg()) && Arg(st, k, 1, *bnd.arg()) && Arg(st, k, 2, *tbl.arg()) && Arg(st, k, 3, lanes) &&
      Arg(st, k, 4, pitch) && Arg(st, k, 5, step) && Arg(st, k, 6, n) && Arg(st, k, 7, h) && Arg(st, k, 8, f) &&
      Arg(st, k, 9, nu) && Arg(st, k, 10, scheme) && Arg(st, k, 11, fwd) && Enqueue(st, k, (a.lanes + kLiftItemLanes - 1) / kLiftItemLanes, 1))
    data.Sync();
  Finish(st);
}

void LiftForward(const LiftArgs& a) { Lift(a, true); }
void LiftInverse(const LiftArgs& a) { Lift(a, false); }

void ApplyDisplacement(int32_t* frame, const int32_t* lane_index, const int32_t* disp, size_t lanes, int sign) {
  ThreadState& st = State();
  if (!st.Init() || lanes == 0) return;
  int32_t max_index = 0;
  for (size_t i = 0; i < lanes; ++i) max_index = std::max(max_index, lane_index[i]);
  Buffer f(st, frame, lanes * 4, true), li(st, lane_index, lanes * 4, false), d(st, disp, size_t(max_index + 1) * 4, false);
  const cl_uint n = cl_uint(lanes);
  const cl_int s = sign;
  if (f.ok() && li.ok() && d.ok() && Arg(st, st.disp, 0, *f.arg()) && Arg(st, st.disp, 1, *li.arg()) &&
      Arg(st, st.disp, 2, *d.arg()) && Arg(st, st.disp, 3, n) && Arg(st, st.disp, 4, s) && Enqueue(st, st.disp, lanes))
    f.Sync();
  Finish(st);
}

void Quantize(const int32_t* c, int32_t* q, size_t n, int32_t step, int32_t rounding) {
  ThreadState& st = State();
  if (!st.Init() || n == 0) return;
  Buffer in(st, c, n * 4, false), out(st, q, n * 4, true);
  const cl_uint nn = cl_uint(n), s = cl_uint(step), r = cl_uint(rounding);
  if (in.ok() && out.ok() && Arg(st, st.quant, 0, *in.arg()) && Arg(st, st.quant, 1, *out.arg()) &&
      Arg(st, st.quant, 2, nn) && Arg(st, st.quant, 3, s) && Arg(st, st.quant, 4, r) && Enqueue(st, st.quant, n))
    out.Sync();
  Finish(st);
}

void Dequantize(const int32_t* q, int32_t* c, size_t n, int32_t step) {
  ThreadState& st = State();
  if (!st.Init() || n == 0) return;
  Buffer in(st, q, n * 4, false), out(st, c, n * 4, true);
  const cl_uint nn = cl_uint(n), s = cl_uint(step);
  if (in.ok() && out.ok() && Arg(st, st.dequant, 0, *in.arg()) && Arg(st, st.dequant, 1, *out.arg()) &&
      Arg(st, st.dequant, 2, nn) && Arg(st, st.dequant, 3, s) && Enqueue(st, st.dequant, n))
    out.Sync();
  Finish(st);
}

void MeanResiduals(const int32_t* q, int32_t* r, const uint32_t* pn_offsets, const uint32_t* pn, size_t V) {
  ThreadState& st = State();
  if (!st.Init() || V == 0) return;
  static const uint32_t kNone = 0;
  const size_t npn = pn_offsets[V];
  Buffer bq(st, q, V * 12, false), br(st, r, V * 12, true), bo(st, pn_offsets, (V + 1) * 4, false),
      bp(st, npn ? pn : &kNone, std::max<size_t>(1, npn) * 4, false);
  const cl_uint v = cl_uint(V);
  if (bq.ok() && br.ok() && bo.ok() && bp.ok() && Arg(st, st.mean, 0, *bq.arg()) && Arg(st, st.mean, 1, *br.arg()) &&
      Arg(st, st.mean, 2, *bo.arg()) && Arg(st, st.mean, 3, *bp.arg()) && Arg(st, st.mean, 4, v) && Enqueue(st, st.mean, V))
    br.Sync();
  Finish(st);
}

void AffineNormals(const double* p0, const double* p1, const uint32_t* ring_offsets, const uint32_t* ring, size_t V,
                   double* out) {
  ThreadState& st = State();
  if (!st.Init() || V == 0) return;
  static const uint32_t kNone = 0;
  const size_t nr = ring_offsets[V];
  Buffer b0(st, p0, V * 24, false), b1(st, p1, V * 24, false), bo(st, ring_offsets, (V + 1) * 4, false),
      br(st, nr ? ring : &kNone, std::max<size_t>(1, nr) * 4, false),
      bout(st, out, V * kAffineNormalsStride * sizeof(double), true);
  const cl_uint v = cl_uint(V);
  if (b0.ok() && b1.ok() && bo.ok() && br.ok() && bout.ok() && Arg(st, st.affine, 0, *b0.arg()) &&
      Arg(st, st.affine, 1, *b1.arg()) && Arg(st, st.affine, 2, *bo.arg()) && Arg(st, st.affine, 3, *br.arg()) &&
      Arg(st, st.affine, 4, v) && Arg(st, st.affine, 5, *bout.arg()) && Enqueue(st, st.affine, V))
    bout.Sync();
  Finish(st);
}

std::string TakeError() {
  std::string e;
  e.swap(State().error);
  return e;
}

}  // namespace

const mcw::kernels::Kernels* Kernels(std::string* why) {
  Runtime& rt = Runtime::Get();
  if (!rt.ok) {
    if (why) *why = rt.why;
    return nullptr;
  }
  static const mcw::kernels::Kernels k = {Backend::kOpenCL, LiftForward, LiftInverse, ApplyDisplacement, Quantize,
                                          Dequantize,       AffineNormals, MeanResiduals, TakeError};
  return &k;
}

std::string DeviceDescription() { return Runtime::Get().description; }

double KernelSeconds() { return State().kernel_seconds; }

}  // namespace mcw::kernels::opencl
