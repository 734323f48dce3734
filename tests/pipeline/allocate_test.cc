// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The bit allocation (pipeline/rate/allocate.h) and the closed loops
// (pipeline/rate/closed_loop.h) on hand-made rate-distortion curves: the
// bound or budget is met, nothing one step away does better, the greedy
// loop picks in the order its ratios say, the step ladder.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <vector>

#include "pipeline/rate/allocate.h"
#include "pipeline/rate/closed_loop.h"

namespace mcw {
namespace {

// A subband of `count` samples of Laplacian-like coefficients of scale
// `sigma`, at the steps of the ladder up to 256: high-rate rates and
// distortions, D = step^2 / 12 capped by the variance, R = count * log2 of
// sigma / step (at least 0), so the curves are convex and decreasing.
SubbandRd Curve(double weight, double sigma, double count) {
  SubbandRd rd;
  rd.weight = weight;
  for (int32_t step : StepLadder(1, 256)) {
    RdPoint p;
    p.step = step;
    p.dist = count * std::min(double(step) * step / 12.0, sigma * sigma);
    p.bits = count * std::max(0.0, std::log2(4.0 * sigma / step));
    rd.points.push_back(p);
  }
  return rd;
}

std::vector<SubbandRd> Curves() {
  return {Curve(1.0, 40, 100), Curve(2.5, 12, 400), Curve(0.4, 90, 50), Curve(1.7, 5, 1600)};
}

double WeightedDist(const std::vector<SubbandRd>& rd, const std::vector<size_t>& choice) {
  double d = 0;
  for (size_t i = 0; i < rd.size(); ++i) d += rd[i].weight * rd[i].points[choice[i]].dist;
  return d;
}

double Bits(const std::vector<SubbandRd>& rd, const std::vector<size_t>& choice) {
  double b = 0;
  for (size_t i = 0; i < rd.size(); ++i) b += rd[i].points[choice[i]].bits;
  return b;
}

TEST(StepLadder, QuarterOctavesRoundedAndDistinct) {
  EXPECT_EQ(StepLadder(1, 16), (std::vector<int32_t>{1, 2, 3, 4, 5, 6, 7, 8, 10, 11, 13, 16}));
  EXPECT_EQ(StepLadder(5, 16), (std::vector<int32_t>{5, 6, 7, 8, 10, 11, 13, 16}));
  EXPECT_EQ(StepLadder(1, 15), (std::vector<int32_t>{1, 2, 3, 4, 5, 6, 7, 8, 10, 11, 13}));
}

TEST(StepLadder, AnEmptyRangeGivesTheSmallestStep) {
  EXPECT_EQ(StepLadder(20, 10), (std::vector<int32_t>{20}));
  EXPECT_EQ(StepLadder(0, 0), (std::vector<int32_t>{1}));
}

TEST(StepLadder, StaysBelowTwoToThe30) {
  const std::vector<int32_t> l = StepLadder(1, INT32_MAX);
  EXPECT_EQ(l.back(), int32_t(1) << 30);
  for (size_t i = 1; i < l.size(); ++i) EXPECT_LT(l[i - 1], l[i]);
}

TEST(AllocateMinRate, MeetsTheBoundWithNoCheaperFeasibleNeighbour) {
  const std::vector<SubbandRd> rd = Curves();
  const double finest = WeightedDist(rd, std::vector<size_t>(rd.size(), 0));
  for (double bound : {2.0 * finest, 10.0 * finest, 100.0 * finest, 3000.0 * finest}) {
    const Allocation a = AllocateMinRate(rd, bound);
    ASSERT_EQ(a.choice.size(), rd.size());
    EXPECT_LE(a.weighted_dist, bound);
    EXPECT_DOUBLE_EQ(a.weighted_dist, WeightedDist(rd, a.choice));
    EXPECT_DOUBLE_EQ(a.bits, Bits(rd, a.choice));
    // Every single-subband coarsening that saves bits breaks the bound.
    for (size_t i = 0; i < rd.size(); ++i) {
      if (a.choice[i] + 1 >= rd[i].points.size()) continue;
      std::vector<size_t> c = a.choice;
      ++c[i];
      if (Bits(rd, c) < a.bits) {
        EXPECT_GT(WeightedDist(rd, c), bound) << "subband " << i;
      }
    }
  }
}

TEST(AllocateMinRate, AnUnreachableBoundGivesTheFinestSteps) {
  const std::vector<SubbandRd> rd = Curves();
  const double finest = WeightedDist(rd, std::vector<size_t>(rd.size(), 0));
  const Allocation a = AllocateMinRate(rd, 0.5 * finest);
  EXPECT_EQ(a.choice, std::vector<size_t>(rd.size(), 0));
  EXPECT_GT(a.weighted_dist, 0.5 * finest);
}

TEST(AllocateMinDistortion, StaysUnderTheBitsWithNoBetterFeasibleNeighbour) {
  const std::vector<SubbandRd> rd = Curves();
  const double finest_bits = Bits(rd, std::vector<size_t>(rd.size(), 0));
  for (double budget : {0.05 * finest_bits, 0.3 * finest_bits, 0.7 * finest_bits}) {
    const Allocation a = AllocateMinDistortion(rd, budget);
    EXPECT_LE(a.bits, budget);
    EXPECT_DOUBLE_EQ(a.bits, Bits(rd, a.choice));
    // Every single-subband refinement that removes error breaks the budget.
    for (size_t i = 0; i < rd.size(); ++i) {
      if (a.choice[i] == 0) continue;
      std::vector<size_t> c = a.choice;
      --c[i];
      if (WeightedDist(rd, c) < a.weighted_dist) {
        EXPECT_GT(Bits(rd, c), budget) << "subband " << i;
      }
    }
  }
}

TEST(AllocateMinDistortion, MoreBitsNeverMoreError) {
  const std::vector<SubbandRd> rd = Curves();
  const double finest_bits = Bits(rd, std::vector<size_t>(rd.size(), 0));
  double last = INFINITY;
  for (double f = 0.05; f <= 1.0; f += 0.05) {
    const Allocation a = AllocateMinDistortion(rd, f * finest_bits);
    EXPECT_LE(a.weighted_dist, last) << f;
    last = a.weighted_dist;
  }
}

// Three subbands of two points each, coarsening ratios (bits saved per
// weighted error added) 2, 5 and 5: subband 1 first (the tie with 2 goes
// to the lower index), then 2, then 0.
std::vector<SubbandRd> TwoPointCurves() {
  auto two = [](double weight, double saved, double added) {
    SubbandRd s;
    s.weight = weight;
    s.points = {{1, 100, 10}, {2, 100 - saved, 10 + added / weight}};
    return s;
  };
  return {two(1.0, 20, 10), two(2.0, 50, 10), two(0.5, 25, 5)};
}

TEST(GreedySteps, PicksTheBestRatioFirstAndTiesToTheLowerIndex) {
  const std::vector<SubbandRd> rd = TwoPointCurves();
  std::vector<size_t> at(rd.size(), 0), order;
  auto ratio = [&](size_t s, const RdPoint& from, const RdPoint& to) -> std::optional<double> {
    return (from.bits - to.bits) / (rd[s].weight * (to.dist - from.dist));
  };
  GreedySteps(rd, &at, StepDirection::kCoarser, -1, SIZE_MAX, ratio, [&](size_t s) {
    order.push_back(s);
    return GreedyVerdict::kTaken;
  });
  EXPECT_EQ(order, (std::vector<size_t>{1, 2, 0}));
  EXPECT_EQ(at, (std::vector<size_t>{1, 1, 1}));
}

TEST(GreedySteps, ARefusedSubbandIsNotOfferedAgainAndOffersAreCounted) {
  const std::vector<SubbandRd> rd = TwoPointCurves();
  std::vector<size_t> at(rd.size(), 0), order;
  auto ratio = [&](size_t s, const RdPoint& from, const RdPoint& to) -> std::optional<double> {
    return (from.bits - to.bits) / (rd[s].weight * (to.dist - from.dist));
  };
  GreedySteps(rd, &at, StepDirection::kCoarser, 0, 2, ratio, [&](size_t s) {
    order.push_back(s);
    return s == 1 ? GreedyVerdict::kRefused : GreedyVerdict::kTaken;
  });
  // Offer 1 to subband 1 (refused, moved back), offer 2 to subband 2; no third.
  EXPECT_EQ(order, (std::vector<size_t>{1, 2}));
  EXPECT_EQ(at, (std::vector<size_t>{0, 0, 1}));
}

TEST(GreedySteps, RefinesTowardsTheFinestAndStopsWhenAsked) {
  const std::vector<SubbandRd> rd = TwoPointCurves();
  std::vector<size_t> at(rd.size(), 1), order;
  auto ratio = [&](size_t s, const RdPoint& from, const RdPoint& to) -> std::optional<double> {
    if (s == 0) return std::nullopt;  // not a candidate
    return rd[s].weight * (from.dist - to.dist) / (to.bits - from.bits);
  };
  GreedySteps(rd, &at, StepDirection::kFiner, -1, SIZE_MAX, ratio, [&](size_t s) {
    order.push_back(s);
    return GreedyVerdict::kTakenStop;
  });
  // Refining ratios: 1/2 (skipped), 1/5, 1/5: subband 1, then the stop.
  EXPECT_EQ(order, (std::vector<size_t>{1}));
  EXPECT_EQ(at, (std::vector<size_t>{1, 0, 1}));
}

TEST(GreedySteps, OnlyRatiosAboveTheFloorCount) {
  const std::vector<SubbandRd> rd = TwoPointCurves();
  std::vector<size_t> at(rd.size(), 0);
  size_t offers = 0;
  GreedySteps(
      rd, &at, StepDirection::kCoarser, 0, SIZE_MAX,
      [](size_t, const RdPoint&, const RdPoint&) -> std::optional<double> { return 0.0; },
      [&](size_t) {
        ++offers;
        return GreedyVerdict::kTaken;
      });
  EXPECT_EQ(offers, 0u);
}

// A GOF whose measured error is the allocation's model scaled by `bias`
// (weighted distortion of the steps, grid units = input units), and whose
// coded size is the model's bits.
class ModelTrial : public StepsTrial {
 public:
  ModelTrial(const std::vector<SubbandRd>& rd, double bias) : rd_(rd), bias_(bias) {}
  double MeasuredError(const std::vector<int32_t>& steps) override {
    ++measured;
    return bias_ * WeightedDist(rd_, Choice(steps));
  }
  double CodedBits(const std::vector<int32_t>& steps) override {
    ++coded;
    return Bits(rd_, Choice(steps));
  }
  int measured = 0, coded = 0;

