// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// OpenCL C 1.2 versions of the kernels (built at run time by opencl.cc).
// Sums and products are computed as uint and reinterpreted, so every step
// wraps like the scalar reference (signed overflow is undefined in OpenCL C
// too); >> on a negative int fills with ones in OpenCL C, the arithmetic
// shift the reference uses; doubles are never contracted into fused
// multiply-adds.
#pragma OPENCL FP_CONTRACT OFF
#pragma OPENCL EXTENSION cl_khr_fp64 : enable

inline int asr(int x, uint s) { return x >> s; }

// One level of lifting in one launch: work-item i owns a block of lanes of
// every sample and runs both steps over them (predict then update forward,
// update then predict inverse). Lanes are independent, so
// this order gives the scalar reference's bits, and a work-item's rows stay
// in cache between the two steps. `rows` holds, per odd sample k, the sample
// indices of its even neighbours a, b, c, e (index n = the boundary), then,
// per updated even sample j = first + u, those of its details D_{j-1}, D_j.
__global const int* row(__global const int* data, __global const int* boundary, int index, uint n, size_t stride) {
  return index == (int)n ? boundary : data + (size_t)index * stride;
}

// The lane loops are plain scalar code that the device compiler vectorizes
// (PoCL: LLVM's loop vectorizer, AVX2/AVX-512 on this CPU); vload16 and
// vstore16 were lowered to 16-byte pieces and ran slower. restrict: the
// written row is never one of the rows read.
void predict_lanes(__global int* restrict d, __global const int* restrict a, __global const int* restrict b,
                   __global const int* restrict c, __global const int* restrict e, uint count, int scheme, int sign) {
  if (scheme == 2) {
    for (uint j = 0; j < count; ++j) {
      const uint p = as_uint(asr(as_int(9u * (as_uint(a[j]) + as_uint(b[j])) - (as_uint(c[j]) + as_uint(e[j])) + 8u), 4));
      d[j] = as_int(sign > 0 ? as_uint(d[j]) - p : as_uint(d[j]) + p);
    }
  } else {
    for (uint j = 0; j < count; ++j) {
      const uint p = as_uint(asr(as_int(as_uint(a[j]) + as_uint(b[j]) + 1u), 1));
      d[j] = as_int(sign > 0 ? as_uint(d[j]) - p : as_uint(d[j]) + p);
    }
  }
}

void update_lanes(__global int* restrict s, __global const int* restrict dl, __global const int* restrict dr, uint count,
                  int sign) {
  for (uint q = 0; q < count; ++q) {
    const uint u = as_uint(asr(as_int(as_uint(dl[q]) + as_uint(dr[q]) + 2u), 2));
    s[q] = as_int(sign > 0 ? as_uint(s[q]) + u : as_uint(s[q]) - u);
  }
}

// Lanes per work-item: enough that the row table and pointer work, done once
// per row, is small beside the vector work (a few work-items per core are
// left for balance: 30000 lanes give 118).
#define LIFT_ITEM_LANES 256

// Both steps of one level over lanes i0 .. i1 of every sample (predict then
// update forward, update then predict inverse). `rows` as in lift_level.
void lift_block(__global int* data, __global const int* boundary, __global const int* rows, size_t stride, uint n,
                uint h, uint first, uint updates, int scheme, int forward, uint i0, uint i1) {
  __global const int* ur = rows + 4 * h;
  const int sign = forward ? 1 : -1;
  for (int pass = 0; pass < 2; ++pass) {
    if ((pass == 0) == (forward != 0)) {
      for (uint k = 0; k < h; ++k) {
        __global const int* nb = rows + 4 * k;
        __global int* d = data + (size_t)(2 * k + 1) * stride;
        __global const int* a = row(data, boundary, nb[0], n, stride);
        __global const int* b = row(data, boundary, nb[1], n, stride);
        __global const int* c = row(data, boundary, nb[2], n, stride);
        __global const int* e = row(data, boundary, nb[3], n, stride);
        predict_lanes(d + i0, a + i0, b + i0, c + i0, e + i0, i1 - i0, scheme, sign);
      }
    } else {
      for (uint u = 0; u < updates; ++u) {
        __global int* s = data + (size_t)(2 * (first + u)) * stride;
        __global const int* dl = data + (size_t)ur[2 * u] * stride;
        __global const int* dr = data + (size_t)ur[2 * u + 1] * stride;
        update_lanes(s + i0, dl + i0, dr + i0, i1 - i0, sign);
      }
    }
  }
}

