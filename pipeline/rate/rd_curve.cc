// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
#include "pipeline/rate/rd_curve.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <utility>

#include "pipeline/entropy/coefficients.h"
#include "pipeline/gof_quantizer.h"
#include "pipeline/rate/rdoq.h"

namespace mcw {
namespace {

// What MeasureRd measures a subband on: up to three of its samples, copied
// together (quantizing them touches 3 frames, not the GOF), and a spread
// sample of its coefficients' magnitudes.
struct SubbandSample {
  size_t picks = 0;
  std::vector<int32_t> local;       // the picked samples, pitch apart
  std::vector<uint32_t> local_pos;  // 0 .. picks - 1
  double rate_scale = 1;            // samples of the subband per pick
  std::vector<double> mags;         // every stride-th magnitude
  double dist_scale = 1;            // coefficients of the subband per magnitude sampled
  uint32_t max_abs = 0;             // the largest magnitude of the subband
};

SubbandSample SampleSubband(const Subband& sb, const int32_t* C, size_t lanes, size_t pitch) {
  SubbandSample s;
  const size_t m = sb.positions.size();
  s.picks = std::min<size_t>(3, m);
  s.local.resize(s.picks * pitch);
  s.local_pos.resize(s.picks);
  for (size_t i = 0; i < s.picks; ++i) {
    const uint32_t p = sb.positions[s.picks == 1 ? 0 : (i * (m - 1)) / (s.picks - 1)];
    std::copy(C + size_t(p) * pitch, C + size_t(p) * pitch + lanes, s.local.begin() + i * pitch);
    s.local_pos[i] = uint32_t(i);
  }
  s.rate_scale = double(m) / double(s.picks);
  const size_t total = m * lanes;
  const size_t stride = std::max<size_t>(1, total / 65536);
  // The largest magnitude over every coefficient (a loop that vectorizes),
  // then every stride-th coefficient of the subband in order (j = sample
  // index x lanes + lane) sampled.
  int32_t hi = 0, lo = 0;
  for (uint32_t p : sb.positions) {
    const int32_t* row = C + size_t(p) * pitch;
    for (size_t i = 0; i < lanes; ++i) {
      hi = std::max(hi, row[i]);
      lo = std::min(lo, row[i]);
    }
  }
  s.max_abs = std::max(uint32_t(hi), 0u - uint32_t(lo));
  s.mags.reserve(total / stride + 1);
  size_t first = 0;  // the first lane of the next row sampled
  for (uint32_t p : sb.positions) {
    const int32_t* row = C + size_t(p) * pitch;
    size_t i = first;
    for (; i < lanes; i += stride) {
      const uint32_t a = row[i] < 0 ? 0u - uint32_t(row[i]) : uint32_t(row[i]);
      s.mags.push_back(std::min(a, kMaxSampledMagnitude));
    }
    first = i - lanes;
  }
  s.dist_scale = double(total) / double(s.mags.size());
  return s;
}

// The ladder of steps, around the high-rate estimate est = sqrt(12 / w) * rms.
// With an error target the chosen step was between 0.8 and 6.5 est on all
// six development sequences at KG 0.05..3 (or the step that zeroes the
// whole subband): the ladder spans est / 2 to 16 est, plus that last step.
// A size target's rms is the --bpvf calibration's level (enc_rate.h), the
// file's average; its GOFs share the bits equally, not the error, so a GOF
// may need much finer steps: its ladder spans est / 32 to 16 est.
std::vector<int32_t> RdLadder(double est, double rms_grid, bool bits_budget, int32_t max_step) {
  const int32_t min_step =
      rms_grid > 0
          ? static_cast<int32_t>(std::clamp(est / (bits_budget ? 32 : 2), 1.0, double(max_step)))
          : 1;
  const int32_t top_step =
      rms_grid > 0 ? static_cast<int32_t>(std::clamp(est * 16, double(min_step), double(max_step)))
                   : max_step;
  std::vector<int32_t> ladder = StepLadder(min_step, top_step);
  if (ladder.back() < max_step) ladder.push_back(max_step);  // the whole subband zeroed
  return ladder;
}

// The rates of the unpriced points but the last from the proxy, scaled by
// its ratio to the real rate at the priced ones (the anchors), log-linear
// in the step between them and extrapolated beyond.
void ScaleProxyRates(const std::vector<double>& proxy, std::vector<bool>* priced, SubbandRd* rd) {
  const size_t P = rd->points.size();
  std::vector<RdPoint>& pts = rd->points;
  // Ratios real / proxy at the anchors (the last, zeroing, step is not
  // one: the proxy knows nothing of the per-sample flags).
  std::vector<std::pair<double, double>> anchor;  // (log step, log ratio)
  for (size_t i = 0; i + 1 < P; ++i)
    if ((*priced)[i] && proxy[i] > 0 && pts[i].bits > 0)
      anchor.push_back({std::log(double(pts[i].step)), std::log(pts[i].bits / proxy[i])});
  if (anchor.empty()) return;
  for (size_t i = 0; i + 1 < P; ++i) {
    if ((*priced)[i]) continue;
    const double x = std::log(double(pts[i].step));
    double log_ratio = anchor.front().second;
    if (anchor.size() > 1) {
      // The bracketing pair, or the nearest pair outside them.
      size_t a = 1;
      while (a + 1 < anchor.size() && x > anchor[a].first) ++a;
      const double t = (x - anchor[a - 1].first) / (anchor[a].first - anchor[a - 1].first);
      log_ratio = anchor[a - 1].second + (anchor[a].second - anchor[a - 1].second) * t;
    }
    const double ratio = std::exp(log_ratio);
    pts[i].bits = ratio * proxy[i];
    (*priced)[i] = true;
  }
}

// Whatever is left unpriced: log-linear interpolation between its priced
// neighbours (the first and last points are priced).
void InterpolateRates(const std::vector<bool>& priced, SubbandRd* rd) {
  const size_t P = rd->points.size();
  std::vector<RdPoint>& pts = rd->points;
  for (size_t i = 1; i + 1 < P; ++i) {
    if (priced[i]) continue;
    size_t lo_i = i - 1, hi_i = i + 1;
    while (!priced[hi_i]) ++hi_i;
    const double lo = pts[lo_i].bits, hi = pts[hi_i].bits;
    const double t = std::log(double(pts[i].step) / pts[lo_i].step) /
                     std::log(double(pts[hi_i].step) / pts[lo_i].step);
    pts[i].bits = lo > 0 && hi > 0 ? lo * std::pow(hi / lo, t) : lo + (hi - lo) * t;
  }
}

}  // namespace

QuantizationStats Quantization(const std::vector<double>& mags, int32_t r, int32_t step) {
  const double rd = r, sd = step;
  QuantizationStats q;
  // The error over every magnitude: four partial sums break the dependency
  // chain, and the loop vectorizes.
  {
    double sum[4] = {0, 0, 0, 0};
    const size_t n = mags.size();
    size_t i = 0;
    for (; i + 4 <= n; i += 4) {
      for (int j = 0; j < 4; ++j) {
        const double a = mags[i + j];
        const double e = a - double(int32_t((a + rd) / sd)) * sd;
        sum[j] += e * e;
      }
    }
    for (; i < n; ++i) {
      const double a = mags[i];
      const double e = a - double(int32_t((a + rd) / sd)) * sd;
      sum[0] += e * e;
    }
    q.dist = (sum[0] + sum[1]) + (sum[2] + sum[3]);
  }
  // The proxy over every 4th (a histogram does not vectorize; 16K values
  // estimate the entropy of a few dozen classes well), scaled to all.
  uint32_t hist[34] = {};
  size_t counted = 0;
  // (A product with the reciprocal can be off by one at exact multiples of
  // the step: immaterial to an estimate.)
  const double inv = 1.0 / sd;
  for (size_t i = 0; i < mags.size(); i += 4, ++counted)
    ++hist[std::bit_width(uint32_t(int32_t((mags[i] + rd) * inv)))];
  for (int b = 0; b < 34; ++b) {
    if (hist[b] == 0) continue;
    const double c = hist[b];
    q.proxy += c * (-std::log2(c / double(counted)) +
                    (b > 0 ? double(b) : 0.0));  // class, b - 1 bits, sign
  }
  q.proxy *= double(mags.size()) / double(counted);
  return q;
}

// With an error target the allocation picks steps between 0.8 and 6.5 est
// (see MeasureRd), so two anchors sit nearest 1.2 est and 4 est; the rates
// at the other steps come from the proxy, scaled by its ratio to the real
// rate at the anchors (log-linear in the step, extrapolated beyond them).
// How close that comes to pricing every step: bench/README.md, "Encoder
// constants".
//
// A size target's ladder reaches four octaves further down (RdLadder):
// two more anchors sit nearest 0.35 est and 0.1 est, each about as far
// under the one above as 4 est is over 1.2 est. On short ladders every
// other entry is priced, and the rates between are interpolated.
std::vector<bool> PricedSteps(const std::vector<int32_t>& ladder, double est, bool bits_budget,
                              bool* proxy) {
  std::vector<bool> priced(ladder.size(), false);
  *proxy = !(ladder.size() <= 6 || !(est > 0));
  if (!*proxy) {
    for (size_t i = 0; i < ladder.size(); ++i) priced[i] = i % 2 == 0 || i + 1 == ladder.size();
    return priced;
  }
  const std::vector<double> anchors =
      bits_budget ? std::vector<double>{0.1, 0.35, 1.2, 4.0} : std::vector<double>{1.2, 4.0};
  for (double f : anchors) {
    size_t best = 0;
    for (size_t i = 1; i < ladder.size(); ++i)
      if (std::fabs(std::log(ladder[i] / (f * est))) <
          std::fabs(std::log(ladder[best] / (f * est))))
        best = i;
    priced[best] = true;
  }
  priced.back() = true;
  return priced;
}

SubbandRd MeasureRd(const CodecContext& ctx, const Subband& sb, const int32_t* C, size_t lanes,
                    size_t pitch, double rms_grid, bool bits_budget, bool rdoq,
                    FirstError* errors) {
  const kernels::Kernels& k = ctx.kernels;
  SubbandRd rd;
  rd.weight = sb.weight;
  const SubbandSample sample = SampleSubband(sb, C, lanes, pitch);
  std::vector<int32_t> scratch(sample.picks * pitch);
  const int32_t max_step =
      static_cast<int32_t>(std::min<int64_t>(int64_t(1) << 30, 2 * int64_t(sample.max_abs) + 2));
  const double est = std::sqrt(12.0 / sb.weight) * rms_grid;
  const std::vector<int32_t> ladder = RdLadder(est, rms_grid, bits_budget, max_step);
  bool use_proxy = false;
  const std::vector<bool> price = PricedSteps(ladder, est, bits_budget, &use_proxy);
  CoefficientCoder coder(ctx.topo, ctx.config.predictor, k);
  // RDOQ of the picks, quantized at `step` in scratch, in place; returns the
  // ratio of their error after it to their error before (1 if none before).
  Subband picked;
  picked.positions = sample.local_pos;
  auto picks_error = [&](int32_t step) {
    double e = 0;
    for (size_t j = 0; j < sample.picks; ++j)
      for (size_t i = 0; i < lanes; ++i) {
        const double d =
            double(sample.local[j * pitch + i]) - double(scratch[j * pitch + i]) * step;
        e += d * d;
      }
    return e;
  };
  auto optimise_picks = [&](int32_t step) {
    const double plain = picks_error(step);
    coder.OptimiseSubband(picked, sample.local.data(), scratch.data(), step,
                          RdoqQuantizer::Kappa());
    return plain > 0 ? picks_error(step) / plain : 1.0;
  };
  std::vector<bool> priced;
  std::vector<double> proxy;
  for (size_t i = 0; i < ladder.size(); ++i) {
    const int32_t step = ladder[i];
    RdPoint pt;
    pt.step = step;
    // The picks are quantized at every step (cheap next to coding them): a
    // step that zeroes them all is priced (a flag per sample) and ends the
    // ladder, since coarser steps change nothing.
    if (!errors->Note(QuantizeSubband(k, sb, step, sample.local.data(), scratch.data(), lanes,
                                      pitch, sample.local_pos)))
      return rd;
    bool zero = true;
    for (size_t j = 0; j < sample.picks; ++j)
      zero = zero && AllZero(scratch.data() + j * pitch, lanes);
    const double rdoq_ratio = rdoq && !zero ? optimise_picks(step) : 1.0;
    if (price[i] || zero || rdoq)
      pt.bits = coder.EstimateBits(sample.local_pos, scratch.data()) * sample.rate_scale;
    if (!errors->Note(coder.status())) return rd;
    const QuantizationStats qs = Quantization(sample.mags, RoundingFor(sb, step), step);
    pt.dist = qs.dist * sample.dist_scale * rdoq_ratio;
    rd.points.push_back(pt);
    priced.push_back(price[i] || zero || rdoq);
    proxy.push_back(qs.proxy * sample.dist_scale);
    if (zero) break;
  }
  // An unpriced last point (the ladder ended on it) takes its neighbour's rate.
  if (!priced.back())
    rd.points.back().bits = rd.points[rd.points.size() - 2].bits, priced.back() = true;
  if (use_proxy) ScaleProxyRates(proxy, &priced, &rd);
  InterpolateRates(priced, &rd);
  return rd;
}

}  // namespace mcw
