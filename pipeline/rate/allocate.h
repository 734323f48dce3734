// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Bit allocation across subbands (Payan & Antonini).
//
// Each subband i has a measured rate-distortion curve: for each candidate
// quantization step, the bits R_i its coefficients cost and their squared
// error D_i. With w_i the synthesis energy weight of the subband, the error
// in the reconstructed frames is close to sum_i w_i D_i, and the allocation
// solves
//     minimise sum_i R_i   subject to   sum_i w_i D_i <= D_max        (KG, max error)
//  or minimise sum_i w_i D_i   subject to   sum_i R_i <= R_max        (bpvf)
// by the Lagrangian: for a multiplier lambda each subband independently takes
// the step minimising w_i D_i + lambda R_i, and a bisection on lambda meets
// the constraint. A greedy pass then spends what the discrete curves leave
// over, so the result lands as close to the constraint as the steps allow.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace mcw {

struct RdPoint {
  int32_t step = 1;
  double bits = 0;
  double dist = 0;  // unweighted squared error, coefficient domain
};

struct SubbandRd {
  double weight = 1;
  std::vector<RdPoint> points;  // increasing step
};

struct Allocation {
  std::vector<size_t> choice;  // index into each subband's points
  double bits = 0;
  double weighted_dist = 0;
};

Allocation AllocateMinRate(const std::vector<SubbandRd>& rd, double max_weighted_dist);
Allocation AllocateMinDistortion(const std::vector<SubbandRd>& rd, double max_bits);

// The step of each subband's chosen point.
std::vector<int32_t> StepsOf(const std::vector<SubbandRd>& rd, const Allocation& a);

// The quantization steps tried: round(2^(k/4)), distinct, up to `max_step`.
std::vector<int32_t> StepLadder(int32_t min_step, int32_t max_step);

}  // namespace mcw
