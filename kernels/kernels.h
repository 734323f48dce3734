// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// mcw kernels: the hot loops of the codec, one table of functions per backend.
//
// This is the one public header of the kernels library. Every kernel works on
// int32 (or, for the clustering's normal equations, double) arrays laid out
// the way the pipeline holds a group of frames (GOF): sample-major, one sample
// being a whole frame of `lanes` = 3 * V values (x y z per vertex).
//
// Integer arithmetic is two's-complement wrapping (computed as uint32, with
// arithmetic right shifts), so every backend gives bit-identical results and
// every lifting step is exactly invertible whatever the input values.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include "base/status.h"

namespace mcw::kernels {

// Lifting schemes in the (N, N~) notation of Calderbank-Daubechies-Sweldens-Yeo.
enum class Scheme : uint8_t {
  k20 = 0,  // d = x_odd - P2;                  no update
  k22 = 1,  // d = x_odd - P2;                  s = x_even + U
  k42 = 2,  // d = x_odd - P4;                  s = x_even + U
};
// Integer lifting (floor of the rounded prediction), with a, b the even
// neighbours left/right of an odd sample and c, e the next ones out:
//   P2 = (a + b + 1) >> 1
//   P4 = (9 (a + b) - (c + e) + 8) >> 4
//   U  = (d_left + d_right + 2) >> 2
const char* SchemeName(Scheme s);

enum class Backend : uint8_t { kScalar = 0, kHighway = 1, kOpenCL = 2 };
const char* BackendName(Backend b);

// One level of the scan-based lifting transform over n samples of a GOF.
// Sample j (0 <= j < n) starts at base + j * step * pitch (pitch: the int32s
// from one frame of the GOF to the next, lanes or more; see FramePitch), and
// its first `lanes` values are lifted (padding is never read). `boundary`, when
// not null and n is even, is sample n: the next GOF's key frame, which serves
// as the right neighbour of the last odd sample and is never modified.
// With `fixed_first`, sample 0 (this GOF's key frame, coded on its own) is
// not updated either: both ends of the GOF are then values the decoder
// already has. Missing neighbours are whole-sample symmetric extensions
// (x_-k = x_k, and mirrored about the last available even sample on the
// right). Forward leaves details at odd samples and the low band at even
// samples, in place; inverse undoes it exactly.
struct LiftArgs {
  Scheme scheme;
  int32_t* base;
  size_t lanes;
  size_t n;
  size_t step;
  const int32_t* boundary;  // may be null
  bool fixed_first;
  size_t pitch = 0;  // 0: frames are packed (pitch = lanes)
  size_t frame_pitch() const { return pitch ? pitch : lanes; }
};

// A GOF, or a range of its lanes, through its whole temporal transform in
// one call: the compensation of frames 1 .. n-1 and every lifting level.
// Frame t (0 <= t < n) starts at data + t * pitch and its first `lanes`
// values are worked on. Level l (1 .. levels) lifts the samples at multiples
// of 2^(l-1), ceil(n / 2^(l-1)) of them (each level must have 2 or more;
// see pipeline EffectiveLevels), with `boundary` (null: mirror) and
// `fixed_first` as in LiftArgs. With lane_index not null, frame t (t >= 1)
// is compensated by disp + (t - 1) * disp_stride as in apply_displacement:
//   forward_gof: frame t -= disp_t, then levels 1 .. levels forward;
//   inverse_gof: levels levels .. 1 inverse, then frame t += disp_t.
// inverse_gof with `src` not null first copies frames 0 .. n-1 from src
// (src_pitch apart, the same lanes) into data; src is not modified.
// Each backend gives the bits of the scalar reference's calls one by one;
// OpenCL runs the whole call as one batch (one upload, one launch, one
// download, one wait).
struct GofArgs {
  Scheme scheme;
  uint32_t levels;
  size_t n;
  size_t lanes;
  int32_t* data;
  size_t pitch;
  const int32_t* boundary = nullptr;
  bool fixed_first = true;
  const int32_t* lane_index = nullptr;  // lanes values, null: no compensation
  const int32_t* disp = nullptr;        // (n - 1) * disp_stride values
  size_t disp_stride = 0;
  const int32_t* src = nullptr;  // inverse_gof only
  size_t src_pitch = 0;
};

// Quantizing (and dequantizing) a list of a GOF's frames in one call. Entry
// e is frame frames[e] (frames at c/q/dq + frame * pitch, `lanes` values
// each) at steps[e], roundings[e] (as in quantize):
//   c not null:  q = quantize(c), then dq = dequantize(q) if dq is not null;
//   c null:      dq = dequantize(q) (roundings may be null).
// Frames not listed are neither read nor written; a frame is listed once.
struct QuantizeFramesArgs {
  size_t lanes;
  size_t pitch;
  const int32_t* c;
  int32_t* q;
  int32_t* dq;
  size_t count;
  const uint32_t* frames;
  const int32_t* steps;
  const int32_t* roundings;
};

// Every call returns its Status: Ok, or (OpenCL only: an API call did not
// succeed, the device is gone or out of memory) kUnavailable, naming the
// call; a call that failed may have left its outputs unwritten, and its
// caller should stop using them. The scalar and Highway calls always return
// Ok.
struct Kernels {
  Backend backend;
  Status (*lift_forward)(const LiftArgs& a);
  Status (*lift_inverse)(const LiftArgs& a);
  // frame[i] += sign * disp[lane_index[i]] for i < lanes (sign = +1 or -1),
  // lane_index[3v + c] = 3 * label[v] + c (see LaneIndex).
  Status (*apply_displacement)(int32_t* frame, const int32_t* lane_index, const int32_t* disp,
                               size_t lanes, int sign);
  // Deadzone uniform quantizer: q = sign(c) * floor((|c| + rounding) / step),
  // 1 <= step, 0 <= rounding < step.
  Status (*quantize)(const int32_t* c, int32_t* q, size_t n, int32_t step, int32_t rounding);
  // c = q * step.
  Status (*dequantize)(const int32_t* q, int32_t* c, size_t n, int32_t step);
  // Per-vertex affine normal equations over the closed 1-ring:
  //   A_v = sum_j h_j h_j^T (h_j = [p0_j; 1], 10 unique values, row-major upper)
  //   B_v = sum_j p1_j h_j^T (3 x 4, row-major)
  // for j in {v} and ring[ring_offsets[v] .. ring_offsets[v+1]); out has 22 doubles per vertex.
  Status (*affine_normals)(const double* p0, const double* p1, const uint32_t* ring_offsets,
                           const uint32_t* ring, size_t V, double* out);
  // Spatial prediction residuals (encoder side, data-parallel): for every
  // vertex v and coordinate c, r = q - pred with pred the rounded mean of q
  // over v's predictor neighbours pn[pn_offsets[v] .. pn_offsets[v+1]) (or 0
  // when it has none): pred = floor((2 * sum + count) / (2 * count)).
  Status (*mean_residuals)(const int32_t* q, int32_t* r, const uint32_t* pn_offsets,
                           const uint32_t* pn, size_t V);
  // The batched GOF calls (see GofArgs and QuantizeFramesArgs).
  Status (*forward_gof)(const GofArgs& a);
  Status (*inverse_gof)(const GofArgs& a);
  Status (*quantize_frames)(const QuantizeFramesArgs& a);
};

// The batched calls as the calls of a per-call table, one by one (stopping
// at the first that fails): how the scalar and Highway backends implement
// them, and the reference the OpenCL batches are tested against.
Status ForwardGofWith(const Kernels& k, const GofArgs& a);
Status InverseGofWith(const Kernels& k, const GofArgs& a);
Status QuantizeFramesWith(const Kernels& k, const QuantizeFramesArgs& a);

// Buffers the lifting runs over should start on a cache line (kAlignment
// bytes): a SIMD load or store that straddles two lines costs about twice one
// that does not, and glibc hands large blocks out 16 bytes past a page start.
// GOF buffers put their frames FramePitch(lanes) apart, so that every frame
// of the GOF starts on a cache line whatever V is.
// Sizing an AlignedVector leaves new elements uninitialized (default-, not
// value-initialized): a GOF buffer is always written whole before it is
// read, and zeroing 8 MB per GOF first was a tenth of the encoder's time.
constexpr size_t kAlignment = 128;
// A block of kHugeBlockBytes or more starts on a 2 MiB boundary and is marked
// for transparent huge pages (AdviseHugePages): a fresh process (the CLI)
// faults each new GOF buffer in one fault per 2 MiB instead of one per 4 KiB,
// and those faults were about a third of a one-frame `mcw decode`.
constexpr size_t kHugePageBytes = size_t(2) << 20;
constexpr size_t kHugeBlockBytes = 2 * kHugePageBytes;
// Asks the kernel to back the whole 2 MiB pages inside [p, p + bytes) with
// huge pages (madvise MADV_HUGEPAGE; a no-op where the kernel has none). The
// contents are unchanged; only how untouched pages are faulted in.
void AdviseHugePages(void* p, size_t bytes);
template <typename T>
struct AlignedAllocator {
  using value_type = T;
  AlignedAllocator() = default;
  template <typename U>
  AlignedAllocator(const AlignedAllocator<U>&) {}
  // Aligned by hand inside a plain allocation, the original pointer stored
  // just before the aligned one: glibc's aligned operator new (memalign)
  // fragmented the heap, and the encoder's peak RSS grew with the sequence.
  T* allocate(size_t count) {
    static_assert(__STDCPP_DEFAULT_NEW_ALIGNMENT__ >= sizeof(void*) &&
                  kAlignment % sizeof(void*) == 0);
    const size_t bytes = count * sizeof(T);
    const size_t align = bytes >= kHugeBlockBytes ? kHugePageBytes : kAlignment;
    char* raw = static_cast<char*>(::operator new(bytes + align));
    char* aligned = raw + (align - reinterpret_cast<uintptr_t>(raw) % align);  // 1 .. align on
    reinterpret_cast<void**>(aligned)[-1] =
        raw;  // room: raw is at least pointer-aligned, so the gap is too
    if (align == kHugePageBytes) AdviseHugePages(aligned, bytes);
    return reinterpret_cast<T*>(aligned);
  }
  void deallocate(T* p, size_t) { ::operator delete(reinterpret_cast<void**>(p)[-1]); }
  template <typename U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <typename U, typename... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  template <typename U>
  bool operator==(const AlignedAllocator<U>&) const {
    return true;
  }
};
template <typename T>
using AlignedVector = std::vector<T, AlignedAllocator<T>>;

// Distance in int32s between consecutive frames of a GOF buffer: `lanes`
// rounded up to whole cache lines (64 bytes). Real sequences have 12 V bytes
// per frame, rarely a multiple of 64: packed, nearly every frame starts
// mid-line, each SIMD load of the lifting's 3 or 5 rows per written row
// straddles two lines, and Highway's (4,2) ran a third slower than on aligned
// frames (kernels_bench). The padding (at most 15 values) is never read.
constexpr size_t kCacheLine = 64;
constexpr size_t FramePitch(size_t lanes) {
  constexpr size_t per_line = kCacheLine / sizeof(int32_t);
  return (lanes + per_line - 1) / per_line * per_line;
}

// lane_index for apply_displacement from per-vertex cluster labels.
std::vector<int32_t> LaneIndex(const uint32_t* label, size_t V);

// The kernels of a backend, or null when it is not available here (OpenCL:
// no platform or device; `why` then says what is missing). `device` picks
// the OpenCL device by its index in ListBackends (every platform's devices
// in order); -1: the MCW_OPENCL_DEVICE environment variable, else 0. The
// other backends ignore it.
const Kernels* GetKernels(Backend b, std::string* why = nullptr, int device = -1);
const Kernels& ScalarKernels();
const Kernels& HighwayKernels();

// What `mcw info --backends` shows: one line per backend, for OpenCL one
// per device of every platform (or one saying why there is none).
struct BackendInfo {
  Backend backend;
  bool available;
  std::string detail;  // Highway: the SIMD target chosen; OpenCL: platform and device
  int device = -1;     // OpenCL: the index --device takes (-1: no device)
};
std::vector<BackendInfo> ListBackends();

// Values that the scalar code and other backends share.
constexpr int kAffineNormalsStride = 22;

}  // namespace mcw::kernels
