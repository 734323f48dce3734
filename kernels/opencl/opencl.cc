// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The OpenCL runtime wrapper and the backend's kernel calls.
//
// Every device of every platform is listed once per process; a device's
// context and program are made on its first use (built from the embedded
// kernels.cl). Per thread and device: one in-order command queue, one set
// of cl_kernel objects (clSetKernelArg on a shared kernel is not
// thread-safe) and every device buffer the calls use (ThreadState owns
// them): created on the thread's first call that needs each and grown,
// never shrunk, so that a thread coding GOF after GOF (a reader's or an
// encoder's, whichever runs on it) allocates them once and no call creates
// a buffer of its own. Handles are owned by RAII wrappers.
//
// Two kinds of call:
//  - the batched ones (forward_gof, inverse_gof, quantize_frames): one write
//    of the frames and one of the parameters, one launch (every level, or
//    every frame, in it), one read, one wait;
//  - the per-call table entries (lift_forward, quantize, ...): each array
//    copied into the thread's device buffer for that argument (made on the
//    first call and grown, never made per call), the kernel, the outputs
//    copied back, one wait.
// Profiling events are asked for only with MCW_OPENCL_PROFILE=1 (then
// KernelSeconds adds up the kernels' time).
#define CL_TARGET_OPENCL_VERSION 120
#include "kernels/opencl/opencl.h"

#include <CL/cl.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <utility>
#include <vector>

#include "kernels/lifting_plan.h"
#include "kernels/opencl/kernels_cl.h"

namespace mcw::kernels::opencl {

const char* ErrorName(int code) {
  switch (code) {
#define MCW_CL_ERROR(e) \
  case e:               \
    return #e;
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
    case -1001:
      return "CL_PLATFORM_NOT_FOUND_KHR";
  }
  return "CL_UNKNOWN_ERROR";
}

namespace {

// An OpenCL handle released when it goes out of scope.
template <typename T, cl_int (*Release)(T)>
class Handle {
 public:
  Handle() = default;
  explicit Handle(T h) : h_(h) {}
  ~Handle() { Reset(); }
  Handle(Handle&& o) noexcept : h_(std::exchange(o.h_, nullptr)) {}
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      Reset();
      h_ = std::exchange(o.h_, nullptr);
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  T get() const { return h_; }
  const T* ptr() const { return &h_; }
  explicit operator bool() const { return h_ != nullptr; }

 private:
  void Reset() {
    if (h_) Release(h_);
    h_ = nullptr;
  }
  T h_ = nullptr;
};
using Context = Handle<cl_context, clReleaseContext>;
using Program = Handle<cl_program, clReleaseProgram>;
using Queue = Handle<cl_command_queue, clReleaseCommandQueue>;
using Kernel = Handle<cl_kernel, clReleaseKernel>;
using Mem = Handle<cl_mem, clReleaseMemObject>;
using Event = Handle<cl_event, clReleaseEvent>;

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

// The devices of every platform, in platform order, found once per process.
struct DeviceList {
  struct Entry {
    cl_platform_id platform;
    cl_device_id device;
    DeviceInfo info;
  };
  std::vector<Entry> all;
  std::string why;  // when `all` is empty

  static const DeviceList& Get() {
    static const DeviceList list = Find();
    return list;
  }

  static DeviceList Find() {
    DeviceList l;
    cl_uint np = 0;
    cl_int err = clGetPlatformIDs(0, nullptr, &np);
    if (err != CL_SUCCESS || np == 0) {
      l.why = std::string("no OpenCL platform (") +
              (err == CL_SUCCESS ? "none installed" : ErrorName(err)) +
              "): install an OpenCL driver such as pocl-opencl-icd";
      return l;
    }
    std::vector<cl_platform_id> platforms(np);
    clGetPlatformIDs(np, platforms.data(), nullptr);
    for (cl_platform_id p : platforms) {
      cl_uint nd = 0;
      if (clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, 0, nullptr, &nd) != CL_SUCCESS || nd == 0) continue;
      std::vector<cl_device_id> devs(nd);
      clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, nd, devs.data(), nullptr);
      for (cl_device_id d : devs) {
        DeviceInfo info;
        info.platform = InfoString(p, CL_PLATFORM_NAME);
        info.name = InfoString(d, CL_DEVICE_NAME);
        info.description = info.platform + " / " + info.name + " (" +
                           InfoString(d, CL_DEVICE_OPENCL_C_VERSION) + ")";
        l.all.push_back({p, d, std::move(info)});
      }
    }
    if (l.all.empty())
      l.why = "no OpenCL device on any of the " + std::to_string(np) + " platforms";
    return l;
  }
};

// The per-device part: context and built program.
struct Runtime {
  bool ok = false;
  std::string why, description;
  cl_device_id device = nullptr;
  Context context;
  Program program;
  bool profile = false;

