// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The scan-based temporal wavelet transform of one GOF (paper section 3).
//
// A GOF of n frames is lifted level by level; at level l the samples are the
// frames at multiples of 2^(l-1), the odd ones become the detail subband H_l
// and the even ones go on to the next level. Both ends of the GOF are frames
// the decoder has before it starts: frame 0, the GOF's key frame, is coded on
// its own (the "key" subband) and is never updated, and the next GOF's key
// frame (compensated onto this GOF's) is the right neighbour of the last
// detail at every level where the sample count is even (the paper's figure
// 4); the last GOF of a sequence mirrors instead. The encoder lifts with the
// *decoded* key frames, so what it measures is exactly what the decoder
// rebuilds, and decoding any frame needs only this GOF and the next GOF's key
// frame.
#pragma once

#include <cstdint>
#include <vector>

#include "kernels/kernels.h"

namespace mcw {

struct Subband {
  uint32_t level = 0;               // 1..L for details, L for the low band
  bool key = false;                 // frame 0 alone
  bool low = false;                 // the low band (other than frame 0)
  std::vector<uint32_t> positions;  // frame indices within the GOF, increasing
  double weight = 1;                // synthesis energy per coefficient (mean over its samples)
};

struct GofLayout {
  uint32_t n = 0;
  bool boundary = false;
  uint32_t levels = 0;
  kernels::Scheme scheme = kernels::Scheme::k42;
  Subband key;                    // position 0
  std::vector<Subband> subbands;  // coded after the key frame: low band (if any), H_L .. H_1
};

// Levels actually used: at most `requested` (0 = all), while a level has >= 2 samples.
uint32_t EffectiveLevels(uint32_t n, uint32_t requested);
GofLayout MakeLayout(uint32_t n, bool boundary, uint32_t requested_levels, kernels::Scheme scheme);

// In place over data (n samples of `lanes` int32, `pitch` int32s apart);
// sample 0 must already hold the decoded key frame. `boundary` may be null
// (mirror). One batched call of the kernels (forward_gof / inverse_gof), its Status.
Status ForwardTransform(const kernels::Kernels& k, const GofLayout& layout, int32_t* data,
                        size_t lanes, size_t pitch, const int32_t* boundary);
Status InverseTransform(const kernels::Kernels& k, const GofLayout& layout, int32_t* data,
                        size_t lanes, size_t pitch, const int32_t* boundary);
// The kernels' batched-call arguments for the layout's transform (no
// compensation; the caller adds lane_index/disp or src to them).
kernels::GofArgs TransformArgs(const GofLayout& layout, int32_t* data, size_t lanes, size_t pitch,
                               const int32_t* boundary);

// The samples frames [first, end) of the GOF (first < end <= layout.n) are
// rebuilt from by the inverse transform: per subband of layout.subbands, a
// count c such that samples 0 .. c-1 of the subband (positions[0 .. c-1])
// are all the frames read of it, with the key frame and the boundary.
// Whatever the subband's later samples hold, InverseTransform then gives the
// frames [first, end) exactly (their values elsewhere are not to be used).
// A subband's samples are range coded in order, each with contexts from the
// one before: a prefix is what can be decoded alone. Derived from the
// lifting's index logic (kernels/lifting_plan.h), level by level down from
// the frames asked.
std::vector<uint32_t> SamplesNeeded(const GofLayout& layout, uint32_t first, uint32_t end);

// Energy that a unit error in a key frame spreads over the frames it helps
// rebuild (its own GOF, as the left end, and the previous GOF, as the right
// end), for a GOF of n frames: the weight that sizes the key frame's step.
double KeyFrameWeight(uint32_t n, uint32_t requested_levels, kernels::Scheme scheme);

}  // namespace mcw
