// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The integer coding grid. Positions are quantized once, x -> round((x - o) / s),
// and everything after (compensation, lifting, coefficient quantization) is
// integer arithmetic, identical on every backend. The grid is chosen from
// what is asked: fine enough that its own rounding is a negligible part of a
// KG or max-error budget, never finer than float32 can tell apart, and for
// lossless coding the float grid itself (see lossless.h).
#pragma once

#include <cmath>
#include <cstdint>

#include "io/io.h"
#include "pipeline/mcw.h"

namespace mcw {

// What one streaming pass over the input tells the encoder.
struct SequenceStats {
  uint32_t vertices = 0, frames = 0;
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  double max_abs = 0;         // largest |coordinate|
  double kg_denominator = 0;  // ||A - E(A)||_F^2: squared distances to each frame's centroid
  double diagonal() const {
    return std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                     (hi[2] - lo[2]) * (hi[2] - lo[2]));
  }
};
Status ScanSequence(FrameReader& reader, SequenceStats* stats);

// std::nearbyint in the default rounding mode (to nearest, ties to even),
// for |x| < 2^51, without the libm call baseline x86-64 makes for it:
// adding 1.5 * 2^52 leaves no bits below the units, so the sum is x rounded
// as the FPU rounds, and subtracting it back is exact. Larger |x| come out
// larger than any grid value and are clamped by the caller.
inline double RoundHalfEven(double x) {
  constexpr double kShift = 6755399441055744.0;  // 1.5 * 2^52
  return (x + kShift) - kShift;
}

struct Grid {
  double origin[3] = {0, 0, 0};
  double step = 1;
  // Largest |q| the grid is allowed to produce; keeps lifting far from overflow.
  static constexpr int32_t kMaxMagnitude = 1 << 24;

  int32_t ToInt(float x, int axis) const { return ToIntFrom(x, origin[axis]); }
  // ToInt of whole vertices: x[i] on axis i % 3, `lanes` of them.
  void ToInts(const float* x, int32_t* out, size_t lanes) const;
  // x on the axis whose origin is o, rounded and clamped.
  int32_t ToIntFrom(float x, double o) const {
    double q = RoundHalfEven((double(x) - o) / step);
    q = q > kMaxMagnitude ? double(kMaxMagnitude) : q;
    q = q < -kMaxMagnitude ? -double(kMaxMagnitude) : q;
    return static_cast<int32_t>(q);
  }
  float ToFloat(int64_t q, int axis) const {
    return static_cast<float>(origin[axis] + double(q) * step);
  }
};

// A --bpvf grid spans the bounding box in 2^kBpvfGridBits steps, or finer
// (up to 2^kFinestGridBits, float32's own resolution) where the rate asked
// for is not reached on it.
constexpr int kBpvfGridBits = 18;
constexpr int kFinestGridBits = 24;

// A set of fewer frames than this is short (issue #19): it is one GOF, whose
// key frame's step the encoder searches (enc_planned_gof.cc).
constexpr uint32_t kShortSetFrames = 16;
// A set of fewer frames than this (1 to 3) is tiny: its error is mostly its
// key frame's, so its --kg grid is 4x finer (grid.cc) and the key step search
// brackets its smallest result (enc_planned_gof.cc). Larger short sets keep
// the grid and search they had (the golden 12-frame encode pins them).
constexpr uint32_t kTinySetFrames = 4;

// The grid for a target. `per_coordinate_rms` is the error budget it must stay
// far below (0 when the target gives none, e.g. bpvf). `bpvf_grid_bits`: the
// bpvf grid's 2^bits steps across the box.
Grid ChooseGrid(const SequenceStats& stats, TargetKind target, double value,
                double* per_coordinate_rms, int bpvf_grid_bits = kBpvfGridBits);

}  // namespace mcw