  static Runtime& Get(size_t index) {
    static std::array<Runtime, kMaxDevices> rt;
    static std::array<std::once_flag, kMaxDevices> once;
    std::call_once(once[index], [index] { rt[index].Init(index); });
    return rt[index];
  }

  void Init(size_t index) {
    const DeviceList& list = DeviceList::Get();
    if (list.all.empty()) {
      why = list.why;
      return;
    }
    if (index >= list.all.size()) {
      why = "OpenCL device " + std::to_string(index) + " does not exist: there " +
            (list.all.size() == 1 ? "is 1 device (index 0)"
                                  : "are " + std::to_string(list.all.size()) + " devices (0.." +
                                        std::to_string(list.all.size() - 1) + ")") +
            ", see mcw info --backends";
      return;
    }
    device = list.all[index].device;
    description = list.all[index].info.description;
    const char* prof = std::getenv("MCW_OPENCL_PROFILE");
    profile = prof && std::string(prof) == "1";
    cl_device_fp_config fp64 = 0;
    clGetDeviceInfo(device, CL_DEVICE_DOUBLE_FP_CONFIG, sizeof fp64, &fp64, nullptr);
    if (!fp64) {
      why = description + ": no double precision (cl_khr_fp64), which the affine kernel needs";
      return;
    }
    cl_int err = CL_SUCCESS;
    context = Context(clCreateContext(nullptr, 1, &device, nullptr, nullptr, &err));
    if (err != CL_SUCCESS) {
      why = description + ": clCreateContext: " + ErrorName(err);
      return;
    }
    const char* src = kKernelsCl;
    program = Program(clCreateProgramWithSource(context.get(), 1, &src, nullptr, &err));
    if (err != CL_SUCCESS) {
      why = description + ": clCreateProgramWithSource: " + ErrorName(err);
      return;
    }
    err = clBuildProgram(program.get(), 1, &device, "-cl-std=CL1.2", nullptr, nullptr);
    if (err != CL_SUCCESS) {
      size_t n = 0;
      clGetProgramBuildInfo(program.get(), device, CL_PROGRAM_BUILD_LOG, 0, nullptr, &n);
      std::string log(n, '\0');
      clGetProgramBuildInfo(program.get(), device, CL_PROGRAM_BUILD_LOG, n, log.data(), nullptr);
      why = description + ": building the kernels: " + ErrorName(err) + ": " + log;
      return;
    }
    ok = true;
  }
};

// A device buffer that grows to the largest size asked of it.
struct DeviceBuffer {
  Mem mem;
  size_t bytes = 0;
  // For UploadKept: a host copy of what the buffer holds (empty: unknown).
  std::vector<unsigned char> held;
};

// An OpenCL call's result as a Status: kUnavailable (another backend would
// work), naming the call and the error.
Status Check(cl_int err, const std::string& what) {
  if (err == CL_SUCCESS) return Status::Ok();
  return UnavailableError("OpenCL " + what + ": " + ErrorName(err));
}

// Per thread and device: queue, kernels, batch buffers, kernel time.
struct ThreadState {
  size_t index = 0;
  Queue queue;
  Kernel lift, disp, quant, dequant, mean, affine, lift_gof, quant_frames;
  DeviceBuffer frames, frames2, frames3, params;
  // The per-call kernels' arrays, argument by argument (slot 0 the first).
  std::array<DeviceBuffer, 3> arg;
  // The neighbour lists of mean_residuals and affine_normals (offsets, then
  // entries): the same topology call after call, kept on the device while
  // unchanged (UploadKept).
  DeviceBuffer list_offsets, list_entries;
  std::vector<cl_int> host_params;
  double kernel_seconds = 0;
  std::vector<cl_event> pending;
  bool ready = false;

  ~ThreadState() {
    for (cl_event ev : pending) clReleaseEvent(ev);
  }

  // The queue and kernels, made on the first call (again after a failure).
  Status Init() {
    if (ready) return Status::Ok();
    Runtime& rt = Runtime::Get(index);
    if (!rt.ok) return UnavailableError("OpenCL unavailable: " + rt.why);
    cl_int err = CL_SUCCESS;
    queue = Queue(clCreateCommandQueue(rt.context.get(), rt.device,
                                       rt.profile ? CL_QUEUE_PROFILING_ENABLE : 0, &err));
    MCW_RETURN_IF_ERROR(Check(err, "clCreateCommandQueue"));
    struct {
      Kernel* k;
      const char* name;
    } list[] = {{&lift, "lift_level"},     {&disp, "apply_displacement"},
                {&quant, "quantize"},      {&dequant, "dequantize"},
                {&mean, "mean_residuals"}, {&affine, "affine_normals"},
                {&lift_gof, "lift_gof"},   {&quant_frames, "quantize_frames"}};
    for (auto& e : list) {
      *e.k = Kernel(clCreateKernel(rt.program.get(), e.name, &err));
      MCW_RETURN_IF_ERROR(Check(err, std::string("clCreateKernel ") + e.name));
    }
    ready = true;
    return Status::Ok();
  }

