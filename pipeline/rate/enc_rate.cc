// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The rate calibration of a --bpvf encode (see enc_rate.h).
#include "pipeline/rate/enc_rate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "pipeline/format/container.h"
#include "pipeline/trace.h"

namespace mcw {
namespace {

constexpr int kCalibrationTrials = 6;
constexpr double kCalibrationTolerance = 0.04;
// d bits / d log(rms) at high rate: 3 coordinates, one bit each per halving.
constexpr double kHighRateBitsPerLog = 3.0 / 0.6931471805599453;

// The sample GOFs a calibration codes: ReadSampleGofs' spread, less one at
// a time (the last, then the first, ...) while they hold more than a
// quarter of the frames; one at least.
std::vector<SampleGof> CalibrationSample(std::vector<SampleGof> all, const CodecConfig& cfg) {
  auto frames_of = [&](const std::vector<SampleGof>& v) {
    uint64_t n = 0;
    for (const SampleGof& s : v) n += cfg.gof_frames(s.g);
    return n;
  };
  while (all.size() > 1 && 4 * frames_of(all) > cfg.frames) {
    // Drop the sample nearest the ends first: the middle ones stay spread.
    all.erase(all.size() % 2 ? all.end() - 1 : all.begin());
  }
  return all;
}

}  // namespace

StatusOr<std::vector<SampleGof>> ReadSampleGofs(FrameReader& input, const CodecConfig& cfg) {
  const uint32_t G = cfg.gof_count(), count = std::min<uint32_t>(G, 4);
  std::vector<SampleGof> out;
  for (uint32_t i = 0; i < count; ++i) {
    const uint32_t g = uint32_t((uint64_t(2 * i + 1) * G) / (2 * count));
    if (!out.empty() && out.back().g == g) continue;
    const uint32_t n = cfg.gof_frames(g) + (g + 1 < G ? 1 : 0);
    SampleGof s{g, std::vector<float>(size_t(n) * cfg.lanes())};
    MCW_RETURN_IF_ERROR(input.ReadFrames(cfg.gof_first(g), n, s.frames.data()));
    out.push_back(std::move(s));
  }
  return out;
}

double BpvfStartRms(const SequenceStats& stats, double bpvf) {
  const double spread =
      std::sqrt(stats.kg_denominator / std::max(1.0, 3.0 * stats.vertices * stats.frames));
  const double at_kg01 = 1e-3 * (spread > 0 ? spread : std::max(1.0, stats.max_abs));
  if (bpvf >= 5) return at_kg01 * std::exp2((5 - bpvf) / 3);
  return at_kg01 * (5 / bpvf) * (5 / bpvf);
}

StatusOr<BpvfCalibration> CalibrateBpvf(FrameReader& input, const CodecContext& ctx,
                                        const EncodeOptions& options, size_t fixed_bytes,
                                        double extent, double start_rms) {
  const CodecConfig& cfg = ctx.config;
  const uint32_t V = cfg.vertices, G = cfg.gof_count();
  const size_t lanes = cfg.lanes();
  const double vf = double(V) * cfg.frames;
  const double target_bits_vf = std::max(1e-3, options.target_value - 8.0 * fixed_bytes / vf);
  MCW_ASSIGN_OR_RETURN(std::vector<SampleGof> read, ReadSampleGofs(input, cfg));
  const std::vector<SampleGof> sample = CalibrationSample(std::move(read), cfg);
  uint64_t sample_vf = 0;
  for (const SampleGof& s : sample) sample_vf += uint64_t(cfg.gof_frames(s.g)) * V;
  auto bits_at = [&](double rms) -> StatusOr<double> {
    const int32_t key_step = KeyFrameStep(cfg, rms / cfg.grid.step);
    double bits = 0;
    for (const SampleGof& s : sample) {
      const uint32_t g = s.g, n = cfg.gof_frames(g);
      const bool has_next = g + 1 < G;
      MCW_ASSIGN_OR_RETURN(EncodedKey key, EncodeKeyFrame(ctx, s.frames.data(), key_step));
      EncodedKey next;
      if (has_next) {
        MCW_ASSIGN_OR_RETURN(next, EncodeKeyFrame(ctx, &s.frames[size_t(n) * lanes], key_step));
      }
      GofBudget b;
      b.rms_hint = rms;
      b.kind = GofBudget::kDistortion;
      b.value = rms * rms * 3.0 * V * n;
      MCW_ASSIGN_OR_RETURN(EncodedGof e, EncodeGof(ctx, s.frames.data(), n, std::move(key),
                                                   has_next ? &next : nullptr, b, options));
      bits += 8.0 * (e.Serialize().size() + kChunkFraming);
    }
    if (TraceOn())
      std::fprintf(stderr, "  calibration rms %.4g: %.4g bits/vf (target %.4g)\n", rms,
                   bits / sample_vf, target_bits_vf);
    return bits / sample_vf;
  };
  // The levels searched: from an eighth of the grid's step (where the key
  // frames' and the details' steps are all 1: nothing finer is coded on
  // this grid) to the whole box (everything zero; `extent`: the box's
  // largest side). Searched in logs: u = log(rms), y = log(bits).
  const double u_min = std::log(cfg.grid.step / 8);
  const double u_max = std::max(u_min, std::log(extent));
  const double y_target = std::log(target_bits_vf);
  BpvfCalibration cal;
  // Points measured; lo: the largest error level over the target, hi: the
  // smallest under it (bits fall as the level rises).
  double u_lo = NAN, y_lo = NAN, u_hi = NAN, y_hi = NAN, u_prev = NAN, y_prev = NAN;
  double u = std::clamp(std::log(start_rms), u_min, u_max);
  for (int trial = 0; trial < kCalibrationTrials; ++trial) {
    MCW_ASSIGN_OR_RETURN(const double b, bits_at(std::exp(u)));
    const double y = std::log(std::max(b, 1e-9));
    if (y > y_target && (std::isnan(u_lo) || u > u_lo)) {
      u_lo = u;
      y_lo = y;
    }
    if (y <= y_target && (std::isnan(u_hi) || u < u_hi)) {
      u_hi = u;
      y_hi = y;
    }
    if (std::abs(y - y_target) < std::log1p(kCalibrationTolerance)) {
      cal.rms = std::exp(u);
      return cal;
    }
    // Out of reach: the finest level is still under the target, or the
    // coarsest still over it.
    if (y < y_target && u <= u_min) {
      cal.above_reach = true;
      cal.highest_bits_vf = b;
      cal.rms = std::exp(u);
      return cal;
    }
    if (y > y_target && u >= u_max) {
      cal.below_reach = true;
      cal.lowest_bits_vf = b;
      cal.rms = std::exp(u);
      return cal;
    }
    // Next level: the secant through the last two points (before there are
    // two, the slope of the high-rate rule, 3 bits per vertex for each
    // halving of the error, at the rate measured, held to 0.15..0.5, the
    // slopes measured on cow over 0.25..28 bpvf; kept between -8 and -0.1
    // after, so a flat stretch of the
    // curve does not throw the level out of range), at most a factor 64
    // away, and inside the bracket once there is one.
    double slope = -std::clamp(kHighRateBitsPerLog / b, 0.15, 0.5);
    if (!std::isnan(u_prev) && u != u_prev)
      slope = std::clamp((y - y_prev) / (u - u_prev), -8.0, -0.1);
    double next = u + std::clamp((y_target - y) / slope, -std::log(64.0), std::log(64.0));
    if (!std::isnan(u_lo) && !std::isnan(u_hi)) {
      // Bracketed: the log-log interpolation between its ends, kept off them.
      const double t = std::clamp((y_lo - y_target) / (y_lo - y_hi), 0.1, 0.9);
      const double inside = u_lo + t * (u_hi - u_lo);
      if (!(next > std::min(u_lo, u_hi) && next < std::max(u_lo, u_hi))) next = inside;
    }
    u_prev = u;
    y_prev = y;
    u = std::clamp(next, u_min, u_max);
  }
  // Out of trials: the level interpolated between the bracket's ends, or the
  // end nearest the target.
  if (!std::isnan(u_lo) && !std::isnan(u_hi)) {
    const double t = std::clamp((y_lo - y_target) / (y_lo - y_hi), 0.0, 1.0);
    cal.rms = std::exp(u_lo + t * (u_hi - u_lo));
  } else {
    cal.rms = std::exp(std::isnan(u_lo) ? u_hi : u_lo);
  }
  return cal;
}

}  // namespace mcw
