// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// One GOF of a planned file (see enc_plan.h): its key frames at the planned
// step, its budget from the target, and the searches a target needs (the
// main layer's level for --max-error, the key step of a lone short GOF).
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "pipeline/format/container.h"
#include "pipeline/enc_plan.h"
#include "pipeline/model/grid.h"
#include "pipeline/model/transform.h"

#include <tbb/parallel_invoke.h>

namespace mcw {
namespace {

// ||A_g - E(A_g)||^2 over the frames of one GOF.
double KgDenominator(const float* frames, uint32_t n, uint32_t V) {
  double total = 0;
  for (uint32_t f = 0; f < n; ++f) {
    const float* p = frames + size_t(f) * V * 3;
    double sum[3] = {0, 0, 0}, sq = 0;
    for (uint32_t v = 0; v < V; ++v)
      for (int c = 0; c < 3; ++c) {
        sum[c] += p[3 * v + c];
        sq += double(p[3 * v + c]) * p[3 * v + c];
      }
    double csq = 0;
    for (int c = 0; c < 3; ++c) csq += (sum[c] / V) * (sum[c] / V);
    total += std::max(0.0, sq - V * csq);
  }
  return total;
}

// A key frame at the planned step (KeyFrameStep), or for a --kg target at
// the step described below; n: the frames of the GOF it opens.
//
// For a --kg target: the planned step suits long GOFs, where a key frame's error is a small part of
// the frames it reaches; in a short GOF (a short sequence, a one-frame last GOF, --gof 4) the key
// frame's own error can exceed the GOF's whole budget, which no detail allocation repairs (the
// round-trip fuzzer found a one-frame sequence at KG 1.21 for a target of 0.97). So the step is
// made finer until
//   W(n) * E_key <= kKeyShare * aim^2 * n * den(key)
// with E_key the frame's measured squared error, den(key) its KG denominator
// (so the right side is a share of the budget of n such frames), n the frames
// of the GOF it opens and W(n) its synthesis weight there. A quarter leaves
// room for key errors that add up where they meet (twice their energies at
// worst). Decided from the frame and n alone, so the GOF that ends at this
// key frame codes it the same way.
constexpr double kKeyShare = 0.25;

// A file of one GOF: its key frame opens no other GOF, and no other key
// frame's error meets it, so the step chosen above (for long sequences) is
// only where a search starts: the GOF is coded again with the key frame's
// step made coarser by these factors until the whole GOF no longer meets
// the target, then between the factor of the smallest result and the next
// one, and the smallest result is kept.
// A one-frame file is then its key frame near the target (issue #19: one
// frame of fox asked KG 0.5 got 0.140 at 75.6 bpvf). The search codes the
// GOF up to 14 times, so it runs only for sets of fewer than
// kShortSetFrames frames (the short inputs of issue #19) of at most
// kLoneGofMaxWork vertex-frames, which bounds the time it adds.
constexpr double kLoneKeyCoarsening[] = {1.5, 2, 3, 4, 6, 8, 12, 16};
constexpr int kLoneKeyBisections = 4;
constexpr int kTinyKeyBisections = 5;  // sets of fewer than kTinySetFrames
constexpr uint64_t kLoneGofMaxWork = uint64_t(1) << 16;

StatusOr<EncodedKey> EncodePlannedKeyFrame(const FilePlan& plan, const EncodeOptions& options,
                                           const float* frame, uint32_t n) {
  const CodecContext& ctx = *plan.ctx;
  const CodecConfig& cfg = ctx.config;
  if (options.target != TargetKind::kKg) return EncodeKeyFrame(ctx, frame, plan.key_step);
  const double aim = plan.kg_aim / 100;
  const double allowed = kKeyShare * aim * aim * n * KgDenominator(frame, 1, cfg.vertices) /
                         KeyFrameWeight(n, cfg.levels, cfg.scheme);
  int32_t step = plan.key_step;
  for (;;) {
    MCW_ASSIGN_OR_RETURN(EncodedKey key, EncodeKeyFrame(ctx, frame, step));
    if (step == 1) return key;
    const double e = KeyFrameError(cfg, key, frame);
    if (e <= allowed) return key;
    // The squared error goes with step^2: jump near the step that fits, at
    // least one finer.
    const double fit = std::floor(step * std::sqrt(allowed / e));
    step = std::min<int32_t>(step - 1, static_cast<int32_t>(std::max(1.0, fit)));
  }
}

// The budget of GOF `frames` (n frames of V vertices) under the target.
GofBudget MakeBudget(const FilePlan& plan, const EncodeOptions& options, const float* frames,
                     uint32_t n, uint32_t V) {
  GofBudget budget;
  budget.rms_hint = plan.key_rms;
  if (options.target == TargetKind::kKg) {
    budget.kind = GofBudget::kDistortion;
    budget.value = (plan.kg_aim / 100) * (plan.kg_aim / 100) * KgDenominator(frames, n, V);
  } else if (options.target == TargetKind::kBpvf) {
    budget.kind = GofBudget::kBits;
    budget.value = plan.bpvf_geometry_target * double(V) * n;
  } else if (options.target == TargetKind::kMaxError) {
    budget.kind = GofBudget::kMaxError;
    budget.value = options.target_value;
  } else {
    budget.kind = GofBudget::kExact;
  }
  return budget;
}

// A --max-error GOF: the smallest total the allocator finds, the main layer
// at a few RMS levels (kMaxErrorRms), the corrections making up the rest.
StatusOr<EncodedGof> EncodeSmallestOverRmsLevels(const CodecContext& ctx, const float* frames,
                                                 uint32_t n, const EncodedKey& key,
                                                 const EncodedKey* next, GofBudget budget,
                                                 const EncodeOptions& options) {
  EncodedGof enc;
  size_t best = SIZE_MAX;
  for (double f : kMaxErrorRms) {
    budget.rms_hint = f * options.target_value;
    MCW_ASSIGN_OR_RETURN(EncodedGof trial, EncodeGof(ctx, frames, n, key, next, budget, options));
    const size_t size = trial.Serialize().size();
    if (size < best) {
      best = size;
      enc = std::move(trial);
    }
  }
  return enc;
}

// Whether a KG GOF is a file's lone GOF small enough for the key-step
// search of EncodeLoneGof (kShortSetFrames, kLoneGofMaxWork).
bool SearchesLoneKeyStep(const CodecConfig& cfg, const GofBudget& budget, uint32_t n) {
  return budget.kind == GofBudget::kDistortion && cfg.gof_count() == 1 && n < kShortSetFrames &&
         uint64_t(n) * cfg.vertices <= kLoneGofMaxWork;
}

// A file's lone GOF (see kLoneKeyCoarsening): coded with `key`, then with
// its step coarser by the ladder's factors while the target is met, then by
// bisection of a bracket (below); the smallest GOF that meets it (or the
// first) is kept.
StatusOr<EncodedGof> EncodeLoneGof(const CodecContext& ctx, const float* frames, uint32_t n,
                                   EncodedKey key, const GofBudget& budget,
                                   const EncodeOptions& options) {
  const int32_t step = key.step;
  MCW_ASSIGN_OR_RETURN(EncodedGof enc,
                       EncodeGof(ctx, frames, n, std::move(key), nullptr, budget, options));
  size_t best = enc.Serialize().size();
  // Codes the GOF with the key frame's step times f; whether it meets the
  // target, and whether it is the smallest result so far (then kept).
  struct Trial {
    bool meets = false, smallest = false;
  };
  auto try_factor = [&](double f) -> StatusOr<Trial> {
    const int32_t coarser = static_cast<int32_t>(std::min(std::round(step * f), double(1 << 24)));
    MCW_ASSIGN_OR_RETURN(EncodedKey wider, EncodeKeyFrame(ctx, frames, coarser));
    MCW_ASSIGN_OR_RETURN(EncodedGof trial,
                         EncodeGof(ctx, frames, n, std::move(wider), nullptr, budget, options));
    Trial t;
    t.meets = trial.error <= budget.value;
    const size_t size = trial.Serialize().size();
    if (t.meets && size < best) {
      best = size;
      enc = std::move(trial);
      t.smallest = true;
    }
    return t;
  };
  // Ladder: coarser factors until one misses the target. The size falls
  // with the key's step until the detail bands must start repairing the
  // key frame's error (a set of 2+ frames: its other frames reach it) or
  // the target is missed (one frame), so the smallest result lies between
  // the factor that gave it (`low`) and the next one tried (`high`); that
  // bracket is then halved (geometrically) kTinyKeyBisections times.
  // Sets of kTinySetFrames or more keep the bracket they had (the last
  // factor that met the target and the first that did not, halved
  // kLoneKeyBisections times), so the golden 12-frame encode keeps its bytes.
  const bool by_size = n < kTinySetFrames;
  double low = 1, high = 0;
  for (double f : kLoneKeyCoarsening) {
    MCW_ASSIGN_OR_RETURN(const Trial t, try_factor(f));
    if (by_size ? t.smallest : t.meets) {
      low = f;
      high = 0;
    } else if (high == 0) {
      high = f;
    }
    if (!t.meets) break;
  }
  for (int i = 0; high > 0 && i < (by_size ? kTinyKeyBisections : kLoneKeyBisections); ++i) {
    const double mid = std::sqrt(low * high);
    MCW_ASSIGN_OR_RETURN(const Trial t, try_factor(mid));
    ((by_size ? t.smallest : t.meets) ? low : high) = mid;
  }
  return enc;
}

// Coded GOF g as the writer takes it: its chunk and its figures.
GofOutput ToOutput(const CodecConfig& cfg, uint32_t g, const EncodedGof& enc) {
  GofOutput out;
  AppendChunk(&out.chunk, kChunkGof, enc.Serialize());
  GofInfo& info = out.info;
  info.first_frame = cfg.gof_first(g);
  info.frames = cfg.gof_frames(g);
  info.clusters = enc.data.clusters;
  info.bytes = out.chunk.size();
  info.key = enc.key.size();
  info.labels = enc.labels.size();
  info.displacements = enc.displacements.size();
  info.coefficients = enc.coefficients.size();
  info.corrections = enc.corrections.size();
  out.error = enc.error;
  out.max_error2 = enc.max_error2;
  out.refine_seconds = enc.refine_seconds;
  return out;
}

}  // namespace

StatusOr<GofOutput> EncodeGofOf(const FilePlan& plan, uint32_t g, const std::vector<float>& frames,
                                const EncodeOptions& options) {
  const CodecContext& ctx = *plan.ctx;
  const CodecConfig& cfg = ctx.config;
  const uint32_t n = cfg.gof_frames(g);
  const bool has_next = g + 1 < cfg.gof_count();
  // This GOF's key frame and the next one (which that GOF codes too, the
  // same way), at once: a GOF alone at the end of a file keeps two cores busy.
  StatusOr<EncodedKey> key_or = EncodedKey(), next_or = EncodedKey();
  tbb::parallel_invoke([&] { key_or = EncodePlannedKeyFrame(plan, options, frames.data(), n); },
                       [&] {
                         if (has_next)
                           next_or = EncodePlannedKeyFrame(plan, options,
                                                           &frames[size_t(n) * cfg.lanes()],
                                                           cfg.gof_frames(g + 1));
                       });
  MCW_ASSIGN_OR_RETURN(EncodedKey key, std::move(key_or));
  MCW_ASSIGN_OR_RETURN(EncodedKey next, std::move(next_or));
  const EncodedKey* const next_key = has_next ? &next : nullptr;
  const GofBudget budget = MakeBudget(plan, options, frames.data(), n, cfg.vertices);
  EncodedGof enc;
  if (budget.kind == GofBudget::kMaxError) {
    MCW_ASSIGN_OR_RETURN(
        enc, EncodeSmallestOverRmsLevels(ctx, frames.data(), n, key, next_key, budget, options));
  } else if (SearchesLoneKeyStep(cfg, budget, n)) {
    MCW_ASSIGN_OR_RETURN(enc,
                         EncodeLoneGof(ctx, frames.data(), n, std::move(key), budget, options));
  } else {
    MCW_ASSIGN_OR_RETURN(
        enc, EncodeGof(ctx, frames.data(), n, std::move(key), next_key, budget, options));
  }
  return ToOutput(cfg, g, enc);
}

}  // namespace mcw
