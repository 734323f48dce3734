// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
#include "pipeline/rate/closed_loop.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <utility>

namespace mcw {
namespace {

// The allowance after a measured try: larger after one under the target
// (by target / error, between 1.1x and 4x), smaller after one over (by at
// least 10 %, so the discrete curves cannot stall the search), narrowing
// the bracket [lo, hi] of allowances known to land under and over it. A
// proposal outside the bracket is replaced by its geometric mean, so two
// allocations on either side of the budget are narrowed down instead of
// alternating.
double NextAllowance(double allowed, double e, double target, double* lo, double* hi) {
  double next;
  if (e <= target) {
    *lo = std::max(*lo, allowed);
    next = allowed * std::min(4.0, std::max(1.1, target / std::max(e, 1e-30)));
  } else {
    *hi = std::min(*hi, allowed);
    next = allowed * std::min(0.9, 0.99 * target / e);
  }
  if (!(next > *lo && next < *hi)) next = *lo > 0 ? std::sqrt(*lo * *hi) : 0.5 * *hi;
  return next;
}

// The value measured or coded for `steps` before, or -1.
double Recalled(const std::vector<std::pair<std::vector<int32_t>, double>>& known,
                const std::vector<int32_t>& steps) {
  double v = -1;
  for (const auto& [st, value] : known)
    if (st == steps) v = value;
  return v;
}

}  // namespace

void PrintDistortionTry(const DistortionTry& t) {
  std::fprintf(stderr, "  iter %d allowed %.4g budget %.4g key %.4g e %.4g steps", t.iter,
               t.allowed, t.target, t.key_error, t.error);
  for (int32_t st : *t.steps) std::fprintf(stderr, " %d", st);
  std::fprintf(stderr, "\n");
}

ErrorFit DistortionClosedLoop(const std::vector<SubbandRd>& rd, double target, double key_error,
                              double step2, StepsTrial& trial, DistortionTrace trace) {
  // Weighted coefficient error allowed (grid units^2) once the key frame's is spent.
  double allowed = std::max(0.0, target - key_error) / step2;
  ErrorFit best;
  double lo = 0, hi = INFINITY;
  std::vector<std::pair<std::vector<int32_t>, double>> measured;  // not measured again
  for (int iter = 0, coded = 0; iter < 40 && coded < 12; ++iter) {
    const std::vector<int32_t> steps = StepsOf(rd, AllocateMinRate(rd, allowed));
    double e = Recalled(measured, steps);
    if (e < 0) {
      e = trial.MeasuredError(steps);  // the error needs no entropy coding
      ++coded;
      measured.push_back({steps, e});
      if (trace) trace({iter, allowed * step2, target, key_error, e, &steps});
    }
    if (e <= target && e > best.error) best = {steps, e};
    if (e <= target && e >= 0.98 * target) break;
    const double next = NextAllowance(allowed, e, target, &lo, &hi);
    if (hi < INFINITY && lo > 0 && hi / lo < 1.001)
      break;  // the allocation jumps here: nothing in between
    allowed = next;
  }
  return best;
}

void FillPass(const std::vector<SubbandRd>& rd, double target, StepsTrial& trial, ErrorFit* fit) {
  std::vector<size_t> at(rd.size(), 0);
  for (size_t s = 0; s < rd.size(); ++s)
    while (at[s] + 1 < rd[s].points.size() && rd[s].points[at[s]].step != fit->steps[s]) ++at[s];
  // The modelled bits saved per weighted error added (the floor before the
  // weight); each coarsening measured, kept while under the target.
  auto ratio = [&](size_t s, const RdPoint& from, const RdPoint& to) -> std::optional<double> {
    const double saved = from.bits - to.bits,
                 added = rd[s].weight * std::max(to.dist - from.dist, 1e-30);
    if (!(saved > 0)) return std::nullopt;
    return saved / added;
  };
  auto accept = [&](size_t s) {
    std::vector<int32_t> steps = fit->steps;
    steps[s] = rd[s].points[at[s]].step;
    const double e = trial.MeasuredError(steps);
    if (e > target) return GreedyVerdict::kRefused;
    *fit = {steps, e};
    return e >= 0.98 * target ? GreedyVerdict::kTakenStop : GreedyVerdict::kTaken;
  };
  GreedySteps(rd, &at, StepDirection::kCoarser, 0, kFillTries, ratio, accept);
}

std::vector<int32_t> StepsForError(const std::vector<SubbandRd>& rd, double target,
                                   double key_error, double step2, StepsTrial& trial,
                                   DistortionTrace trace) {
  ErrorFit fit = DistortionClosedLoop(rd, target, key_error, step2, trial, trace);
  // The allocation moves in jumps (a whole subband a ladder step at a
  // time, often several at once), so the loop can end well under the
  // budget with nothing in between: the fill pass spends what is left.
  if (!fit.steps.empty() && fit.error < 0.98 * target) FillPass(rd, target, trial, &fit);
  if (fit.steps.empty()) {
    // Not reachable by allocation (the key frame alone is over): finest steps.
    for (const SubbandRd& s : rd) fit.steps.push_back(s.points[0].step);
  }
  return fit.steps;
}

std::vector<int32_t> StepsForBits(const std::vector<SubbandRd>& rd, double target,
                                  StepsTrial& trial) {
  // The sizes of the allocations coded so far: a search that comes back to
  // one (two allocations either side of the budget, alternating) takes
  // its size from here instead of coding it again. It still counts as a
  // try, so the search and its result are what they were without this.
  double allowed = target, best_gap = INFINITY, last_actual = 0;
  std::vector<int32_t> best_steps, last_steps;
  std::vector<std::pair<std::vector<int32_t>, double>> sizes;
  for (int iter = 0, coded = 0; iter < 24 && coded < 8 && target > 0; ++iter) {
    std::vector<int32_t> steps = StepsOf(rd, AllocateMinDistortion(rd, std::max(0.0, allowed)));
    const double direction = last_steps.empty() ? 1.0 : (last_actual < target ? 1.1 : 0.9);
    if (steps == last_steps) {
      allowed *= direction;
      continue;
    }
    last_steps = steps;
    double actual = Recalled(sizes, steps);
    if (actual < 0) {
      actual = trial.CodedBits(steps);
      sizes.push_back({steps, actual});
    }
    ++coded;
    last_actual = actual;
    if (std::abs(actual - target) < best_gap) {
      best_gap = std::abs(actual - target);
      best_steps = steps;
    }
    if (best_gap <= 0.01 * target) break;
    allowed *= target / std::max(actual, 1.0);
  }
  if (best_steps.empty()) {
    // No room for coefficients at all (side information over the budget): coarsest steps.
    for (const SubbandRd& s : rd) best_steps.push_back(s.points.back().step);
  }
  return best_steps;
}

}  // namespace mcw