  // The events of commands to time, when profiling (else none is asked for).
  cl_event* EventFor() {
    if (!Runtime::Get(index).profile) return nullptr;
    pending.push_back(nullptr);
    return &pending.back();
  }
  // Grows b to at least `bytes` (its contents are then lost).
  Status Reserve(DeviceBuffer& b, size_t bytes) {
    bytes = std::max<size_t>(bytes, sizeof(cl_int));
    if (b.bytes >= bytes) return Status::Ok();
    b.mem = Mem();
    b.bytes = 0;
    b.held.clear();
    cl_int err = CL_SUCCESS;
    b.mem = Mem(
        clCreateBuffer(Runtime::Get(index).context.get(), CL_MEM_READ_WRITE, bytes, nullptr, &err));
    MCW_RETURN_IF_ERROR(Check(err, "clCreateBuffer"));
    b.bytes = bytes;
    return Status::Ok();
  }
};

ThreadState& State(size_t index) {
  thread_local std::array<std::unique_ptr<ThreadState>, kMaxDevices> states;
  std::unique_ptr<ThreadState>& st = states[index];
  if (!st) {
    st = std::make_unique<ThreadState>();
    st->index = index;
  }
  return *st;
}

// Queues the copy of `bytes` from a host array into slot b of the thread's
// device buffers (grown first if need be), without waiting: the caller's
// Finish waits, and the host array must stay as it is until then.
Status Upload(ThreadState& st, DeviceBuffer& b, const void* host, size_t bytes) {
  MCW_RETURN_IF_ERROR(st.Reserve(b, bytes));
  if (bytes == 0) return Status::Ok();
  return Check(clEnqueueWriteBuffer(st.queue.get(), b.mem.get(), CL_FALSE, 0, bytes, host, 0,
                                    nullptr, nullptr),
               "clEnqueueWriteBuffer");
}
// Upload, unless b holds those very bytes already (compared with the host
// copy of what was last uploaded into it this way): for arrays, such as a
// mesh's neighbour lists, that most calls pass again unchanged. A buffer
// given to UploadKept is never written any other way.
Status UploadKept(ThreadState& st, DeviceBuffer& b, const void* host, size_t bytes) {
  const unsigned char* h = static_cast<const unsigned char*>(host);
  if (bytes > 0 && b.held.size() == bytes && std::equal(h, h + bytes, b.held.begin()))
    return Status::Ok();
  b.held.clear();
  MCW_RETURN_IF_ERROR(Upload(st, b, host, bytes));
  b.held.assign(h, h + bytes);
  return Status::Ok();
}

// Queues the copy of the first `bytes` of slot b into a host array, after the
// kernels queued before it (in-order queue), without waiting.
Status Download(ThreadState& st, const DeviceBuffer& b, void* host, size_t bytes) {
  if (bytes == 0) return Status::Ok();
  return Check(clEnqueueReadBuffer(st.queue.get(), b.mem.get(), CL_FALSE, 0, bytes, host, 0,
                                   nullptr, nullptr),
               "clEnqueueReadBuffer");
}

// Sets the kernel's arguments 0, 1, ... to v..., stopping at the first failure.
template <typename... T>
Status SetArgs(const Kernel& k, const T&... v) {
  cl_uint i = 0;
  cl_int err = CL_SUCCESS;
  ((err = err == CL_SUCCESS ? clSetKernelArg(k.get(), i++, sizeof(T), &v) : err), ...);
  return Check(err, "clSetKernelArg");
}

// Enqueues a kernel over a g0 x g1 range of items in work-groups of
// local x 1 (32 by default, which PoCL runs as SIMD loops over the items),
// without waiting: calls on the in-order queue run one after the other, and
// Finish waits for them all.
Status Enqueue(ThreadState& st, const Kernel& k, size_t g, size_t local = 32, size_t g1 = 1) {
  if (g == 0 || g1 == 0) return Status::Ok();
  const size_t global[2] = {(g + local - 1) / local * local, g1};
  const size_t locals[2] = {local, 1};
  return Check(clEnqueueNDRangeKernel(st.queue.get(), k.get(), g1 > 1 ? 2 : 1, nullptr, global,
                                      locals, 0, nullptr, st.EventFor()),
               "clEnqueueNDRangeKernel");
}

