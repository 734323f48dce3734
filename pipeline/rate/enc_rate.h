// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The encoder's rate calibration for a --bpvf target (pipeline/rate/enc_rate.cc):
// the error level whose rate matches, found by coding sample GOFs. Internal
// to the encoder.
#pragma once

#include <cstdint>
#include <vector>

#include "pipeline/gof.h"
#include "pipeline/mcw.h"

namespace mcw {

// Up to four GOFs spread evenly over the file (each the middle of its
// quarter), with the frames each codes: its own and the next GOF's key
// frame, unless it is the last. The trial encodes that choose a plan
// (CalibrateBpvf, PlanFileWithinBound) code these.
struct SampleGof {
  uint32_t g;
  std::vector<float> frames;
};
StatusOr<std::vector<SampleGof>> ReadSampleGofs(FrameReader& input, const CodecConfig& cfg);

// bpvf target: the error level whose rate matches. Sample GOFs (a few
// spread over the sequence, at most about a quarter of its frames unless it
// has only one GOF) are coded at trial error levels; the search is a secant
// on the measured log-rate against log-error curve, bracketed once the
// target lies between two levels, and ends when a level lands within
// kCalibrationTolerance of the target or after kCalibrationTrials codings
// (each one costs about a --kg encode of the sample, so their count bounds
// the time a --bpvf encode adds: issue #19 asks for at most twice a --kg
// encode). The key frames get the step of the level found, the details then
// share each GOF's bit budget, which a closed loop on the coded size meets.
// What the calibration found: the error level, and whether the target lies
// outside the rates this grid reaches (bits per vertex-frame of the coded
// GOFs, framing included, at the finest and coarsest levels tried).
struct BpvfCalibration {
  double rms = 0;
  bool above_reach = false, below_reach = false;
  double highest_bits_vf = 0, lowest_bits_vf = 0;
};

// Where the search starts: the error level a rough model of the dev
// sequences gives for `bpvf` (about 5 bpvf at KG 0.1 %; above that, 3 bits
// more per halving of the error; below it, the rate going with the square
// root of the error), relative to the sequence's spread around each frame's
// centroid, so that a sequence travelling far starts where its shape is.
double BpvfStartRms(const SequenceStats& stats, double bpvf);

// The calibration itself: sample GOFs of `input` coded under `ctx` at trial
// error levels, from `start_rms`, between an eighth of the grid's step and
// `extent` (the bounding box's largest side); `fixed_bytes`, the bytes
// before the first GOF, count against the target.
StatusOr<BpvfCalibration> CalibrateBpvf(FrameReader& input, const CodecContext& ctx,
                                        const EncodeOptions& options, size_t fixed_bytes,
                                        double extent, double start_rms);

}  // namespace mcw
