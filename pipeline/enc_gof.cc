// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Encoder side of a GOF: key frame, clustering, compensation, lifting,
// allocation, quantization and entropy coding (see gof.h for the data flow).
// EncodeGof and CodeGofVariant read as their stages; the quantization stage
// is GofQuantizer (gof_quantizer.h), the rate control (R-D curves,
// allocation, closed loops) lives in rate/.
#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>

#include "base/first_error.h"
#include "pipeline/trace.h"
#include "pipeline/model/affine.h"
#include "pipeline/rate/allocate.h"
#include "pipeline/format/bytes.h"
#include "pipeline/format/gof_header.h"
#include "pipeline/model/cluster.h"
#include "pipeline/entropy/coefficients.h"
#include "pipeline/entropy/corrections.h"
#include "pipeline/gof.h"
#include "pipeline/gof_quantizer.h"
#include "pipeline/rate/closed_loop.h"
#include "pipeline/rate/rd_curve.h"
#include "pipeline/rate/rdoq.h"
#include "pipeline/entropy/side_info.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

namespace mcw {
namespace {

// round(a / b) for b > 0, halves up, in exact integer arithmetic.
int64_t RoundDiv(int64_t a, int64_t b) {
  const int64_t num = 2 * a + b, den = 2 * b;
  return num >= 0 ? num / den : -((-num + den - 1) / den);
}

// Displacement step in grid units: about half the per-coordinate error
// budget, so rounding the displacements costs a few percent of the budget
// while keeping them cheap to send.
int32_t DisplacementStep(const CodecConfig& cfg, double budget_rms_grid) {
  if (cfg.target == TargetKind::kLossless) return 1;
  if (budget_rms_grid > 0)
    return static_cast<int32_t>(std::clamp(budget_rms_grid / 2, 1.0, double(1 << 20)));
  return 8;
}

// One way of preparing a GOF for coding: clusters and displacements (or a
// single zero-displacement cluster) and the lifted, compensated frames.
struct Variant {
  std::vector<uint32_t> label;
  uint32_t clusters = 1;
  int32_t disp_step = 1;
  std::vector<int32_t> disp;
  Buffer coeff;
  std::vector<uint8_t> labels_bytes, disp_bytes;
  // Blended affine compensation (then disp is empty; see affine.h).
  bool affine = false;
  uint32_t blend_radius = 0, affine_shift = 0;
  std::vector<int32_t> affine_params;  // the per-lane displacements: CodeGofVariant
  // OK, or the kernels' failure while preparing or estimating it (then
  // coeff is not usable): checked before the variant is coded.
  Status status;
};

// Hops over which neighbouring clusters' motions blend (affine.h). Fixed a
// priori, not tuned: a few rings on each side of a border are enough to
// remove the seam the 1-ring predictor sees, few enough to keep the joints
// of an articulated mesh apart.
constexpr uint32_t kBlendRadius = 3;

// The clusters of a GOF from its first two frames (eq. 9-13), by least
// squares and region growing; the Ceres refinement (RefineClusters) is a
// separate step, run only where compensation may be used.
struct GofClusters {
  std::vector<double> p0, p1;  // frames 0 and 1, grid units
  VertexMotions motions;       // shared by the clusterings at other thresholds
  Clustering cl;
  double eps = 0;
  Status status;  // OK, or the kernels' failure (then the rest is not usable)
};
GofClusters ClusterGof(const CodecContext& ctx, const Buffer& X, const EncodeOptions& options) {
  const size_t lanes = ctx.config.lanes(), pitch = ctx.config.pitch();
  GofClusters c;
  c.p0.resize(lanes);
  c.p1.resize(lanes);
  for (size_t i = 0; i < lanes; ++i) {
    c.p0[i] = X[i];
    c.p1[i] = X[pitch + i];
  }
  ClusterOptions co;
  co.eps = options.cluster_eps;
  co.refine = false;
  co.kernels = &ctx.kernels;
  ClusterReport report;
  StatusOr<VertexMotions> motions =
      FitVertexMotions(ctx.topo, c.p0.data(), c.p1.data(), &ctx.kernels);
  if (!motions.ok()) {
    c.status = motions.status();
    return c;
  }
  c.motions = std::move(motions).value();
  c.cl = ClusterFromMotions(ctx.topo, c.p0.data(), c.p1.data(), c.motions, co, &report);
  c.eps = report.eps;
  return c;
}

// X: the GOF's grid ints (n frames, pitch() apart), lifted in place into the
// variant's coefficients; B: the next key frame's grid ints (or empty);
// clusters: null for the plain variant.
// The least-squares blended affine motion of one clustering (affine.h):
// what does not depend on the parameters' precision, so that one model
// serves every precision tried.
struct AffineModel {
  BlendSetup setup;
  AffineSolution solution;
};
AffineModel FitAffineModel(const CodecContext& ctx, const Buffer& X,
                           const std::vector<int32_t>& B_in, const EncodedKey& key,
                           const Clustering& clusters);
Variant PrepareAffineVariant(const CodecContext& ctx, Buffer X, const EncodedKey& key,
                             const EncodedKey* next_key, const Clustering& clusters,
                             const AffineModel& model, int32_t disp_step);

Variant PrepareVariant(const CodecContext& ctx, Buffer X, const std::vector<int32_t>& B_in,
                       const EncodedKey& key, const EncodedKey* next_key,
                       const Clustering* clusters, int32_t disp_step) {
  const CodecConfig& cfg = ctx.config;
  const kernels::Kernels& k = ctx.kernels;
  const size_t lanes = cfg.lanes(), pitch = cfg.pitch();
  const uint32_t V = cfg.vertices;
  const uint32_t n = static_cast<uint32_t>(X.size() / pitch);
  const bool boundary = next_key != nullptr;
  const GofLayout layout = MakeLayout(n, boundary, cfg.levels, cfg.scheme);
  Variant v;
  v.label.assign(V, 0);
  v.disp_step = disp_step;
  const bool compensate = clusters != nullptr;
  if (compensate) {
    v.label = clusters->label;
    v.clusters = clusters->count;
  }
  // Geometry compensation (eq. 14-16): d_t(C) = mean over C of (x_t - x_0),
  // rounded to the displacement step; frames 1..n-1 and the next key frame.
  const uint32_t nd = n - 1 + (boundary ? 1 : 0);
  v.disp.assign(size_t(nd) * v.clusters * 3, 0);
  if (compensate) {
    std::vector<int64_t> count(v.clusters, 0);
    for (uint32_t i = 0; i < V; ++i) ++count[v.label[i]];
    std::vector<int64_t> sum(size_t(v.clusters) * 3);
    for (uint32_t t = 1; t <= nd; ++t) {
      const int32_t* xt = t < n ? &X[size_t(t) * pitch] : B_in.data();
      std::fill(sum.begin(), sum.end(), 0);
      for (uint32_t i = 0; i < V; ++i)
        for (int c = 0; c < 3; ++c)
          sum[3 * size_t(v.label[i]) + c] += int64_t(xt[3 * i + c]) - X[3 * size_t(i) + c];
      int32_t* dt = &v.disp[size_t(t - 1) * v.clusters * 3];
      for (uint32_t cl = 0; cl < v.clusters; ++cl)
        for (int c = 0; c < 3; ++c)
          dt[3 * cl + c] =
              static_cast<int32_t>(disp_step * RoundDiv(sum[3 * cl + c], count[cl] * disp_step));
    }
  }
  const std::vector<int32_t> lane_index =
      compensate ? kernels::LaneIndex(v.label.data(), V) : std::vector<int32_t>();
  // Both ends of the lifting are the decoded key frames (the next one
  // compensated onto this GOF with d_n), exactly as the decoder will have them.
  std::copy(key.decoded.begin(), key.decoded.end(), X.begin());
  std::vector<int32_t> B;
  if (boundary) {
    B = next_key->decoded;
    if (compensate)
      v.status = k.apply_displacement(B.data(), lane_index.data(),
                                      &v.disp[size_t(n - 1) * v.clusters * 3], lanes, -1);
  }
  v.labels_bytes = EncodeLabels(ctx.topo, v.label, v.clusters);
  std::vector<int32_t> units(v.disp.size());
  for (size_t i = 0; i < units.size(); ++i) units[i] = v.disp[i] / disp_step;
  StatusOr<std::vector<uint8_t>> disp_bytes = EncodeDisplacements(units, nd, v.clusters);
  if (disp_bytes.ok()) {
    v.disp_bytes = std::move(*disp_bytes);
  } else if (v.status.ok()) {
    v.status = InvalidArgumentError(disp_bytes.status().message() +
                                    ": motion this large cannot be compensated "
                                    "(--compensation off codes it)");
  }
  // Compensation x_t -= d_t(C) of frames 1..n-1, then the temporal lifting
  // (the coefficients replace X in place; sample 0 stays the key frame), by
  // lane ranges in parallel, each through all frames while in cache.
  const std::vector<LaneRange> ranges = LaneRanges(cfg);
  FirstError errors;
  errors.Note(v.status);
  tbb::parallel_for(size_t(0), ranges.size(), [&](size_t i) {
    const LaneRange r = ranges[i];
    kernels::GofArgs a = TransformArgs(layout, X.data() + r.begin, r.size(), pitch,
                                       boundary ? B.data() + r.begin : nullptr);
    if (compensate) {
      a.lane_index = lane_index.data() + r.begin;
      a.disp = v.disp.data();
      a.disp_stride = size_t(v.clusters) * 3;
    }
    if (!errors.failed()) errors.Note(k.forward_gof(a));
  });
  v.status = errors.status();
  v.coeff = std::move(X);
  return v;
}

// X: the GOF's grid ints (n frames, pitch() apart); B_in: the next key
// frame's (or empty). The fit is against the decoded key frame, of frames
// 1 .. n-1 and the next key frame.
AffineModel FitAffineModel(const CodecContext& ctx, const Buffer& X,
                           const std::vector<int32_t>& B_in, const EncodedKey& key,
                           const Clustering& clusters) {
  const size_t pitch = ctx.config.pitch();
  const uint32_t n = static_cast<uint32_t>(X.size() / pitch);
  AffineModel m;
  m.setup =
      MakeBlendSetup(ctx.topo, clusters.label, clusters.count, kBlendRadius, key.decoded.data());
  std::vector<const int32_t*> targets;
  for (uint32_t t = 1; t < n; ++t) targets.push_back(&X[size_t(t) * pitch]);
  if (!B_in.empty()) targets.push_back(B_in.data());
  m.solution = SolveBlendedAffine(m.setup, key.decoded.data(), targets);
  return m;
}

// The affine variant (affine.h): the model's parameters quantized at
// disp_step; the per-lane displacements they give, exactly as the decoder
// computes them, subtracted from the frames before the lifting.
Variant PrepareAffineVariant(const CodecContext& ctx, Buffer X, const EncodedKey& key,
                             const EncodedKey* next_key, const Clustering& clusters,
                             const AffineModel& model, int32_t disp_step) {
  const CodecConfig& cfg = ctx.config;
  const kernels::Kernels& k = ctx.kernels;
  const size_t lanes = cfg.lanes(), pitch = cfg.pitch();
  const uint32_t n = static_cast<uint32_t>(X.size() / pitch);
  const bool boundary = next_key != nullptr;
  const GofLayout layout = MakeLayout(n, boundary, cfg.levels, cfg.scheme);
  const uint32_t nd = n - 1 + (boundary ? 1 : 0);
  Variant v;
  v.affine = true;
  v.label = clusters.label;
  v.clusters = clusters.count;
  v.disp_step = disp_step;
  v.blend_radius = kBlendRadius;
  // Step 1: the parameters, quantized.
  const BlendSetup& setup = model.setup;
  AffineFit fit = QuantizeBlendedAffine(model.solution, disp_step);
  v.affine_shift = fit.shift;
  v.affine_params = std::move(fit.params);
  v.labels_bytes = EncodeLabels(ctx.topo, v.label, v.clusters);
  // Step 2: both lifting ends are the decoded key frames, the next one
  // compensated onto this GOF.
  std::copy(key.decoded.begin(), key.decoded.end(), X.begin());
  std::vector<int32_t> B;
  if (boundary) B = next_key->decoded;
  // Step 3: the per-lane displacements, as the decoder derives them,
  // subtracted from their frames (displacement t from X's frame t + 1, the
  // last from B) as each is computed, frames in parallel: no GOF-sized
  // buffer of them is kept. If one falls out of range (a fit gone wrong),
  // the same displacements are computed again and added back, and the
  // parameters are all zero.
  auto frame = [&](uint32_t t) { return t + 1 < n ? &X[size_t(t + 1) * pitch] : B.data(); };
  std::atomic<bool> in_range{true};
  auto compensate = [&](bool undo) {
    tbb::parallel_for(
        tbb::blocked_range<uint32_t>(0, nd), [&](const tbb::blocked_range<uint32_t>& r) {
          Buffer d(lanes);
          for (uint32_t t = r.begin(); t < r.end(); ++t) {
            if (!BlendedDisplacement(setup,
                                     &v.affine_params[size_t(t) * v.clusters * kAffineParams],
                                     disp_step, v.affine_shift, d.data()))
              in_range = false;
            (undo ? AddLanes : SubtractLanes)(frame(t), d.data(), lanes);
          }
        });
  };
  compensate(false);
  if (!in_range) {
    compensate(true);
    std::fill(v.affine_params.begin(), v.affine_params.end(), 0);
  }
  v.disp_bytes = EncodeAffineParams(v.affine_params, nd, v.clusters);
  // Step 4: the temporal lifting by lane ranges in parallel.
  const std::vector<LaneRange> ranges = LaneRanges(cfg);
  FirstError errors;
  tbb::parallel_for(size_t(0), ranges.size(), [&](size_t i) {
    const LaneRange r = ranges[i];
    if (!errors.failed())
      errors.Note(k.forward_gof(TransformArgs(layout, X.data() + r.begin, r.size(), pitch,
                                              boundary ? B.data() + r.begin : nullptr)));
  });
  v.status = errors.status();
  v.coeff = std::move(X);
  return v;
}

double EstimateCost(const kernels::Kernels& k, CoefficientCoder& coder, const GofLayout& layout,
                    const Variant& v, double rms_grid, size_t lanes, size_t pitch,
                    FirstError* errors);

// The index of least cost along an axis of `count` candidates, by local
// search: from `start` (default the middle) and its two neighbours, then
// on towards the cheaper side while the cost keeps falling. cost(i) is
// called at most once per index; the candidates of one round run in
// parallel. Exhaustive where the costs are unimodal along the axis, it
// tries 3 of 5 candidates where the middle one is best.
template <typename Cost>
size_t SearchAxis(size_t count, Cost&& cost, size_t start = SIZE_MAX) {
  std::vector<double> c(count, INFINITY);
  std::vector<bool> done(count, false);
  auto evaluate = [&](std::vector<size_t> idx) {
    std::sort(idx.begin(), idx.end());
    idx.erase(std::unique(idx.begin(), idx.end()), idx.end());
    std::erase_if(idx, [&](size_t i) { return i >= count || done[i]; });
    tbb::parallel_for(size_t(0), idx.size(), [&](size_t j) { c[idx[j]] = cost(idx[j]); });
    for (size_t i : idx) done[i] = true;
  };
  size_t at = start == SIZE_MAX ? count / 2 : start;
  evaluate({at == 0 ? 0 : at - 1, at, at + 1});
  for (;;) {
    size_t next = at;
    for (size_t i = (at == 0 ? 0 : at - 1); i <= at + 1 && i < count; ++i)
      if (done[i] && c[i] < c[next]) next = i;
    if (next == at) return at;
    at = next;
    evaluate({at == 0 ? 0 : at - 1, at + 1});
  }
}

// The affine variant of least estimated cost over clusterings of several
// granularities: eq. 11's threshold (the given one, else the mesh's
// default) times 1, 4, 16, 64 and 256, then over the parameters'
// precision: the displacement step times 1, 2, 4 or 8. An affine motion
// follows a whole limb where a translation follows a patch, and its 12
// parameters per cluster and frame cost four times a translation's, so the
// best clusters are coarser, by how much depends on the sequence and the
// rate: measured per GOF, not fixed. With --cluster-eps given, only that
// threshold. Each axis is searched locally (SearchAxis), not exhaustively.
// known: the GOF's least-squares clusters at the given threshold
// (ClusterGof of X), where the caller has them already. cost: the chosen
// variant's estimate (EstimateCost), where the caller wants it.
Variant BestAffineVariant(const CodecContext& ctx, const Buffer& X, const std::vector<int32_t>& B,
                          const EncodedKey& key, const EncodedKey* next_key, int32_t disp_step,
                          const EncodeOptions& options, const GofLayout& layout, double rms_grid,
                          const GofClusters* known = nullptr, double* cost = nullptr) {
  const CodecConfig& cfg = ctx.config;
  const GofClusters base = known ? *known : ClusterGof(ctx, X, options);
  if (!base.status.ok()) {
    Variant failed;
    failed.status = base.status;
    return failed;
  }
  std::vector<double> scales = {1};
  if (!(options.cluster_eps > 0)) scales = {1, 4, 16, 64, 256};
  std::vector<Variant> v(scales.size());
  std::vector<double> v_cost(scales.size(), INFINITY);
  std::vector<Clustering> clusterings(scales.size());
  std::vector<AffineModel> models(scales.size());
  FirstError errors;
  auto estimate = [&](const Variant& x) {
    CoefficientCoder probe(ctx.topo, cfg.predictor, ctx.kernels);
    return EstimateCost(ctx.kernels, probe, layout, x, rms_grid, cfg.lanes(), cfg.pitch(), &errors);
  };
  auto copy_of_x = [&] {
    Buffer Xc = GetBuffer(ctx.buffers, X.size());
    std::copy(X.begin(), X.end(), Xc.begin());
    return Xc;
  };
  // Step 1: the granularity, at the displacement step.
  // Each threshold's clusters grow from the same per-vertex motions.
  const size_t best = SearchAxis(scales.size(), [&](size_t i) {
    const double eps = base.eps * scales[i];
    Clustering cl = base.cl;
    if (scales[i] != 1) {
      ClusterOptions co;
      co.eps = eps;
      co.refine = false;
      cl = ClusterFromMotions(ctx.topo, base.p0.data(), base.p1.data(), base.motions, co);
    }
    // The Ceres refinement: robust per-cluster motions, border vertices
    // reassigned (what it gains: bench/README.md, "Encoder constants").
    if (options.refine_clusters) RefineClusters(ctx.topo, base.p0.data(), base.p1.data(), eps, &cl);
    clusterings[i] = std::move(cl);
    models[i] = FitAffineModel(ctx, X, B, key, clusterings[i]);
    v[i] =
        PrepareAffineVariant(ctx, copy_of_x(), key, next_key, clusterings[i], models[i], disp_step);
    v_cost[i] = estimate(v[i]);
    if (TraceOn())
      std::fprintf(stderr, "  affine eps x%g: %u clusters, %.0f bits\n", scales[i], v[i].clusters,
                   v_cost[i]);
    return v_cost[i];
  });
  for (size_t i = 0; i < scales.size(); ++i)
    if (i != best) PutBuffer(ctx.buffers, std::move(v[i].coeff));
  // Step 2: the parameters' precision on the chosen clusters, the same
  // least-squares model quantized more coarsely. Where the motion model
  // predicts nearly everything (many small clusters, rigid parts), the
  // parameters are the file, and the finest precision spends bits the
  // error target does not need.
  const std::vector<int32_t> factor = {1, 2, 4, 8};
  std::vector<Variant> w(factor.size());
  std::vector<double> w_cost(factor.size(), INFINITY);
  const size_t pick = SearchAxis(
      factor.size(),
      [&](size_t i) {
        if (i == 0) {
          w[0] = std::move(v[best]);
          return w_cost[0] = v_cost[best];
        }
        const int64_t step = int64_t(disp_step) * factor[i];
        if (step > (int64_t(1) << 30)) return double(INFINITY);
        w[i] = PrepareAffineVariant(ctx, copy_of_x(), key, next_key, clusterings[best],
                                    models[best], int32_t(step));
        w_cost[i] = estimate(w[i]);
        if (TraceOn()) std::fprintf(stderr, "  affine step x%d: %.0f bits\n", factor[i], w_cost[i]);
        return w_cost[i];
      },
      0);
  if (TraceOn())
    std::fprintf(stderr, "  affine chosen: eps x%g, step x%d\n", scales[best], factor[pick]);
  for (size_t i = 0; i < factor.size(); ++i)
    if (i != pick) PutBuffer(ctx.buffers, std::move(w[i].coeff));
  if (cost) *cost = w_cost[pick];
  // Any variant tried whose kernels failed fails the choice.
  if (errors.failed()) w[pick].status = errors.status();
  return std::move(w[pick]);
}

// Estimated bits of a variant: its side information plus its subbands
// quantized at the high-rate steps sqrt(12 / w) * rms (first sample of each).
// Where the variant or the kernels failed: infinity, the failure noted in
// *errors.
double EstimateCost(const kernels::Kernels& k, CoefficientCoder& coder, const GofLayout& layout,
                    const Variant& v, double rms_grid, size_t lanes, size_t pitch,
                    FirstError* errors) {
  if (!errors->Note(v.status)) return INFINITY;
  double bits = 8.0 * (v.labels_bytes.size() + v.disp_bytes.size());
  std::vector<int32_t> q(lanes);
  const std::vector<uint32_t> first = {0};
  for (const Subband& s : layout.subbands) {
    const int32_t step = static_cast<int32_t>(
        std::clamp(std::round(std::sqrt(12.0 / s.weight) * rms_grid), 1.0, 1e9));
    if (!errors->Note(k.quantize(&v.coeff[size_t(s.positions[0]) * pitch], q.data(), lanes, step,
                                 RoundingFor(s, step))))
      return INFINITY;
    bits += coder.EstimateBits(first, q.data()) * s.positions.size();
    if (!errors->Note(coder.status())) return INFINITY;
  }
  return bits;
}

}  // namespace

int32_t KeyFrameStep(const CodecConfig& cfg, double rms_grid) {
  if (cfg.target == TargetKind::kLossless || !(rms_grid > 0)) return 1;
  const double w = KeyFrameWeight(cfg.gof_size, cfg.levels, cfg.scheme);
  // The high-rate rule assumes every subband at high rate; at the rates mcw
  // runs, most detail coefficients quantize to zero and err less than step^2/12,
  // so the rule over-weights the key frames: its step is doubled (how the
  // factor was chosen: bench/README.md, "Encoder constants").
  rms_grid *= 2.0;
  return static_cast<int32_t>(
      std::clamp(std::round(std::sqrt(12.0 / w) * rms_grid), 1.0, double(1 << 24)));
}

StatusOr<EncodedKey> EncodeKeyFrame(const CodecContext& ctx, const float* frame, int32_t step) {
  const size_t lanes = ctx.config.lanes();
  EncodedKey key;
  key.step = step;
  std::vector<int32_t> x(lanes), q(lanes);
  ctx.config.grid.ToInts(frame, x.data(), lanes);
  Subband ks;
  ks.key = true;
  ks.positions = {0};
  MCW_RETURN_IF_ERROR(
      QuantizeSubband(ctx.kernels, ks, step, x.data(), q.data(), lanes, lanes, ks.positions));
  CoefficientCoder coder(ctx.topo, ctx.config.predictor, ctx.kernels);
  key.bytes = coder.Encode({ks}, q.data());
  MCW_RETURN_IF_ERROR(coder.status());
  key.decoded.resize(lanes);
  MCW_RETURN_IF_ERROR(ctx.kernels.dequantize(q.data(), key.decoded.data(), lanes, step));
  return key;
}

double KeyFrameError(const CodecConfig& cfg, const EncodedKey& key, const float* frame) {
  double e = 0;
  for (size_t i = 0; i < key.decoded.size(); ++i) {
    const double d = double(cfg.grid.ToFloat(key.decoded[i], int(i % 3))) - double(frame[i]);
    e += d * d;
  }
  return e;
}

// The correction layer of a GOF: float residuals for --lossless, or the
// corrections that bring every vertex within the --max-error bound. Updates
// the GOF's measured error to what the decoder will output.
static Status AddCorrections(const CodecContext& ctx, const GofBudget& budget, const float* frames,
                             const EncodedKey* next_key, EncodedGof* enc) {
  const CodecConfig& cfg = ctx.config;
  const GofData& g = enc->data;
  const size_t lanes = cfg.lanes();
  const uint32_t n = g.n;
  const bool lossless = cfg.target == TargetKind::kLossless;
  if (!lossless && budget.kind != GofBudget::kMaxError) return Status::Ok();
  ScopedBuffer scoped(ctx.buffers, size_t(n) * cfg.pitch());
  Buffer& rec = scoped.get();
  MCW_RETURN_IF_ERROR(
      ReconstructGof(ctx, g, next_key ? next_key->decoded.data() : nullptr, rec.data()));
  PackFrames(rec.data(), n, lanes, cfg.pitch());
  rec.resize(size_t(n) * lanes);
  const double E = budget.value;
  // Correction unit (grid steps): per-coordinate rounding to unit/2, plus the
  // float32 rounding of the output (half an ulp of the largest coordinate:
  // the grid can be finer than float far from the origin, as the round-trip
  // fuzzer found), keeps a vertex within sqrt(3) * (unit/2 * step + ulp/2)
  // <= 0.999 E.
  double half_ulp = 0;
  if (!lossless) {
    double largest = 0;
    for (size_t i = 0; i < size_t(n) * lanes; ++i)
      largest = std::max(largest, std::fabs(double(frames[i])));
    int ex = 0;
    std::frexp(largest + E, &ex);  // outputs lie within E of the frames, below 2^ex
    half_ulp = std::ldexp(1.0, ex - 25);
  }
  const double unit_real =
      lossless ? 0 : 2.0 * (0.999 * E / std::sqrt(3.0) - half_ulp) / cfg.grid.step;
  std::vector<float> out(rec.size());
  if (lossless || unit_real < 1) {
    // Below float resolution a bound can only be kept by the exact floats.
    enc->corrections = EncodeFloatResiduals(ctx.topo, cfg.grid, n, rec.data(), frames);
  } else {
    const int32_t unit = static_cast<int32_t>(std::min(unit_real, double(1 << 24)));
    std::vector<int32_t> corr(rec.size(), 0);
    bool any = false;
    for (size_t i = 0; i < rec.size(); i += 3) {
      double d2 = 0;
      for (int c = 0; c < 3; ++c) {
        const double d = double(cfg.grid.ToFloat(rec[i + c], c)) - double(frames[i + c]);
        d2 += d * d;
      }
      if (d2 <= E * E) continue;
      any = true;
      for (int c = 0; c < 3; ++c) {
        const double target = (double(frames[i + c]) - cfg.grid.origin[c]) / cfg.grid.step;
        corr[i + c] = static_cast<int32_t>(std::nearbyint((target - rec[i + c]) / unit));
      }
    }
    if (any) enc->corrections = EncodeMaxErrorCorrections(ctx.topo, n, corr.data(), unit);
  }
  if (enc->corrections.empty()) return Status::Ok();
  // Decode it as the decoder will, and check: the bound (or every bit) must hold.
  MCW_RETURN_IF_ERROR(ApplyCorrections(ctx.topo, cfg.grid, n, enc->corrections.data(),
                                       enc->corrections.size(), rec.data(), out.data()));
  double e = 0, m = 0;
  for (size_t i = 0; i < out.size(); i += 3) {
    double d2 = 0;
    for (int c = 0; c < 3; ++c) {
      const double d = double(out[i + c]) - double(frames[i + c]);
      d2 += d * d;
      if (lossless &&
          std::bit_cast<uint32_t>(out[i + c]) != std::bit_cast<uint32_t>(frames[i + c])) {
        return InternalError("lossless layer does not rebuild the input exactly");
      }
    }
    e += d2;
    m = std::max(m, d2);
  }
  if (!lossless && m > E * E) {
    char why[200];
    std::snprintf(why, sizeof why,
                  "max-error corrections miss the bound: %.9g > %.9g (grid step %.9g)",
                  std::sqrt(m), E, cfg.grid.step);
    return InternalError(why);
  }
  enc->error = e;
  enc->max_error2 = m;
  return Status::Ok();
}

std::vector<uint8_t> EncodedGof::Serialize() const {
  GofHeader h;
  h.flags = (data.boundary ? GofHeader::kBoundary : 0) |
            (!corrections.empty() ? GofHeader::kCorrections : 0) |
            (data.affine ? GofHeader::kAffine : 0);
  h.n = data.n;
  h.levels = data.layout.levels;
  h.clusters = data.clusters;
  h.disp_step = uint32_t(data.disp_step);
  h.key_step = uint32_t(data.key_step);
  h.blend_radius = data.blend_radius;
  h.affine_shift = data.affine_shift;
  h.steps = data.steps;
  h.key = key.data();
  h.key_size = key.size();
  h.labels = labels.data();
  h.labels_size = labels.size();
  h.disp = displacements.data();
  h.disp_size = displacements.size();
  h.coef = coefficients.data();
  h.coef_size = coefficients.size();
  h.corr = corrections.data();
  h.corr_size = corrections.size();
  return SerializeGofHeader(h);
}

namespace {

// Stage: the chosen variant adopted into `enc` (its clusters, displacements
// and their bytes; for an affine GOF the per-lane displacements the decoder
// will derive); returns its lifted coefficients.
StatusOr<Buffer> AdoptVariant(const CodecContext& ctx, const EncodedKey& key, Variant chosen,
                              EncodedGof* enc) {
  GofData& g = enc->data;
  g.label = std::move(chosen.label);
  g.clusters = chosen.clusters;
  g.disp_step = chosen.disp_step;
  g.disp = std::move(chosen.disp);
  g.affine = chosen.affine;
  g.blend_radius = chosen.blend_radius;
  g.affine_shift = chosen.affine_shift;
  g.affine_params = std::move(chosen.affine_params);
  if (g.affine) {  // the displacements as the decoder derives them, for the reconstruction
    g.lane_disp = GetBuffer(ctx.buffers, 0);
    MCW_RETURN_IF_ERROR(AffineLaneDisplacements(ctx, key.decoded.data(), &g));
  }
  enc->labels = std::move(chosen.labels_bytes);
  enc->displacements = std::move(chosen.disp_bytes);
  return std::move(chosen.coeff);
}

// Stage: the measured rate-distortion curve of every subband of the lifted
// coefficients C, in parallel.
StatusOr<std::vector<SubbandRd>> MeasureCurves(const CodecContext& ctx, const GofLayout& layout,
                                               const Buffer& C, double rms_grid, bool bits_budget,
                                               bool rdoq) {
  const size_t lanes = ctx.config.lanes(), pitch = ctx.config.pitch();
  std::vector<SubbandRd> rd(layout.subbands.size());
  FirstError errors;
  tbb::parallel_for(size_t(0), rd.size(), [&](size_t s) {
    rd[s] = MeasureRd(ctx, layout.subbands[s], C.data(), lanes, pitch, rms_grid, bits_budget, rdoq,
                      &errors);
  });
  MCW_RETURN_IF_ERROR(errors.status());
  return rd;
}

// Stage: rate control, the steps of every subband for the budget (not
// kExact): the R-D curves of C, then the closed loop on the measured error
// (kDistortion, kMaxError) or on the coded size (kBits), through the GOF's
// quantizer. enc: the GOF with its variant adopted.
StatusOr<std::vector<int32_t>> RateControl(const CodecContext& ctx, const float* frames,
                                           const EncodedKey& key, const EncodedGof& enc,
                                           const Buffer& C, const GofBudget& budget,
                                           double rms_grid, GofQuantizer& quantizer) {
  const CodecConfig& cfg = ctx.config;
  const GofData& g = enc.data;
  MCW_ASSIGN_OR_RETURN(const std::vector<SubbandRd> rd,
                       MeasureCurves(ctx, g.layout, C, rms_grid, budget.kind == GofBudget::kBits,
                                     budget.kind == GofBudget::kDistortion && ctx.config.rdoq));
  if (budget.kind == GofBudget::kBits) {
    // Closed loop on the actual coded size: keep the allocation that lands
    // nearest the budget, less the GOF's side information.
    const double side_bits = 8.0 * (enc.key.size() + enc.labels.size() + enc.displacements.size() +
                                    10 + 2 * g.layout.subbands.size());
    return StepsForBits(rd, budget.value - side_bits, quantizer);
  }
  // The main layer of a max-error GOF aims at an RMS error; the corrections
  // take care of the vertices beyond the bound. The key frame's error is
  // fixed before the allocation starts.
  const double target = budget.kind == GofBudget::kDistortion
                            ? budget.value
                            : budget.rms_hint * budget.rms_hint * double(g.n) * cfg.lanes();
  const double key_error = KeyFrameError(cfg, key, frames);
  return StepsForError(rd, target, key_error, cfg.grid.step * cfg.grid.step, quantizer,
                       TraceOn() ? PrintDistortionTry : nullptr);
}

}  // namespace

// The GOF coded with one prepared variant: the variant adopted, the steps
// chosen for the budget (rate control; all 1 for kExact), the coefficients
// quantized and coded, the error measured, the correction layer added.
// enc: the GOF's key frame and layout (enc.data's n, boundary, layout and
// key_step) set.
StatusOr<EncodedGof> CodeGofVariant(const CodecContext& ctx, const float* frames, uint32_t n,
                                    const EncodedKey& key, const EncodedKey* next_key,
                                    EncodedGof enc, Variant chosen, const GofBudget& budget,
                                    double rms_grid) {
  const CodecConfig& cfg = ctx.config;
  GofData& g = enc.data;
  MCW_RETURN_IF_ERROR(chosen.status);
  MCW_ASSIGN_OR_RETURN(Buffer C, AdoptVariant(ctx, key, std::move(chosen), &enc));
  const size_t S = g.layout.subbands.size();
  g.steps.assign(S, 1);
  // Every frame is written before it is read: the key frame here, the
  // others (each in one subband) whenever steps are chosen.
  g.coeff = GetBuffer(ctx.buffers, size_t(n) * cfg.pitch());
  std::copy(key.decoded.begin(), key.decoded.end(), g.coeff.begin());
  {
    // With EncodeOptions::rdoq, error targets quantize with RDOQ (rdoq.h):
    // the closed loop measures its error like any other.
    GofQuantizer quantizer(ctx, frames, next_key, C,
                           budget.kind == GofBudget::kDistortion && cfg.rdoq, &enc);
    std::vector<int32_t> steps(S, 1);
    if (budget.kind != GofBudget::kExact && S > 0) {
      MCW_ASSIGN_OR_RETURN(steps,
                           RateControl(ctx, frames, key, enc, C, budget, rms_grid, quantizer));
    }
    quantizer.Code(steps);  // unless the closed loop coded them last
    quantizer.Measure();
    MCW_RETURN_IF_ERROR(quantizer.status());  // the kernels' first failure in any step
  }
  MCW_RETURN_IF_ERROR(AddCorrections(ctx, budget, frames, next_key, &enc));
  // GOF buffers back to the pool.
  PutBuffer(ctx.buffers, std::move(C));
  PutBuffer(ctx.buffers, std::move(g.coeff));
  PutBuffer(ctx.buffers, std::move(g.lane_disp));
  return enc;
}

// Where the estimate is least reliable, on small meshes, and coding is
// cheap, every candidate variant of a GOF with a distortion target is
// coded and the smallest kept: a GOF of at most kTrialSamples coordinates
// (n x 3V) is coded in a few milliseconds, less than the affine search of
// the meshes above it costs (bench/README.md, "Encoder constants").
constexpr size_t kTrialSamples = size_t(1) << 17;
bool TrialCoded(const CodecConfig& cfg, uint32_t n, const GofBudget& budget) {
  return budget.kind == GofBudget::kDistortion && size_t(n) * cfg.lanes() <= kTrialSamples;
}

size_t CodedSize(const EncodedGof& e) {
  return e.labels.size() + e.displacements.size() + e.coefficients.size() + e.corrections.size();
}

// Each candidate coded (CodeGofVariant), in parallel; the smallest, the
// first of equal sizes.
StatusOr<EncodedGof> SmallestCoded(const CodecContext& ctx, const float* frames, uint32_t n,
                                   const EncodedKey& key, const EncodedKey* next_key,
                                   EncodedGof enc, std::vector<Variant> candidates,
                                   const GofBudget& budget, double rms_grid) {
  std::vector<StatusOr<EncodedGof>> coded(candidates.size(), StatusOr<EncodedGof>(EncodedGof()));
  tbb::parallel_for(size_t(0), candidates.size(), [&](size_t i) {
    coded[i] = CodeGofVariant(ctx, frames, n, key, next_key, enc, std::move(candidates[i]), budget,
                              rms_grid);
  });
  size_t best = 0;
  for (size_t i = 0; i < coded.size(); ++i) {
    MCW_RETURN_IF_ERROR(coded[i].status());
    if (CodedSize(*coded[i]) < CodedSize(*coded[best])) best = i;
  }
  if (TraceOn()) {
    for (size_t i = 0; i < coded.size(); ++i) {
      const GofData& d = coded[i]->data;
      std::fprintf(stderr, "  trial: %s %zu bytes%s\n",
                   d.affine         ? "affine"
                   : d.clusters > 1 ? "translation"
                                    : "off",
                   CodedSize(*coded[i]), i == best ? " (chosen)" : "");
    }
  }
  return std::move(coded[best]);
}

namespace {

// What every stage of a GOF's encode reads: the GOF's frames (n of them,
// plus the next key frame's where next_key is given), its key frames, its
// budget, and what the budget implies.
struct GofInputs {
  const CodecContext& ctx;
  const float* frames;
  uint32_t n;
  const EncodedKey& key;
  const EncodedKey* next_key;
  const GofBudget& budget;
  const EncodeOptions& options;
  GofLayout layout;
  std::vector<int32_t> B;  // the next key frame's grid ints (empty for none)
  double rms_grid = 0;     // the per-coordinate error aimed at, grid units
  int32_t disp_step = 1;
  bool trial = false;  // every candidate coded, the smallest kept (TrialCoded)
};

// Stage: the GOF's frames as grid ints, n frames pitch() apart (a variant
// takes them over and lifts them in place).
Buffer GridInts(const CodecContext& ctx, const float* frames, uint32_t n) {
  const CodecConfig& cfg = ctx.config;
  const size_t lanes = cfg.lanes(), pitch = cfg.pitch();
  Buffer X = GetBuffer(ctx.buffers, size_t(n) * pitch);
  tbb::parallel_for(uint32_t(0), n, [&](uint32_t t) {
    int32_t* xt = &X[size_t(t) * pitch];
    const float* ft = frames + size_t(t) * lanes;
    cfg.grid.ToInts(ft, xt, lanes);
    std::fill(xt + lanes, xt + pitch, 0);  // the padding, copied with X but never used
  });
  return X;
}

// Stage: the encoded GOF started (its frame count, layout and key frame,
// whose bytes it takes), and the inputs of the stages that follow.
GofInputs StartGof(const CodecContext& ctx, const float* frames, uint32_t n, EncodedKey& key,
                   const EncodedKey* next_key, const GofBudget& budget,
                   const EncodeOptions& options, EncodedGof* enc) {
  const CodecConfig& cfg = ctx.config;
  const size_t lanes = cfg.lanes();
  GofData& g = enc->data;
  g.n = n;
  g.boundary = next_key != nullptr;
  g.layout = MakeLayout(n, g.boundary, cfg.levels, cfg.scheme);
  g.key_step = key.step;
  enc->key = std::move(key.bytes);
  GofInputs in{ctx, frames, n, key, next_key, budget, options, g.layout, {}, 0, 1, false};
  if (g.boundary) {
    in.B.resize(lanes);
    cfg.grid.ToInts(frames + size_t(n) * lanes, in.B.data(), lanes);
  }
  const double step2 = cfg.grid.step * cfg.grid.step;
  in.rms_grid = budget.rms_hint / cfg.grid.step;
  if (budget.kind == GofBudget::kDistortion)
    in.rms_grid = std::sqrt(budget.value / (double(n) * lanes) / step2);
  in.disp_step = DisplacementStep(cfg, in.rms_grid);
  // Version 2, auto, a small GOF: every candidate is coded (TrialCoded).
  in.trial = cfg.format_version >= 2 && TrialCoded(cfg, n, budget);
  return in;
}

// Stage: the GOF's clusters refined (Ceres), where the options ask for it;
// the time it took into *seconds.
void RefineGofClusters(const CodecContext& ctx, const EncodeOptions& options, GofClusters* clusters,
                       double* seconds) {
  if (!options.refine_clusters) return;
  ClusterReport report;
  RefineClusters(ctx.topo, clusters->p0.data(), clusters->p1.data(), clusters->eps, &clusters->cl,
                 &report);
  *seconds = report.refine_seconds;
}

// Stage (--compensation auto): the plain and the translation variants,
// prepared at once (a file with fewer GOFs than threads still keeps the
// cores busy), and the translation's least-squares clusters.
struct AutoVariants {
  Variant plain, comp;
  GofClusters clusters;
};
AutoVariants PrepareAutoVariants(const GofInputs& in, Buffer X) {
  const CodecContext& ctx = in.ctx;
  AutoVariants a;
  Buffer Xc = GetBuffer(ctx.buffers, X.size());
  std::copy(X.begin(), X.end(), Xc.begin());
  tbb::parallel_invoke(
      [&] {
        a.plain =
            PrepareVariant(ctx, std::move(X), in.B, in.key, in.next_key, nullptr, in.disp_step);
      },
      [&] {
        a.clusters = ClusterGof(ctx, Xc, in.options);
        if (!a.clusters.status.ok()) {  // the kernels failed: CodeGofVariant returns it
          PutBuffer(ctx.buffers, std::move(Xc));
          a.comp.status = a.clusters.status;
          return;
        }
        a.comp = PrepareVariant(ctx, std::move(Xc), in.B, in.key, in.next_key, &a.clusters.cl,
                                in.disp_step);
      });
  return a;
}

// Stage (--compensation auto): compensation kept only if its estimated
// cost, side information included, is lower at the steps the target
// suggests. It is first judged with the least-squares clusters; only when
// that comes within kWorthRefining of the plain GOF are they refined
// (Ceres, about a tenth of the encoder's time) and judged again (why 1.2:
// bench/README.md, "Encoder constants"). Returns the variant chosen (moved
// out of `a`) and both estimates.
struct Judged {
  Variant chosen;
  double without = 0, with = 0;  // the plain and translation estimates
};
Judged JudgeTranslation(const GofInputs& in, AutoVariants* a, double* refine_seconds) {
  constexpr double kWorthRefining = 1.2;
  const CodecContext& ctx = in.ctx;
  const CodecConfig& cfg = ctx.config;
  const kernels::Kernels& k = ctx.kernels;
  const size_t lanes = cfg.lanes(), pitch = cfg.pitch();
  CoefficientCoder probe(ctx.topo, cfg.predictor, k), probe2(ctx.topo, cfg.predictor, k);
  Judged j;
  FirstError errors;  // a kernel failure in an estimate fails the chosen variant
  tbb::parallel_invoke(
      [&] {
        j.without = EstimateCost(k, probe, in.layout, a->plain, in.rms_grid, lanes, pitch, &errors);
      },
      [&] {
        j.with = EstimateCost(k, probe2, in.layout, a->comp, in.rms_grid, lanes, pitch, &errors);
      });
  if (!errors.failed() && in.options.refine_clusters && j.with < kWorthRefining * j.without) {
    RefineGofClusters(ctx, in.options, &a->clusters, refine_seconds);
    PutBuffer(ctx.buffers, std::move(a->comp.coeff));
    a->comp = PrepareVariant(ctx, GridInts(ctx, in.frames, in.n), in.B, in.key, in.next_key,
                             &a->clusters.cl, in.disp_step);
    j.with = EstimateCost(k, probe, in.layout, a->comp, in.rms_grid, lanes, pitch, &errors);
  }
  j.chosen = j.with < j.without || a->comp.clusters <= 1 ? std::move(a->comp) : std::move(a->plain);
  if (errors.failed()) j.chosen.status = errors.status();
  return j;
}

// Stage: the candidate variants of a GOF, prepared from its grid ints X:
// one, the variant to code, or (in.trial) several, to be coded and the
// smallest kept. With compensation auto: plain or translation (judged by
// estimate), then for version 2 files the affine variant too, kept if its
// estimate is lower still.
std::vector<Variant> CandidateVariants(const GofInputs& in, Buffer X, double* refine_seconds) {
  const CodecContext& ctx = in.ctx;
  const CodecConfig& cfg = ctx.config;
  std::vector<Variant> out;
  const bool try_comp = cfg.compensation != Compensation::kOff && in.n >= 2;
  if (!try_comp) {
    out.push_back(
        PrepareVariant(ctx, std::move(X), in.B, in.key, in.next_key, nullptr, in.disp_step));
    return out;
  }
  if (cfg.compensation == Compensation::kOn) {
    GofClusters clusters = ClusterGof(ctx, X, in.options);
    if (!clusters.status.ok()) {  // the kernels failed: CodeGofVariant returns it
      PutBuffer(ctx.buffers, std::move(X));
      out.emplace_back().status = clusters.status;
      return out;
    }
    RefineGofClusters(ctx, in.options, &clusters, refine_seconds);
    out.push_back(
        PrepareVariant(ctx, std::move(X), in.B, in.key, in.next_key, &clusters.cl, in.disp_step));
    return out;
  }
  if (cfg.compensation == Compensation::kAffine) {
    out.push_back(BestAffineVariant(ctx, X, in.B, in.key, in.next_key, in.disp_step, in.options,
                                    in.layout, in.rms_grid));
    PutBuffer(ctx.buffers, std::move(X));
    return out;
  }
  AutoVariants a = PrepareAutoVariants(in, std::move(X));
  if (a.comp.clusters <= 1 && !in.trial) {
    out.push_back(std::move(a.comp));
    PutBuffer(ctx.buffers, std::move(a.plain.coeff));
    return out;
  }
  const GofClusters unrefined = a.clusters;
  Judged j = JudgeTranslation(in, &a, refine_seconds);
  out.push_back(std::move(j.chosen));
  if (cfg.format_version >= 2) {
    double cost = 0;  // the affine variant's estimate, as EstimateCost gives it
    Buffer Xa = GridInts(ctx, in.frames, in.n);
    Variant affine = BestAffineVariant(ctx, Xa, in.B, in.key, in.next_key, in.disp_step, in.options,
                                       in.layout, in.rms_grid, &unrefined, &cost);
    PutBuffer(ctx.buffers, std::move(Xa));
    if (TraceOn())
      std::fprintf(stderr, "  auto: off %.0f translation %.0f affine %.0f bits\n", j.without,
                   j.with, cost);
    if (in.trial) {
      for (Variant* other : {&a.plain, &a.comp, &affine})
        if (!other->coeff.empty()) out.push_back(std::move(*other));
      return out;
    }
    if (cost < std::min(j.with, j.without)) {
      PutBuffer(ctx.buffers, std::move(out[0].coeff));
      out[0] = std::move(affine);
    } else {
      PutBuffer(ctx.buffers, std::move(affine.coeff));
    }
  }
  // The variant not chosen (the other is moved from).
  PutBuffer(ctx.buffers, std::move(a.plain.coeff));
  PutBuffer(ctx.buffers, std::move(a.comp.coeff));
  return out;
}

}  // namespace

StatusOr<EncodedGof> EncodeGof(const CodecContext& ctx, const float* frames, uint32_t n,
                               EncodedKey key, const EncodedKey* next_key, const GofBudget& budget,
                               const EncodeOptions& options) {
  EncodedGof enc;
  const GofInputs in = StartGof(ctx, frames, n, key, next_key, budget, options, &enc);
  std::vector<Variant> candidates =
      CandidateVariants(in, GridInts(ctx, frames, n), &enc.refine_seconds);
  if (candidates.size() > 1)
    return SmallestCoded(ctx, frames, n, key, next_key, std::move(enc), std::move(candidates),
                         budget, in.rms_grid);
  return CodeGofVariant(ctx, frames, n, key, next_key, std::move(enc), std::move(candidates[0]),
                        budget, in.rms_grid);
}

}  // namespace mcw