// Waits for everything queued and, when profiling, adds the kernels' run time.
Status Finish(ThreadState& st) {
  const Status s = Check(clFinish(st.queue.get()), "clFinish");
  for (cl_event ev : st.pending) {
    if (!ev) continue;
    cl_ulong t0 = 0, t1 = 0;
    if (clGetEventProfilingInfo(ev, CL_PROFILING_COMMAND_START, sizeof t0, &t0, nullptr) ==
            CL_SUCCESS &&
        clGetEventProfilingInfo(ev, CL_PROFILING_COMMAND_END, sizeof t1, &t1, nullptr) ==
            CL_SUCCESS &&
        t1 > t0) {
      st.kernel_seconds += (t1 - t0) * 1e-9;
    }
    clReleaseEvent(ev);
  }
  st.pending.clear();
  return s;
}

// Runs `queue` (it queues a call's commands, returning the first failure),
// then waits for everything queued whether or not it failed, so that no
// command still uses the call's host arrays or buffers (declared outside
// `queue`, they are released after this returns). The first failure.
// After a failure the kept buffers' contents are unknown.
template <typename F>
Status QueueAndFinish(ThreadState& st, F&& queue) {
  const Status queued = queue();
  const Status finished = Finish(st);
  if (!queued.ok() || !finished.ok()) {
    st.list_offsets.held.clear();
    st.list_entries.held.clear();
  }
  return queued.ok() ? finished : queued;
}

// LIFT_ITEM_LANES in kernels.cl.
constexpr size_t kLiftItemLanes = 256;

// The row table of one level (see lift_level): per odd sample the predict
// neighbours a, b, c, e, then per updated even sample its details; appended
// to `rows`. Returns the number of updated evens.
size_t AppendRows(const LevelPlan& plan, Scheme scheme, bool fixed_first,
                  std::vector<cl_int>* rows) {
  const size_t first = plan.FirstUpdated(fixed_first);
  const bool update = scheme != Scheme::k20 && plan.h > 0 && first < plan.m;
  const size_t updates = update ? plan.m - first : 0;
  for (size_t k = 0; k < plan.h; ++k) {
    const ptrdiff_t sk = static_cast<ptrdiff_t>(k);
    for (ptrdiff_t j : {sk, sk + 1, sk - 1, sk + 2}) rows->push_back(cl_int(plan.Even(j)));
  }
  for (size_t u = 0; u < updates; ++u) {
    const ptrdiff_t j = static_cast<ptrdiff_t>(first + u);
    rows->push_back(cl_int(plan.Detail(j - 1)));
    rows->push_back(cl_int(plan.Detail(j)));
  }
  return updates;
}

Status Lift(ThreadState& st, const LiftArgs& a, bool forward) {
  if (a.n < 2) return Status::Ok();
  MCW_RETURN_IF_ERROR(st.Init());
  const LevelPlan plan(a.n, a.boundary != nullptr);
  // Row table, one spare entry so that the buffer is never empty.
  std::vector<cl_int> rows;
  const size_t updates = AppendRows(plan, a.scheme, a.fixed_first, &rows);
  rows.push_back(0);
  const size_t first = plan.FirstUpdated(a.fixed_first);
  const size_t span = (a.n - 1) * a.step * a.frame_pitch() + a.lanes;
  static const int32_t kNoBoundary = 0;
  // Neighbour index n stands for the boundary (the plan yields it only when used).
  const cl_uint lanes = cl_uint(a.lanes), pitch = cl_uint(a.frame_pitch()), step = cl_uint(a.step),
                n = cl_uint(a.n), h = cl_uint(plan.h), f = cl_uint(first), nu = cl_uint(updates);
  const cl_int scheme = cl_int(a.scheme), fwd = forward ? 1 : 0;
  DeviceBuffer &data = st.arg[0], &bnd = st.arg[1], &tbl = st.arg[2];
  return QueueAndFinish(st, [&]() -> Status {
    MCW_RETURN_IF_ERROR(Upload(st, data, a.base, span * sizeof(int32_t)));
    MCW_RETURN_IF_ERROR(Upload(st, bnd, plan.use_boundary ? a.boundary : &kNoBoundary,
                               plan.use_boundary ? a.lanes * sizeof(int32_t) : sizeof(int32_t)));
    MCW_RETURN_IF_ERROR(Upload(st, tbl, rows.data(), rows.size() * sizeof(cl_int)));
    MCW_RETURN_IF_ERROR(SetArgs(st.lift, data.mem.get(), bnd.mem.get(), tbl.mem.get(), lanes, pitch,
                                step, n, h, f, nu, scheme, fwd));
    MCW_RETURN_IF_ERROR(Enqueue(st, st.lift, (a.lanes + kLiftItemLanes - 1) / kLiftItemLanes, 1));
    return Download(st, data, a.base, span * sizeof(int32_t));
  });
}