__kernel void lift_level(__global int* data, __global const int* boundary, __global const int* rows, uint lanes,
                         uint pitch, uint step, uint n, uint h, uint first, uint updates, int scheme, int forward) {
  const uint i0 = LIFT_ITEM_LANES * get_global_id(0);
  if (i0 >= lanes) return;
  const uint i1 = min(i0 + LIFT_ITEM_LANES, lanes);
  lift_block(data, boundary, rows, (size_t)step * pitch, n, h, first, updates, scheme, forward, i0, i1);
}

// frame t (1 <= t <= frames) of lanes i0 .. i1 += sign * its compensation.
void compensate_block(__global int* data, uint pitch, __global const int* lane_index, __global const int* disp,
                      uint disp_stride, uint frames, int sign, uint i0, uint i1) {
  for (uint t = 1; t <= frames; ++t) {
    __global int* f = data + (size_t)t * pitch;
    __global const int* d = disp + (size_t)(t - 1) * disp_stride;
    for (uint j = i0; j < i1; ++j) {
      const uint x = as_uint(f[j]), v = as_uint(d[lane_index[j]]);
      f[j] = as_int(sign > 0 ? x + v : x - v);
    }
  }
}

// A whole GOF's transform (GofArgs in kernels.h) in one launch: work-item i
// owns a block of lanes of every frame and takes it through the
// compensation and every level, so no level waits for another work-item.
// params holds, per level l (0-based, finest first), six ints: the offset
// of its row table in params, its sample step, sample count n, h, first
// updated even and update count; the row tables; then the boundary, the
// lane index and the compensation values at the offsets given.
__kernel void lift_gof(__global int* data, __global const int* params, uint levels, uint lanes, uint pitch,
                       int scheme, int forward, uint boundary_at, uint lane_index_at, uint disp_at, uint disp_stride,
                       uint disp_frames) {
  const uint i0 = LIFT_ITEM_LANES * get_global_id(0);
  if (i0 >= lanes) return;
  const uint i1 = min(i0 + LIFT_ITEM_LANES, lanes);
  __global const int* boundary = params + boundary_at;
  __global const int* lane_index = params + lane_index_at;
  __global const int* disp = params + disp_at;
  if (forward && disp_frames) compensate_block(data, pitch, lane_index, disp, disp_stride, disp_frames, -1, i0, i1);
  for (uint s = 0; s < levels; ++s) {
    __global const int* lv = params + 6 * (forward ? s : levels - 1 - s);
    lift_block(data, boundary, params + lv[0], (size_t)lv[1] * pitch, (uint)lv[2], (uint)lv[3], (uint)lv[4],
               (uint)lv[5], scheme, forward, i0, i1);
  }
  if (!forward && disp_frames) compensate_block(data, pitch, lane_index, disp, disp_stride, disp_frames, 1, i0, i1);
}

// floor(num / den) for integers |num| < 2^53 and 0 < den < 2^53 held exactly
// in doubles, with the floor in int range, by a double division (as the
// Highway backend does): the quotient rounded to a double lies within
// |num / den| 2^-53 < 1 / den of the true one, closer than any integer it is
// not, so its floor is exact. 64-bit integer division has no vector
// instruction: PoCL ran it one lane at a time, and it was most of the
// quantize kernels' time. The floor is the truncation, less one below an
// integer: PoCL's floor() of doubles was a long emulated sequence.
inline int floor_div(double num, double den) {
  const double x = num / den;
  const int t = convert_int_rtz(x);
  return (double)t > x ? t - 1 : t;
}

// The deadzone quantizer of one value (quantize in kernels.h), in doubles as
// floor_div: |v| + rounding < 2^33 is exact, the quotient at most 2^31 + 1.
inline int quantize_one(int v, uint step, uint rounding) {
  const uint mag = v < 0 ? 0u - as_uint(v) : as_uint(v);
  // The quotient is not negative: its truncation is its floor.
  const uint k = convert_uint_rtz(((double)mag + (double)rounding) / (double)step);
  return as_int(v < 0 ? 0u - k : k);
}