 private:
  std::vector<size_t> Choice(const std::vector<int32_t>& steps) const {
    std::vector<size_t> c(rd_.size(), 0);
    for (size_t i = 0; i < rd_.size(); ++i)
      while (rd_[i].points[c[i]].step != steps[i]) ++c[i];
    return c;
  }
  const std::vector<SubbandRd>& rd_;
  double bias_;
};

TEST(ClosedLoop, AnErrorBudgetIsMetThoughTheModelIsOff) {
  const std::vector<SubbandRd> rd = Curves();
  const double finest = WeightedDist(rd, std::vector<size_t>(rd.size(), 0));
  for (double bias : {0.7, 1.0, 1.3}) {
    ModelTrial trial(rd, bias);
    const double target = 50 * finest;
    const std::vector<int32_t> steps = StepsForError(rd, target, 0, 1, trial);
    ASSERT_EQ(steps.size(), rd.size());
    EXPECT_LE(trial.MeasuredError(steps), target) << bias;
    EXPECT_LE(trial.measured, 1 + 12 + kFillTries) << bias;
  }
}

TEST(ClosedLoop, AnUnreachableErrorBudgetGivesTheFinestSteps) {
  const std::vector<SubbandRd> rd = Curves();
  ModelTrial trial(rd, 1.0);
  // The key frame alone is over: nothing to allocate.
  const std::vector<int32_t> steps = StepsForError(rd, 1.0, 2.0, 1, trial);
  for (size_t i = 0; i < rd.size(); ++i) EXPECT_EQ(steps[i], rd[i].points[0].step);
}

TEST(ClosedLoop, TheFillPassOnlyKeepsWhatStaysUnderTheTarget) {
  const std::vector<SubbandRd> rd = Curves();
  ModelTrial trial(rd, 1.0);
  ErrorFit fit;
  for (const SubbandRd& s : rd) fit.steps.push_back(s.points[0].step);
  fit.error = trial.MeasuredError(fit.steps);
  const double target = 1.5 * fit.error;
  FillPass(rd, target, trial, &fit);
  EXPECT_LE(fit.error, target);
  EXPECT_DOUBLE_EQ(fit.error, trial.MeasuredError(fit.steps));
  EXPECT_NE(fit.steps, (std::vector<int32_t>{1, 1, 1, 1}));  // something was coarsened
}

TEST(ClosedLoop, ABitBudgetLandsNearItsTarget) {
  const std::vector<SubbandRd> rd = Curves();
  const double finest_bits = Bits(rd, std::vector<size_t>(rd.size(), 0));
  ModelTrial trial(rd, 1.0);
  const double target = 0.4 * finest_bits;
  const std::vector<int32_t> steps = StepsForBits(rd, target, trial);
  EXPECT_LE(std::fabs(trial.CodedBits(steps) - target), 0.1 * target);
  EXPECT_LE(trial.coded, 8 + 1);
}

TEST(ClosedLoop, NoRoomForCoefficientsGivesTheCoarsestSteps) {
  const std::vector<SubbandRd> rd = Curves();
  ModelTrial trial(rd, 1.0);
  const std::vector<int32_t> steps = StepsForBits(rd, -5, trial);
  for (size_t i = 0; i < rd.size(); ++i) EXPECT_EQ(steps[i], rd[i].points.back().step);
  EXPECT_EQ(trial.coded, 0);
}

}  // namespace
}  // namespace mcw