Status ApplyDisplacement(ThreadState& st, int32_t* frame, const int32_t* lane_index,
                         const int32_t* disp, size_t lanes, int sign) {
  if (lanes == 0) return Status::Ok();
  MCW_RETURN_IF_ERROR(st.Init());
  int32_t max_index = 0;
  for (size_t i = 0; i < lanes; ++i) max_index = std::max(max_index, lane_index[i]);
  const cl_uint n = cl_uint(lanes);
  const cl_int s = sign;
  DeviceBuffer &f = st.arg[0], &li = st.arg[1], &d = st.arg[2];
  return QueueAndFinish(st, [&]() -> Status {
    MCW_RETURN_IF_ERROR(Upload(st, f, frame, lanes * 4));
    MCW_RETURN_IF_ERROR(Upload(st, li, lane_index, lanes * 4));
    MCW_RETURN_IF_ERROR(Upload(st, d, disp, size_t(max_index + 1) * 4));
    MCW_RETURN_IF_ERROR(SetArgs(st.disp, f.mem.get(), li.mem.get(), d.mem.get(), n, s));
    MCW_RETURN_IF_ERROR(Enqueue(st, st.disp, lanes));
    return Download(st, f, frame, lanes * 4);
  });
}

Status Quantize(ThreadState& st, const int32_t* c, int32_t* q, size_t n, int32_t step,
                int32_t rounding) {
  if (n == 0) return Status::Ok();
  MCW_RETURN_IF_ERROR(st.Init());
  const cl_uint nn = cl_uint(n), s = cl_uint(step), r = cl_uint(rounding);
  DeviceBuffer &in = st.arg[0], &out = st.arg[1];
  return QueueAndFinish(st, [&]() -> Status {
    MCW_RETURN_IF_ERROR(Upload(st, in, c, n * 4));
    MCW_RETURN_IF_ERROR(st.Reserve(out, n * 4));
    MCW_RETURN_IF_ERROR(SetArgs(st.quant, in.mem.get(), out.mem.get(), nn, s, r));
    MCW_RETURN_IF_ERROR(Enqueue(st, st.quant, n));
    return Download(st, out, q, n * 4);
  });
}

Status Dequantize(ThreadState& st, const int32_t* q, int32_t* c, size_t n, int32_t step) {
  if (n == 0) return Status::Ok();
  MCW_RETURN_IF_ERROR(st.Init());
  const cl_uint nn = cl_uint(n), s = cl_uint(step);
  DeviceBuffer &in = st.arg[0], &out = st.arg[1];
  return QueueAndFinish(st, [&]() -> Status {
    MCW_RETURN_IF_ERROR(Upload(st, in, q, n * 4));
    MCW_RETURN_IF_ERROR(st.Reserve(out, n * 4));
    MCW_RETURN_IF_ERROR(SetArgs(st.dequant, in.mem.get(), out.mem.get(), nn, s));
    MCW_RETURN_IF_ERROR(Enqueue(st, st.dequant, n));
    return Download(st, out, c, n * 4);
  });
}

Status MeanResiduals(ThreadState& st, const int32_t* q, int32_t* r, const uint32_t* pn_offsets,
                     const uint32_t* pn, size_t V) {
  if (V == 0) return Status::Ok();
  MCW_RETURN_IF_ERROR(st.Init());
  static const uint32_t kNone = 0;
  const size_t npn = pn_offsets[V];
  const cl_uint v = cl_uint(V);
  DeviceBuffer &bq = st.arg[0], &br = st.arg[1], &bo = st.list_offsets, &bp = st.list_entries;
  return QueueAndFinish(st, [&]() -> Status {
    MCW_RETURN_IF_ERROR(Upload(st, bq, q, V * 12));
    MCW_RETURN_IF_ERROR(st.Reserve(br, V * 12));
    MCW_RETURN_IF_ERROR(UploadKept(st, bo, pn_offsets, (V + 1) * 4));
    MCW_RETURN_IF_ERROR(UploadKept(st, bp, npn ? pn : &kNone, std::max<size_t>(1, npn) * 4));
    MCW_RETURN_IF_ERROR(
        SetArgs(st.mean, bq.mem.get(), br.mem.get(), bo.mem.get(), bp.mem.get(), v));
    MCW_RETURN_IF_ERROR(Enqueue(st, st.mean, V));
    return Download(st, br, r, V * 12);
  });
}