// Frames of a GOF quantized and/or dequantized (QuantizeFramesArgs in
// kernels.h): work-item (i, e) is lane i of entry e, entries holding
// (frame, step, rounding); mode bit 0: q = quantize(c), else q is read;
// bit 1: dq = q * step.
__kernel void quantize_frames(__global const int* c, __global int* q, __global int* dq, __global const int* entries,
                              uint lanes, uint pitch, int mode) {
  const uint i = get_global_id(0);
  if (i >= lanes) return;
  __global const int* en = entries + 3 * get_global_id(1);
  const size_t at = (size_t)en[0] * pitch + i;
  const uint step = (uint)en[1];
  int k;
  if (mode & 1) {
    k = quantize_one(c[at], step, (uint)en[2]);
    q[at] = k;
  } else {
    k = q[at];
  }
  if (mode & 2) dq[at] = as_int(as_uint(k) * step);
}

__kernel void apply_displacement(__global int* frame, __global const int* lane_index, __global const int* disp,
                                 uint lanes, int sign) {
  const uint i = get_global_id(0);
  if (i >= lanes) return;
  const uint x = as_uint(frame[i]), d = as_uint(disp[lane_index[i]]);
  frame[i] = as_int(sign > 0 ? x + d : x - d);
}

__kernel void quantize(__global const int* c, __global int* q, uint n, uint step, uint rounding) {
  const uint i = get_global_id(0);
  if (i >= n) return;
  q[i] = quantize_one(c[i], step, rounding);
}

__kernel void dequantize(__global const int* q, __global int* c, uint n, uint step) {
  const uint i = get_global_id(0);
  if (i >= n) return;
  c[i] = as_int(as_uint(q[i]) * step);
}

__kernel void mean_residuals(__global const int* q, __global int* r, __global const uint* off, __global const uint* pn,
                             uint V) {
  const uint v = get_global_id(0);
  if (v >= V) return;
  const uint b = off[v], e = off[v + 1];
  // One pass over the neighbours for the three sums, in doubles: exact, as
  // |2 sum + count| < 2^53 (fewer than 2^21 int32 terms).
  double s[3] = {0.0, 0.0, 0.0};
  for (uint k = b; k < e; ++k) {
    __global const int* u = q + 3 * (size_t)pn[k];
    s[0] += (double)u[0];
    s[1] += (double)u[1];
    s[2] += (double)u[2];
  }
  const double count = (double)(e - b);
  for (int c = 0; c < 3; ++c) {
    const int pred = e > b ? floor_div(2.0 * s[c] + count, 2.0 * count) : 0;
    r[3 * (size_t)v + c] = as_int(as_uint(q[3 * (size_t)v + c]) - as_uint(pred));
  }
}

__kernel void affine_normals(__global const double* p0, __global const double* p1, __global const uint* off,
                             __global const uint* ring, uint V, __global double* out) {
  const uint v = get_global_id(0);
  if (v >= V) return;
  double acc[22];
  for (int k = 0; k < 22; ++k) acc[k] = 0.0;
  for (long t = -1; t < (long)(off[v + 1] - off[v]); ++t) {
    const size_t j = t < 0 ? v : ring[off[v] + t];
    const double h[4] = {p0[3 * j], p0[3 * j + 1], p0[3 * j + 2], 1.0};
    int k = 0;
    for (int rr = 0; rr < 4; ++rr)
      for (int cc = rr; cc < 4; ++cc) {
        const double prod = h[rr] * h[cc];
        acc[k] = acc[k] + prod;
        ++k;
      }
    for (int rr = 0; rr < 3; ++rr)
      for (int cc = 0; cc < 4; ++cc) {
        const double prod = p1[3 * j + rr] * h[cc];
        acc[k] = acc[k] + prod;
        ++k;
      }
  }
  for (int k = 0; k < 22; ++k) out[22 * (size_t)v + k] = acc[k];
}
