// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The closed loops of a GOF's rate control (pipeline/rate/closed_loop.cc):
// the allocation (allocate.h) works on modelled rates and errors; these
// re-allocate until what the GOF measures or codes meets its budget. They
// see the GOF only through StepsTrial. Internal to the encoder.
#pragma once

#include <cstdint>
#include <vector>

#include "pipeline/rate/allocate.h"

namespace mcw {

// What the closed loops ask of a GOF: its measured error or its coded size
// at a set of steps (one per subband). The GOF's quantizer
// (pipeline/gof_quantizer.h) answers them.
class StepsTrial {
 public:
  virtual ~StepsTrial() = default;
  // The squared error (input units^2) of the GOF decoded at `steps`.
  virtual double MeasuredError(const std::vector<int32_t>& steps) = 0;
  // The bits of the GOF's coefficients coded at `steps`.
  virtual double CodedBits(const std::vector<int32_t>& steps) = 0;
};

// One measured try of the distortion loop, for a debug hook.
struct DistortionTry {
  int iter = 0;
  double allowed = 0;    // the allocation's allowance (input units^2)
  double target = 0;     // the budget (input units^2)
  double key_error = 0;  // of it, the key frame's
  double error = 0;      // measured
  const std::vector<int32_t>* steps = nullptr;
};
// Called on each try measured; off (null) by default.
using DistortionTrace = void (*)(const DistortionTry&);
// A DistortionTrace: one line per try on stderr.
void PrintDistortionTry(const DistortionTry& t);

// The best steps found so far for an error budget: the largest measured
// error under it (steps empty and error -1 while none is).
struct ErrorFit {
  std::vector<int32_t> steps;
  double error = -1;
};

// The distortion closed loop. The weighted model error is close to, not
// equal to, the measured one; it re-allocates (AllocateMinRate) until the
// measured error sits just under `target` (at least 0.98 of it), keeping
// the best allocation that meets it. `key_error`: the key frame's share of
// the target, spent before the allocation; step2: the grid step squared
// (rd's distortions are in grid units^2). At most 12 measurements.
ErrorFit DistortionClosedLoop(const std::vector<SubbandRd>& rd, double target, double key_error,
                              double step2, StepsTrial& trial, DistortionTrace trace = nullptr);

// The fill pass after the closed loop, where it ended under 0.98 of the
// target: single subbands coarsened a ladder step each, the one saving the
// most modelled bits per modelled error first, each kept if the measured
// error stays under the target (at most kFillTries measurements).
constexpr int kFillTries = 6;
void FillPass(const std::vector<SubbandRd>& rd, double target, StepsTrial& trial, ErrorFit* fit);

// The steps for an error budget: the closed loop, then the fill pass; the
// finest steps where nothing meets the target (the key frame alone is over).
std::vector<int32_t> StepsForError(const std::vector<SubbandRd>& rd, double target,
                                   double key_error, double step2, StepsTrial& trial,
                                   DistortionTrace trace = nullptr);

// The bits closed loop: re-allocates (AllocateMinDistortion) on the coded
// size until it lands within 1 % of `target` bits, keeping the allocation
// that lands nearest (at most 8 codings); the coarsest steps where there is
// no room for coefficients (target <= 0). The last coding may be of other
// steps than those returned.
std::vector<int32_t> StepsForBits(const std::vector<SubbandRd>& rd, double target,
                                  StepsTrial& trial);

}  // namespace mcw