Status AffineNormals(ThreadState& st, const double* p0, const double* p1,
                     const uint32_t* ring_offsets, const uint32_t* ring, size_t V, double* out) {
  if (V == 0) return Status::Ok();
  MCW_RETURN_IF_ERROR(st.Init());
  static const uint32_t kNone = 0;
  const size_t nr = ring_offsets[V];
  const size_t out_bytes = V * kAffineNormalsStride * sizeof(double);
  const cl_uint v = cl_uint(V);
  DeviceBuffer &b0 = st.arg[0], &b1 = st.arg[1], &bo = st.list_offsets, &br = st.list_entries,
               &bout = st.arg[2];
  return QueueAndFinish(st, [&]() -> Status {
    MCW_RETURN_IF_ERROR(Upload(st, b0, p0, V * 24));
    MCW_RETURN_IF_ERROR(Upload(st, b1, p1, V * 24));
    MCW_RETURN_IF_ERROR(UploadKept(st, bo, ring_offsets, (V + 1) * 4));
    MCW_RETURN_IF_ERROR(UploadKept(st, br, nr ? ring : &kNone, std::max<size_t>(1, nr) * 4));
    MCW_RETURN_IF_ERROR(st.Reserve(bout, out_bytes));
    MCW_RETURN_IF_ERROR(SetArgs(st.affine, b0.mem.get(), b1.mem.get(), bo.mem.get(), br.mem.get(),
                                v, bout.mem.get()));
    MCW_RETURN_IF_ERROR(Enqueue(st, st.affine, V));
    return Download(st, bout, out, out_bytes);
  });
}

// ---- The batched GOF calls ----

// Device frames are `lanes` rounded up to 16 int32s (64 bytes) apart.
size_t DevicePitch(size_t lanes) { return (lanes + 15) / 16 * 16; }

// Queues the copy of `rows` host frames (host_pitch int32s apart, `lanes`
// each, from frame `first`) to or from a device buffer (device_pitch apart).
Status CopyFrames(ThreadState& st, bool to_device, const DeviceBuffer& b, const int32_t* host,
                  size_t host_pitch, size_t device_pitch, size_t first, size_t rows, size_t lanes) {
  if (rows == 0 || lanes == 0) return Status::Ok();
  const size_t buffer_origin[3] = {0, first, 0}, host_origin[3] = {0, first, 0};
  const size_t region[3] = {lanes * sizeof(int32_t), rows, 1};
  int32_t* h = const_cast<int32_t*>(host);
  if (to_device)
    return Check(clEnqueueWriteBufferRect(st.queue.get(), b.mem.get(), CL_FALSE, buffer_origin,
                                          host_origin, region, device_pitch * 4, 0, host_pitch * 4,
                                          0, h, 0, nullptr, nullptr),
                 "clEnqueueWriteBufferRect");
  return Check(clEnqueueReadBufferRect(st.queue.get(), b.mem.get(), CL_FALSE, buffer_origin,
                                       host_origin, region, device_pitch * 4, 0, host_pitch * 4, 0,
                                       h, 0, nullptr, nullptr),
               "clEnqueueReadBufferRect");
}

// The parameters of lift_gof (see there) for a GOF call, and where its parts are.
struct GofParams {
  cl_uint boundary_at = 0, lane_index_at = 0, disp_at = 0;
};
GofParams BuildGofParams(const GofArgs& a, std::vector<cl_int>* p) {
  p->assign(6 * size_t(a.levels), 0);
  size_t count = a.n;
  for (uint32_t l = 0; l < a.levels; ++l) {
    const LevelPlan plan(count, a.boundary != nullptr);
    cl_int* lv = nullptr;
    const size_t at = p->size();
    const size_t updates = AppendRows(plan, a.scheme, a.fixed_first, p);
    lv = p->data() + 6 * l;
    lv[0] = cl_int(at);
    lv[1] = cl_int(size_t(1) << l);
    lv[2] = cl_int(count);
    lv[3] = cl_int(plan.h);
    lv[4] = cl_int(plan.FirstUpdated(a.fixed_first));
    lv[5] = cl_int(updates);
    count = (count + 1) / 2;
  }
  GofParams g;
  g.boundary_at = cl_uint(p->size());
  if (a.boundary) p->insert(p->end(), a.boundary, a.boundary + a.lanes);
  g.lane_index_at = cl_uint(p->size());
  if (a.lane_index) p->insert(p->end(), a.lane_index, a.lane_index + a.lanes);
  g.disp_at = cl_uint(p->size());
  if (a.lane_index && a.n > 1) p->insert(p->end(), a.disp, a.disp + (a.n - 1) * a.disp_stride);
  p->push_back(0);  // never empty
  return g;
}

