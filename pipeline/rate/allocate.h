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
#include <optional>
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

// The one greedy loop of the allocation: AllocateMinRate's coarsening and
// AllocateMinDistortion's refining after their Lagrangian search, and the
// closed loop's fill pass (closed_loop.h). Each round, every subband s not
// refused so far whose point at[s] has a neighbour in direction `dir` is a
// candidate: ratio(s, from, to) gives its worth (nullopt: not a candidate);
// the highest ratio above `floor` wins, ties to the lowest index. The
// winner's at[s] moves to the neighbour and accept(s) says whether the move
// stays (kTaken; kTakenStop ends the loop) or not (kRefused: at[s] moves
// back and s is not offered again). It ends when no candidate is left or
// after `max_offers` offers, refused ones included.
enum class StepDirection { kCoarser, kFiner };
enum class GreedyVerdict { kRefused, kTaken, kTakenStop };
template <class Ratio, class Accept>
void GreedySteps(const std::vector<SubbandRd>& rd, std::vector<size_t>* at, StepDirection dir,
                 double floor, size_t max_offers, Ratio ratio, Accept accept) {
  const bool coarser = dir == StepDirection::kCoarser;
  std::vector<bool> refused(rd.size(), false);
  for (size_t offer = 0; offer < max_offers; ++offer) {
    double best_ratio = floor;
    size_t best = rd.size();
    for (size_t s = 0; s < rd.size(); ++s) {
      const size_t k = (*at)[s];
      if (refused[s] || (coarser ? k + 1 >= rd[s].points.size() : k == 0)) continue;
      const std::optional<double> r =
          ratio(s, rd[s].points[k], rd[s].points[coarser ? k + 1 : k - 1]);
      if (r && *r > best_ratio) {
        best_ratio = *r;
        best = s;
      }
    }
    if (best == rd.size()) return;
    const size_t from = (*at)[best];
    (*at)[best] = coarser ? from + 1 : from - 1;
    const GreedyVerdict v = accept(best);
    if (v == GreedyVerdict::kRefused) {
      (*at)[best] = from;
      refused[best] = true;
    }
    if (v == GreedyVerdict::kTakenStop) return;
  }
}

// The step of each subband's chosen point.
std::vector<int32_t> StepsOf(const std::vector<SubbandRd>& rd, const Allocation& a);

// The quantization steps tried: round(2^(k/4)), distinct, up to `max_step`.
std::vector<int32_t> StepLadder(int32_t min_step, int32_t max_step);

}  // namespace mcw
