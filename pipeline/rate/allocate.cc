// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
#include "pipeline/rate/allocate.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace mcw {
namespace {

Allocation AtLambda(const std::vector<SubbandRd>& rd, double lambda) {
  Allocation a;
  a.choice.resize(rd.size());
  for (size_t i = 0; i < rd.size(); ++i) {
    double best = INFINITY;
    size_t best_k = 0;
    for (size_t k = 0; k < rd[i].points.size(); ++k) {
      const double j = rd[i].weight * rd[i].points[k].dist + lambda * rd[i].points[k].bits;
      if (j < best) {
        best = j;
        best_k = k;
      }
    }
    a.choice[i] = best_k;
    a.bits += rd[i].points[best_k].bits;
    a.weighted_dist += rd[i].weight * rd[i].points[best_k].dist;
  }
  return a;
}

void Recount(const std::vector<SubbandRd>& rd, Allocation* a) {
  a->bits = 0;
  a->weighted_dist = 0;
  for (size_t i = 0; i < rd.size(); ++i) {
    a->bits += rd[i].points[a->choice[i]].bits;
    a->weighted_dist += rd[i].weight * rd[i].points[a->choice[i]].dist;
  }
}

// Bisection on log(lambda): `feasible(a)` must be monotone (true for small
// lambda for a distortion bound, for large lambda for a rate bound).
template <class Feasible>
Allocation Search(const std::vector<SubbandRd>& rd, Feasible feasible, bool want_large_lambda) {
  double lo = -60, hi = 60;  // log2(lambda)
  Allocation best = AtLambda(rd, std::exp2(want_large_lambda ? hi : lo));
  if (!feasible(best)) return best;  // nothing meets the bound: the extreme is the closest
  for (int it = 0; it < 80; ++it) {
    const double mid = 0.5 * (lo + hi);
    Allocation a = AtLambda(rd, std::exp2(mid));
    const bool ok = feasible(a);
    if (want_large_lambda) {
      // Feasible at large lambda (few bits): find the smallest feasible lambda.
      if (ok) {
        hi = mid;
        best = a;
      } else {
        lo = mid;
      }
    } else {
      // Feasible at small lambda (little distortion): find the largest feasible lambda.
      if (ok) {
        lo = mid;
        best = a;
      } else {
        hi = mid;
      }
    }
  }
  return best;
}

// A move of one subband from one point to the next: what it buys and what
// it spends of the bound.
struct MoveTerms {
  double gain = 0, cost = 0;
};

// The Lagrangian search for `bound` on the total `spent` (a member of
// Allocation), then the greedy pass in direction `dir`: every move that
// gains and keeps the total within the bound is taken, the best gain per
// cost first (the cost floored at 1e-30), the totals recounted after each.
// Where the bound cannot be met, the search's closest allocation.
template <class Terms>
Allocation SearchThenGreedy(const std::vector<SubbandRd>& rd, double bound,
                            double Allocation::*spent, StepDirection dir, Terms terms) {
  auto feasible = [&](const Allocation& a) { return a.*spent <= bound; };
  Allocation a = Search(rd, feasible, dir == StepDirection::kFiner);
  if (!feasible(a)) return a;
  auto ratio = [&](size_t i, const RdPoint& from, const RdPoint& to) -> std::optional<double> {
    const MoveTerms m = terms(rd[i].weight, from, to);
    if (m.gain <= 0 || a.*spent + m.cost > bound) return std::nullopt;
    return m.gain / std::max(m.cost, 1e-30);
  };
  GreedySteps(rd, &a.choice, dir, -1, SIZE_MAX, ratio, [&](size_t) {
    Recount(rd, &a);
    return GreedyVerdict::kTaken;
  });
  return a;
}

}  // namespace

Allocation AllocateMinRate(const std::vector<SubbandRd>& rd, double max_weighted_dist) {
  // Greedy: coarsen the subband with the best bits saved per distortion added
  // while the bound still holds.
  return SearchThenGreedy(rd, max_weighted_dist, &Allocation::weighted_dist,
                          StepDirection::kCoarser,
                          [](double weight, const RdPoint& from, const RdPoint& to) {
                            return MoveTerms{from.bits - to.bits, weight * (to.dist - from.dist)};
                          });
}

Allocation AllocateMinDistortion(const std::vector<SubbandRd>& rd, double max_bits) {
  // Greedy: refine the subband with the best distortion removed per bit added
  // while the budget still holds.
  return SearchThenGreedy(rd, max_bits, &Allocation::bits, StepDirection::kFiner,
                          [](double weight, const RdPoint& from, const RdPoint& to) {
                            return MoveTerms{weight * (from.dist - to.dist), to.bits - from.bits};
                          });
}

std::vector<int32_t> StepsOf(const std::vector<SubbandRd>& rd, const Allocation& a) {
  std::vector<int32_t> steps(rd.size());
  for (size_t s = 0; s < rd.size(); ++s) steps[s] = rd[s].points[a.choice[s]].step;
  return steps;
}

std::vector<int32_t> StepLadder(int32_t min_step, int32_t max_step) {
  std::vector<int32_t> steps;
  for (int k = 0;; ++k) {
    const double s = std::round(std::exp2(k / 4.0));
    if (s > max_step || s > double(1 << 30)) break;
    const int32_t step = static_cast<int32_t>(s);
    if (step < min_step) continue;
    if (steps.empty() || steps.back() != step) steps.push_back(step);
  }
  if (steps.empty()) steps.push_back(std::max(1, min_step));
  return steps;
}

}  // namespace mcw