Status Gof(ThreadState& st, const GofArgs& a, bool forward) {
  if (a.n == 0 || a.lanes == 0) return Status::Ok();
  MCW_RETURN_IF_ERROR(st.Init());
  const size_t dp = DevicePitch(a.lanes);
  const GofParams g = BuildGofParams(a, &st.host_params);
  MCW_RETURN_IF_ERROR(st.Reserve(st.frames, a.n * dp * 4));
  MCW_RETURN_IF_ERROR(st.Reserve(st.params, st.host_params.size() * 4));
  const int32_t* src = !forward && a.src ? a.src : a.data;
  const size_t src_pitch = !forward && a.src ? a.src_pitch : a.pitch;
  const cl_uint levels = a.levels, lanes = cl_uint(a.lanes), pitch = cl_uint(dp),
                stride = cl_uint(a.disp_stride), frames = a.lane_index ? cl_uint(a.n - 1) : 0;
  const cl_int scheme = cl_int(a.scheme), fwd = forward ? 1 : 0;
  const Kernel& k = st.lift_gof;
  // Upload, one launch, download, one wait.
  return QueueAndFinish(st, [&]() -> Status {
    MCW_RETURN_IF_ERROR(CopyFrames(st, true, st.frames, src, src_pitch, dp, 0, a.n, a.lanes));
    MCW_RETURN_IF_ERROR(Check(
        clEnqueueWriteBuffer(st.queue.get(), st.params.mem.get(), CL_FALSE, 0,
                             st.host_params.size() * 4, st.host_params.data(), 0, nullptr, nullptr),
        "clEnqueueWriteBuffer"));
    MCW_RETURN_IF_ERROR(SetArgs(k, st.frames.mem.get(), st.params.mem.get(), levels, lanes, pitch,
                                scheme, fwd, g.boundary_at, g.lane_index_at, g.disp_at, stride,
                                frames));
    MCW_RETURN_IF_ERROR(Enqueue(st, k, (a.lanes + kLiftItemLanes - 1) / kLiftItemLanes, 1));
    return CopyFrames(st, false, st.frames, a.data, a.pitch, dp, 0, a.n, a.lanes);
  });
}

// Runs of consecutive frames among the entries' frames: (first, count).
std::vector<std::pair<size_t, size_t>> FrameRuns(const QuantizeFramesArgs& a) {
  std::vector<uint32_t> f(a.frames, a.frames + a.count);
  std::sort(f.begin(), f.end());
  std::vector<std::pair<size_t, size_t>> runs;
  for (uint32_t x : f) {
    if (!runs.empty() && runs.back().first + runs.back().second == x)
      ++runs.back().second;
    else
      runs.emplace_back(x, 1);
  }
  return runs;
}

Status QuantizeFrames(ThreadState& st, const QuantizeFramesArgs& a) {
  if (a.count == 0 || a.lanes == 0) return Status::Ok();
  MCW_RETURN_IF_ERROR(st.Init());
  const size_t dp = DevicePitch(a.lanes);
  const size_t frames = *std::max_element(a.frames, a.frames + a.count) + size_t(1);
  std::vector<cl_int>& p = st.host_params;
  p.resize(3 * a.count);
  for (size_t e = 0; e < a.count; ++e) {
    p[3 * e] = cl_int(a.frames[e]);
    p[3 * e + 1] = a.steps[e];
    p[3 * e + 2] = a.c ? a.roundings[e] : 0;
  }
  const std::vector<std::pair<size_t, size_t>> runs = FrameRuns(a);
  const size_t bytes = frames * dp * 4;
  MCW_RETURN_IF_ERROR(st.Reserve(st.frames, bytes));
  MCW_RETURN_IF_ERROR(st.Reserve(st.frames2, bytes));
  MCW_RETURN_IF_ERROR(st.Reserve(st.frames3, bytes));
  MCW_RETURN_IF_ERROR(st.Reserve(st.params, p.size() * 4));
  const cl_int mode = (a.c ? 1 : 0) | (a.dq ? 2 : 0);
  const cl_uint lanes = cl_uint(a.lanes), pitch = cl_uint(dp);
  const Kernel& k = st.quant_frames;
  // Upload the input frames and the entries, one launch, download, one wait.
  return QueueAndFinish(st, [&]() -> Status {
    MCW_RETURN_IF_ERROR(Check(clEnqueueWriteBuffer(st.queue.get(), st.params.mem.get(), CL_FALSE, 0,
                                                   p.size() * 4, p.data(), 0, nullptr, nullptr),
                              "clEnqueueWriteBuffer"));
    for (const auto& [first, rows] : runs)
      MCW_RETURN_IF_ERROR(CopyFrames(st, true, a.c ? st.frames : st.frames2, a.c ? a.c : a.q,
                                     a.pitch, dp, first, rows, a.lanes));
    MCW_RETURN_IF_ERROR(SetArgs(k, st.frames.mem.get(), st.frames2.mem.get(), st.frames3.mem.get(),
                                st.params.mem.get(), lanes, pitch, mode));
    MCW_RETURN_IF_ERROR(Enqueue(st, k, a.lanes, 64, a.count));
    for (const auto& [first, rows] : runs) {
      if (a.c)
        MCW_RETURN_IF_ERROR(
            CopyFrames(st, false, st.frames2, a.q, a.pitch, dp, first, rows, a.lanes));
      if (a.dq)
        MCW_RETURN_IF_ERROR(
            CopyFrames(st, false, st.frames3, a.dq, a.pitch, dp, first, rows, a.lanes));
    }
    return Status::Ok();
  });
}

