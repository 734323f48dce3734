// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// One group of frames (GOF): what the encoder makes of it and what the
// decoder rebuilds from it. Shared by enc_gof.cc, dec_gof.cc and gof.cc.
//
// Data flow of a GOF (frames f .. f+n-1, plus frame f+n when it exists):
//   key frame (frame 0): quantized with a step fixed by the target, coded on
//   its own with spatial prediction -> decoded key frame
//   grid ints -> cluster (frames 0, 1) -> displacements d_t(C), x_t -= d_t(C)
//   -> forward lifting between the decoded key frame and the next GOF's
//      decoded key frame (compensated with d_n)
//   -> bit allocation (a step per subband) -> quantize -> entropy code
// and back: decode -> dequantize -> inverse lifting -> x_t += d_t(C).
#pragma once

#include <cstdint>
#include <vector>

#include "kernels/kernels.h"
#include "pipeline/model/grid.h"
#include "pipeline/mcw.h"
#include "pipeline/pool.h"
#include "pipeline/model/topology.h"
#include "pipeline/model/transform.h"

namespace mcw {

// Settings fixed for a whole file (they live in its header).
struct CodecConfig {
  uint32_t vertices = 0;
  uint32_t frames = 0;
  uint32_t gof_size = 16;
  kernels::Scheme scheme = kernels::Scheme::k42;
  uint32_t levels = 0;
  Compensation compensation = Compensation::kAuto;
  uint16_t format_version = 1;  // HEAD's major version: 2 allows affine GOFs
  Predictor predictor = Predictor::kSpatial;
  bool rdoq = false;  // encoder only (EncodeOptions::rdoq); never in the bitstream
  TargetKind target = TargetKind::kKg;
  double target_value = 0;
  Grid grid;
  size_t lanes() const { return size_t(vertices) * 3; }
  // Distance in int32s between the frames of a GOF buffer (grid ints,
  // coefficients, quantized values): lanes padded to a cache line.
  size_t pitch() const { return kernels::FramePitch(lanes()); }
  uint32_t gof_count() const { return (frames + gof_size - 1) / gof_size; }
  uint32_t gof_first(uint32_t g) const { return g * gof_size; }
  uint32_t gof_frames(uint32_t g) const {
    const uint32_t first = gof_first(g);
    return std::min(gof_size, frames - first);
  }
};

struct CodecContext {
  const CodecConfig& config;
  const Topology& topo;
  const kernels::Kernels& kernels;
  BufferPool* buffers = nullptr;  // GOF buffers reused between GOFs (null: allocated each time)
};

// Everything a GOF chunk holds, decoded, with the coefficients dequantized.
struct GofData {
  uint32_t n = 0;
  bool boundary = false;
  GofLayout layout;
  uint32_t clusters = 1;
  int32_t disp_step = 1;
  int32_t key_step = 1;
  std::vector<uint32_t> label;  // per vertex
  std::vector<int32_t> disp;  // (n - 1 + boundary) x clusters x 3, grid units; frame t at index t -
                              // 1 (empty: affine)
  // Blended affine compensation (format version 2): the blend radius, the
  // linear parts' shift, the parameters ((n - 1 + boundary) x clusters x 12)
  // and what they give, per-lane displacements ((n - 1 + boundary) x lanes).
  bool affine = false;
  uint32_t blend_radius = 0, affine_shift = 0;
  std::vector<int32_t> affine_params;
  Buffer lane_disp;            // affine GOFs: nd frames x lanes (AffineLaneDisplacements)
  std::vector<int32_t> steps;  // per subband of layout.subbands
  Buffer coeff;  // n frames pitch() apart, dequantized wavelet coefficients; sample 0 = decoded key
                 // frame
};

// The per-lane displacements of an affine GOF (g->lane_disp, section 6.8 of
// docs/format.md) from its labels, clusters, parameters, steps and decoded
// key frame `key` (3V grid ints). Integer arithmetic: every platform agrees.
Status AffineLaneDisplacements(const CodecContext& ctx, const int32_t* key, GofData* g);

// Frames 0 .. n-1 of the GOF in grid ints, as the decoder rebuilds them,
// into `out` (n frames pitch() apart). `next_key` is the next GOF's decoded
// key frame (grid ints), null for the last GOF. Fails only where the
// kernels do (kUnavailable).
Status ReconstructGof(const CodecContext& ctx, const GofData& gof, const int32_t* next_key,
                      int32_t* out);

// Reconstruction by lane ranges. Everything after entropy decoding (the
// inverse lifting, the compensation) treats each lane on its own, so a GOF
// can be rebuilt a range of lanes at a time, each range through all its
// frames and levels while it sits in cache, and the ranges in parallel.
// Whole GOFs are several MB: rebuilt frame by frame, every lifting step
// streamed the GOF through memory again. ReconstructGof works this way.
struct LaneRange {
  size_t begin = 0, end = 0;
  size_t size() const { return end - begin; }
};
// Ranges of whole vertices and whole cache lines (multiples of 48 lanes)
// covering the lanes, the same for every backend: each range is one batched
// call of the kernels (on OpenCL one upload, launch, download and wait).
std::vector<LaneRange> LaneRanges(const CodecConfig& cfg);
// What reconstruction needs besides the coefficients: the lane -> cluster
// index and the next key frame compensated onto the GOF (empty for none).
struct ReconstructionPlan {
  std::vector<int32_t> lane_index;
  std::vector<int32_t> boundary;
  bool displaced = false;  // some displacement is not zero (else adding them is skipped)
};
StatusOr<ReconstructionPlan> PlanReconstruction(const CodecContext& ctx, const GofData& gof,
                                                const int32_t* next_key);
// Lanes r of frames 0 .. n-1, from gof.coeff, into `out`: lane r.begin of
// frame t at out[t * out_pitch] (a whole GOF buffer: its lane r.begin and
// pitch(); a buffer for the range alone: FramePitch(r.size())).
Status ReconstructLanes(const CodecContext& ctx, const GofData& gof, const ReconstructionPlan& plan,
                        LaneRange r, int32_t* out, size_t out_pitch);
// x[i] += d[i] and x[i] -= d[i] for i < lanes, wrapping modulo 2^32.
void AddLanes(int32_t* x, const int32_t* d, size_t lanes);
void SubtractLanes(int32_t* x, const int32_t* d, size_t lanes);
// Moves n frames `pitch` apart together to `lanes` apart, in place (for the
// code that works on packed frames: the correction layer).
void PackFrames(int32_t* data, uint32_t n, size_t lanes, size_t pitch);
// The step of a GOF's key frame for a per-coordinate error target (grid
// units): the high-rate optimum step sqrt(12) * rms / sqrt(w) for the key
// frame's synthesis weight w (see KeyFrameWeight), corrected for low rates.
int32_t KeyFrameStep(const CodecConfig& cfg, double rms_grid);

// A key frame, coded and decoded.
struct EncodedKey {
  int32_t step = 1;
  std::vector<uint8_t> bytes;
  std::vector<int32_t> decoded;  // lanes grid ints
};
// Fails only where the kernels do (kUnavailable).
StatusOr<EncodedKey> EncodeKeyFrame(const CodecContext& ctx, const float* frame, int32_t step);
// Squared error (input units^2) of a decoded key frame against the frame.
double KeyFrameError(const CodecConfig& cfg, const EncodedKey& key, const float* frame);

// Per-GOF target handed to the encoder.
struct GofBudget {
  // kDistortion: total squared error; kBits: total bits; kExact: lossless
  // (grid and, for --lossless, float bits); kMaxError: every vertex within
  // `value` of its original, the main layer aiming at rms_hint.
  enum Kind { kDistortion, kBits, kExact, kMaxError } kind = kDistortion;
  double value = 0;     // squared error (input units^2), bits, or max distance (input units)
  double rms_hint = 0;  // expected per-coordinate error (input units), sizes estimates
};

struct EncodedGof {
  GofData data;  // what the decoder will see (data.coeff: released to the context's pool, empty)
  std::vector<uint8_t> key, labels, displacements, coefficients;
  std::vector<uint8_t> corrections;  // max-error corrections or float residuals (may be empty)
  double error = 0;                  // squared error (input units^2) of the decoded frames, exact
  double max_error2 = 0;             // largest squared vertex distance
  double refine_seconds = 0;
  // The chunk payload.
  std::vector<uint8_t> Serialize() const;
};

// `frames`: n x V x 3 floats (plus frame n when next_key is given);
// `key`: this GOF's encoded key frame; `next_key`: the next GOF's (or null).
StatusOr<EncodedGof> EncodeGof(const CodecContext& ctx, const float* frames, uint32_t n,
                               EncodedKey key, const EncodedKey* next_key, const GofBudget& budget,
                               const EncodeOptions& options);

// Parses and decodes a GOF chunk payload. `corrections` receives the optional
// correction bytes (empty when there are none).
struct ParsedGof {
  GofData data;
  std::vector<uint8_t> corrections;  // owned copy (the payload is not kept)
  size_t corrections_size = 0;
  uint64_t key_bytes = 0, label_bytes = 0, disp_bytes = 0, coef_bytes = 0;
};
// `decoded_key`: the GOF's key frame if the caller already decoded it (from
// this chunk), else null. With [first, end) narrower than the GOF, only the
// coefficients those frames need are decoded (SamplesNeeded; the others are
// zero), unless the GOF has a correction layer (one stream over all its
// frames): then the whole GOF. Rebuild only frames [first, end) from it.
Status DecodeGof(const CodecContext& ctx, uint32_t expected_n, bool expected_boundary,
                 const uint8_t* payload, size_t size, const int32_t* decoded_key, ParsedGof* out,
                 uint32_t first = 0, uint32_t end = UINT32_MAX);
// Only the key frame of a GOF chunk (grid ints, lanes of them).
Status DecodeGofKeyFrame(const CodecContext& ctx, const uint8_t* payload, size_t size,
                         int32_t* out);
// Grid ints to floats, `lanes` of them (a multiple of 3, x y z per vertex):
// out[i] = grid.ToFloat(q[i], i % 3), the same floats, in a loop the
// compiler vectorizes.
void GridToFloats(const Grid& grid, const int32_t* q, float* out, size_t lanes);
// Only the part sizes (for mcw info), without decoding the coefficients.
Status ParseGofSizes(const uint8_t* payload, size_t size, ParsedGof* out, uint32_t* clusters,
                     uint32_t* levels);

}  // namespace mcw