// ---- The tables, one per device index ----

template <size_t D>
Status LiftForwardOn(const LiftArgs& a) {
  return Lift(State(D), a, true);
}
template <size_t D>
Status LiftInverseOn(const LiftArgs& a) {
  return Lift(State(D), a, false);
}
template <size_t D>
Status ApplyDisplacementOn(int32_t* frame, const int32_t* lane_index, const int32_t* disp,
                           size_t lanes, int sign) {
  return ApplyDisplacement(State(D), frame, lane_index, disp, lanes, sign);
}
template <size_t D>
Status QuantizeOn(const int32_t* c, int32_t* q, size_t n, int32_t step, int32_t rounding) {
  return Quantize(State(D), c, q, n, step, rounding);
}
template <size_t D>
Status DequantizeOn(const int32_t* q, int32_t* c, size_t n, int32_t step) {
  return Dequantize(State(D), q, c, n, step);
}
template <size_t D>
Status AffineNormalsOn(const double* p0, const double* p1, const uint32_t* ring_offsets,
                       const uint32_t* ring, size_t V, double* out) {
  return AffineNormals(State(D), p0, p1, ring_offsets, ring, V, out);
}
template <size_t D>
Status MeanResidualsOn(const int32_t* q, int32_t* r, const uint32_t* pn_offsets, const uint32_t* pn,
                       size_t V) {
  return MeanResiduals(State(D), q, r, pn_offsets, pn, V);
}
template <size_t D>
Status ForwardGofOn(const GofArgs& a) {
  return Gof(State(D), a, true);
}
template <size_t D>
Status InverseGofOn(const GofArgs& a) {
  return Gof(State(D), a, false);
}
template <size_t D>
Status QuantizeFramesOn(const QuantizeFramesArgs& a) {
  return QuantizeFrames(State(D), a);
}

template <size_t D>
constexpr mcw::kernels::Kernels TableOn() {
  return {Backend::kOpenCL, LiftForwardOn<D>, LiftInverseOn<D>,   ApplyDisplacementOn<D>,
          QuantizeOn<D>,    DequantizeOn<D>,  AffineNormalsOn<D>, MeanResidualsOn<D>,
          ForwardGofOn<D>,  InverseGofOn<D>,  QuantizeFramesOn<D>};
}
template <size_t... D>
constexpr std::array<mcw::kernels::Kernels, sizeof...(D)> Tables(std::index_sequence<D...>) {
  return {TableOn<D>()...};
}
constexpr std::array<mcw::kernels::Kernels, kMaxDevices> kTables =
    Tables(std::make_index_sequence<kMaxDevices>());

// The device index asked for: `device`, else MCW_OPENCL_DEVICE, else 0.
long PickDevice(int device, std::string* why) {
  if (device >= 0) return device;
  const char* e = std::getenv("MCW_OPENCL_DEVICE");
  if (!e || !*e) return 0;
  char* end = nullptr;
  const long v = std::strtol(e, &end, 10);
  if (*end != '\0' || v < 0) {
    if (why) *why = std::string("MCW_OPENCL_DEVICE=") + e + " is not a device index (0, 1, ...)";
    return -1;
  }
  return v;
}

}  // namespace

const mcw::kernels::Kernels* Kernels(std::string* why, int device) {
  const long index = PickDevice(device, why);
  if (index < 0) return nullptr;
  if (size_t(index) >= kMaxDevices) {
    const size_t count = DeviceList::Get().all.size();
    if (why)
      *why = "OpenCL device " + std::to_string(index) +
             (size_t(index) < count
                  ? ": mcw uses at most the first " + std::to_string(kMaxDevices) + " devices"
                  : " does not exist: there are " + std::to_string(count) +
                        " devices, see mcw info --backends");
    return nullptr;
  }
  Runtime& rt = Runtime::Get(size_t(index));
  if (!rt.ok) {
    if (why) *why = rt.why;
    return nullptr;
  }
  return &kTables[size_t(index)];
}

std::vector<DeviceInfo> Devices(std::string* why) {
  const DeviceList& list = DeviceList::Get();
  if (why) *why = list.why;
  std::vector<DeviceInfo> out;
  for (const auto& e : list.all) out.push_back(e.info);
  return out;
}

std::string DeviceDescription(int device) {
  std::string why;
  const long index = PickDevice(device, &why);
  if (index < 0 || size_t(index) >= kMaxDevices) return why;
  return Runtime::Get(size_t(index)).description;
}

double KernelSeconds() {
  double s = 0;
  for (size_t d = 0; d < kMaxDevices; ++d) s += State(d).kernel_seconds;
  return s;
}

}  // namespace mcw::kernels::opencl
