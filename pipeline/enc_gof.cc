// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Encoder side of a GOF: key frame, clustering, compensation, lifting,
// allocation, quantization and entropy coding (see gof.h for the data flow).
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
#include "pipeline/model/affine.h"
#include "pipeline/rate/allocate.h"
#include "pipeline/format/bytes.h"
#include "pipeline/format/gof_header.h"
#include "pipeline/model/cluster.h"
#include "pipeline/entropy/coefficients.h"
#include "pipeline/entropy/corrections.h"
#include "pipeline/gof.h"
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

// Rounding offset of the deadzone quantizer, in 1/16 of the step: plain
// rounding for the key frame and low band, a slight deadzone for the details
// (7/16, measured best of 4..8/16 on all six development sequences: with
// spatial prediction, a wider deadzone costs more error than it saves bits).
int32_t RoundingFor(const Subband& s, int32_t step) {
  const int64_t num = (s.key || s.low) ? 8 : 7;
  return static_cast<int32_t>(std::min<int64_t>(step - 1, (int64_t(step) * num) / 16));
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

// c and q: frames `pitch` apart.
Status QuantizeSubband(const kernels::Kernels& k, const Subband& s, int32_t step, const int32_t* c,
                       int32_t* q, size_t lanes, size_t pitch,
                       const std::vector<uint32_t>& positions) {
  const int32_t r = RoundingFor(s, step);
  for (uint32_t p : positions)
    MCW_RETURN_IF_ERROR(k.quantize(c + size_t(p) * pitch, q + size_t(p) * pitch, lanes, step, r));
  return Status::Ok();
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
  v.disp_bytes = EncodeDisplacements(units, nd, v.clusters);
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
    // The Ceres refinement (robust per-cluster motions, border vertices
    // reassigned): measured on horse-gallop at KG 0.5, 16x threshold, it
    // took the file from 1.73 to 1.49 bpvf.
    if (options.refine_clusters) RefineClusters(ctx.topo, base.p0.data(), base.p1.data(), eps, &cl);
    clusterings[i] = std::move(cl);
    models[i] = FitAffineModel(ctx, X, B, key, clusterings[i]);
    v[i] =
        PrepareAffineVariant(ctx, copy_of_x(), key, next_key, clusterings[i], models[i], disp_step);
    v_cost[i] = estimate(v[i]);
    if (std::getenv("MCW_DEBUG"))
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
        if (std::getenv("MCW_DEBUG"))
          std::fprintf(stderr, "  affine step x%d: %.0f bits\n", factor[i], w_cost[i]);
        return w_cost[i];
      },
      0);
  if (std::getenv("MCW_DEBUG"))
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

// What quantizing magnitudes a at `step` with rounding offset r does:
// k = floor((a + r) / step), error a - k * step. The quotient is taken in
// double, exact here: a + r < 2^31, so its rounding error stays below the
// 1 / step that separates it from the next integer.
//   dist   sum of squared errors;
//   proxy  an order-0 estimate of the bits of the k, in the coder's own
//          binarisation: the Elias-gamma class of each k (its bit length b,
//          0 for k = 0) at its empirical entropy, plus b - 1 bits below the
//          top bit and a sign per non-zero k. It ignores prediction and
//          contexts; MeasureRd scales it to the real coder (see there).
// Magnitudes are sampled up to 2^30 (lifted grid values stay far below it),
// so (a + r) / step < 2^31 and its quotient converts to int32: that keeps
// the error loop vectorizable on baseline x86-64.
constexpr uint32_t kMaxSampledMagnitude = 1u << 30;
struct QuantizationStats {
  double dist = 0;
  double proxy = 0;
};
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

// The ladder entries whose rates are priced with the real coder.
//
// With an error target the allocation picks steps between 0.8 and 6.5 est
// (see MeasureRd), so two anchors sit nearest 1.2 est and 4 est; the rates
// at the other steps come from the proxy, scaled by its ratio to the real
// rate at the anchors (log-linear in the step, extrapolated beyond them).
// Measured on the six development sequences at KG 0.5 and 0.1 against
// pricing every step: from 0.8 to 6.5 est the rates are off by 0.9 %
// (median) and 7 % (90th percentile); pricing every other step and
// interpolating, as before, was off by 0.7 % and 5 % at the unpriced steps
// for five times the pricing. File sizes at equal KG did not change
// (-0.07 % over 24 encodes of the six sequences at KG 0.1 to 1); three
// anchors (1, 2.5 and 6 est) did no better (-0.04 %).
//
// A size target only hints at the rms and its steps spread wider: every
// other entry is priced there, and the rates between are interpolated; so
// too on short ladders. `*proxy` tells which.
std::vector<bool> PricedSteps(const std::vector<int32_t>& ladder, double est, bool bits_budget,
                              bool* proxy) {
  std::vector<bool> priced(ladder.size(), false);
  *proxy = !(bits_budget || ladder.size() <= 6 || !(est > 0));
  if (!*proxy) {
    for (size_t i = 0; i < ladder.size(); ++i) priced[i] = i % 2 == 0 || i + 1 == ladder.size();
    return priced;
  }
  for (double f : {1.2, 4.0}) {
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

// Measured rate-distortion curve of one subband. Rates come from coding up to
// three samples spread over the subband with fresh models, scaled to all its
// samples; distortions (and the rate proxy) from a spread sample of up to 64K
// of its coefficients (quantization depends on |c| alone).
// A kernel failure is noted in *errors (the curve is then not usable).
SubbandRd MeasureRd(const CodecContext& ctx, const Subband& sb, const int32_t* C, size_t lanes,
                    size_t pitch, double rms_grid, bool bits_budget, FirstError* errors) {
  const kernels::Kernels& k = ctx.kernels;
  SubbandRd rd;
  rd.weight = sb.weight;
  const size_t m = sb.positions.size();
  const size_t picks = std::min<size_t>(3, m);
  // The picked samples, copied together: quantizing them touches 3 frames,
  // not the GOF.
  std::vector<int32_t> local(picks * pitch), scratch(picks * pitch);
  std::vector<uint32_t> local_pos(picks);
  for (size_t i = 0; i < picks; ++i) {
    const uint32_t p = sb.positions[picks == 1 ? 0 : (i * (m - 1)) / (picks - 1)];
    std::copy(C + size_t(p) * pitch, C + size_t(p) * pitch + lanes, local.begin() + i * pitch);
    local_pos[i] = uint32_t(i);
  }
  const double rate_scale = double(m) / double(picks);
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
  const uint32_t max_abs = std::max(uint32_t(hi), 0u - uint32_t(lo));
  std::vector<double> mags;
  mags.reserve(total / stride + 1);
  size_t first = 0;  // the first lane of the next row sampled
  for (uint32_t p : sb.positions) {
    const int32_t* row = C + size_t(p) * pitch;
    size_t i = first;
    for (; i < lanes; i += stride) {
      const uint32_t a = row[i] < 0 ? 0u - uint32_t(row[i]) : uint32_t(row[i]);
      mags.push_back(std::min(a, kMaxSampledMagnitude));
    }
    first = i - lanes;
  }
  const double dist_scale = double(total) / double(mags.size());
  const int32_t max_step =
      static_cast<int32_t>(std::min<int64_t>(int64_t(1) << 30, 2 * int64_t(max_abs) + 2));
  // The ladder of steps, around the high-rate estimate est = sqrt(12 / w) * rms.
  // With an error target the chosen step was between 0.8 and 6.5 est on all
  // six development sequences at KG 0.05..3 (or the step that zeroes the
  // whole subband): the ladder spans est / 2 to 16 est, plus that last step.
  // A size target only hints at the rms, so its ladder spans est / 32 up.
  const double est = std::sqrt(12.0 / sb.weight) * rms_grid;
  const int32_t min_step =
      rms_grid > 0
          ? static_cast<int32_t>(std::clamp(est / (bits_budget ? 32 : 2), 1.0, double(max_step)))
          : 1;
  const int32_t top_step =
      rms_grid > 0 && !bits_budget
          ? static_cast<int32_t>(std::clamp(est * 16, double(min_step), double(max_step)))
          : max_step;
  std::vector<int32_t> ladder = StepLadder(min_step, top_step);
  if (ladder.back() < max_step) ladder.push_back(max_step);  // the whole subband zeroed
  bool use_proxy = false;
  const std::vector<bool> price = PricedSteps(ladder, est, bits_budget, &use_proxy);
  CoefficientCoder coder(ctx.topo, ctx.config.predictor, k);
  std::vector<bool> priced;
  std::vector<double> proxy;
  for (size_t i = 0; i < ladder.size(); ++i) {
    const int32_t step = ladder[i];
    RdPoint pt;
    pt.step = step;
    // The picks are quantized at every step (cheap next to coding them): a
    // step that zeroes them all is priced (a flag per sample) and ends the
    // ladder, since coarser steps change nothing.
    if (!errors->Note(
            QuantizeSubband(k, sb, step, local.data(), scratch.data(), lanes, pitch, local_pos)))
      return rd;
    bool zero = true;
    for (size_t j = 0; j < picks; ++j) zero = zero && AllZero(scratch.data() + j * pitch, lanes);
    if (price[i] || zero) pt.bits = coder.EstimateBits(local_pos, scratch.data()) * rate_scale;
    if (!errors->Note(coder.status())) return rd;
    const QuantizationStats qs = Quantization(mags, RoundingFor(sb, step), step);
    pt.dist = qs.dist * dist_scale;
    rd.points.push_back(pt);
    priced.push_back(price[i] || zero);
    proxy.push_back(qs.proxy * dist_scale);
    if (zero) break;
  }
  // An unpriced last point (the ladder ended on it) takes its neighbour's rate.
  if (!priced.back())
    rd.points.back().bits = rd.points[rd.points.size() - 2].bits, priced.back() = true;
  const size_t P = rd.points.size();
  if (use_proxy) {
    // Ratios real / proxy at the anchors (the last, zeroing, step is not
    // one: the proxy knows nothing of the per-sample flags).
    std::vector<std::pair<double, double>> anchor;  // (log step, log ratio)
    for (size_t i = 0; i + 1 < P; ++i)
      if (priced[i] && proxy[i] > 0 && rd.points[i].bits > 0)
        anchor.push_back(
            {std::log(double(rd.points[i].step)), std::log(rd.points[i].bits / proxy[i])});
    if (!anchor.empty()) {
      for (size_t i = 0; i + 1 < P; ++i) {
        if (priced[i]) continue;
        const double x = std::log(double(rd.points[i].step));
        double log_ratio = anchor.front().second;
        if (anchor.size() > 1) {
          // The bracketing pair, or the nearest pair outside them.
          size_t a = 1;
          while (a + 1 < anchor.size() && x > anchor[a].first) ++a;
          const double t = (x - anchor[a - 1].first) / (anchor[a].first - anchor[a - 1].first);
          log_ratio = anchor[a - 1].second + (anchor[a].second - anchor[a - 1].second) * t;
        }
        const double ratio = std::exp(log_ratio);
        rd.points[i].bits = ratio * proxy[i];
        priced[i] = true;
      }
    }
  }
  // Whatever is left unpriced: log-linear interpolation between its priced neighbours.
  for (size_t i = 1; i + 1 < P; ++i) {
    if (priced[i]) continue;
    size_t lo_i = i - 1, hi_i = i + 1;
    while (!priced[hi_i]) ++hi_i;
    const double lo = rd.points[lo_i].bits, hi = rd.points[hi_i].bits;
    const double t = std::log(double(rd.points[i].step) / rd.points[lo_i].step) /
                     std::log(double(rd.points[hi_i].step) / rd.points[lo_i].step);
    rd.points[i].bits = lo > 0 && hi > 0 ? lo * std::pow(hi / lo, t) : lo + (hi - lo) * t;
  }
  return rd;
}

}  // namespace

int32_t KeyFrameStep(const CodecConfig& cfg, double rms_grid) {
  if (cfg.target == TargetKind::kLossless || !(rms_grid > 0)) return 1;
  const double w = KeyFrameWeight(cfg.gof_size, cfg.levels, cfg.scheme);
  // The high-rate rule assumes every subband at high rate; at the rates mcw
  // runs, most detail coefficients quantize to zero and err less than step^2/12,
  // so the rule over-weights the key frames: twice its step was the best of
  // 0.7..3x on all six development sequences at KG 0.1 and 0.5.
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

// Single-subband coarsenings tried after the closed loop (see there).
constexpr int kFillTries = 6;

// The GOF coded with one prepared variant: the steps chosen for the
// budget, the coefficients coded. enc: the GOF's key frame and layout
// (enc.data's n, boundary, layout and key_step) set.
StatusOr<EncodedGof> CodeGofVariant(const CodecContext& ctx, const float* frames, uint32_t n,
                                    const EncodedKey& key, const EncodedKey* next_key,
                                    EncodedGof enc, Variant chosen, const GofBudget& budget,
                                    double rms_grid) {
  const CodecConfig& cfg = ctx.config;
  const size_t lanes = cfg.lanes(), pitch = cfg.pitch();
  const kernels::Kernels& k = ctx.kernels;
  GofData& g = enc.data;
  const double step2 = cfg.grid.step * cfg.grid.step;
  MCW_RETURN_IF_ERROR(chosen.status);
  // The kernels' failures in the steps below, checked after each.
  FirstError kernel_errors;
  Buffer X;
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
  enc.labels = std::move(chosen.labels_bytes);
  enc.displacements = std::move(chosen.disp_bytes);
  X = std::move(chosen.coeff);
  const double side_bits = 8.0 * (enc.key.size() + enc.labels.size() + enc.displacements.size() +
                                  10 + 2 * g.layout.subbands.size());
  const Buffer& C = X;

  CoefficientCoder coder(ctx.topo, cfg.predictor, k);
  const std::vector<Subband>& subbands = g.layout.subbands;
  const size_t S = subbands.size();
  // Only the subbands' positions are quantized and coded (sample 0 is the key frame).
  ScopedBuffer q(ctx.buffers, size_t(n) * pitch);
  g.steps.assign(S, 1);
  // Every frame is written before it is read: the key frame here, the
  // others (each in one subband) whenever steps are chosen.
  g.coeff = GetBuffer(ctx.buffers, size_t(n) * pitch);
  std::copy(key.decoded.begin(), key.decoded.end(), g.coeff.begin());
  // GOF buffers back to the pool on every way out with a result.
  auto release = [&] {
    PutBuffer(ctx.buffers, std::move(X));
    PutBuffer(ctx.buffers, std::move(g.coeff));
    PutBuffer(ctx.buffers, std::move(g.lane_disp));
  };

  // Quantizing the GOF at a set of steps (into q, and dequantized into
  // g.coeff: what the decoder will have) and measuring the error of its
  // reconstruction go by lane ranges, in parallel (see LaneRanges): each
  // range is quantized, rebuilt and measured while it is in cache. Coding q
  // into enc.coefficients is a separate step, done only where the size is
  // needed. The error is the squared error (input units^2) of the decoded
  // GOF, exact, since both lifting ends are the decoder's own key frames;
  // partial sums are added in range order, the same whatever the threads.
  const std::vector<LaneRange> ranges = LaneRanges(cfg);
  MCW_ASSIGN_OR_RETURN(const ReconstructionPlan plan,
                       PlanReconstruction(ctx, g, g.boundary ? next_key->decoded.data() : nullptr));
  Pool<Buffer>
      range_buffers;  // a range's reconstruction (FramePitch(range) apart), one per range at work
  std::vector<double> lane_origin(
      ranges.empty() ? 0 : ranges[0].size());  // the grid origin of each lane of a range
  for (size_t j = 0; j < lane_origin.size(); ++j) lane_origin[j] = cfg.grid.origin[j % 3];
  std::vector<double> range_e(ranges.size()), range_m(ranges.size());
  bool quantized = false;
  std::vector<int32_t> coded_steps;     // the steps enc.coefficients holds
  std::vector<int32_t> measured_steps;  // the steps enc.error was measured at
  // With EncodeOptions::rdoq, error targets quantize with RDOQ (rdoq.h): the closed
  // loop below measures its error like any other.
  std::unique_ptr<RdoqQuantizer> rdoq;
  if (budget.kind == GofBudget::kDistortion && cfg.rdoq)
    rdoq = std::make_unique<RdoqQuantizer>(ctx.topo, cfg.predictor, k, subbands, C.data());
  // `steps`: quantize at them first (null: measure g.coeff as it is);
  // `rebuild`: rebuild and measure (else quantize only). Returns the error.
  auto quantize_and_measure = [&](const std::vector<int32_t>* steps, bool rebuild) {
    // Every subband position with its step and rounding: one batched call per range.
    std::vector<uint32_t> positions;
    std::vector<int32_t> frame_steps, frame_roundings;
    if (steps) {
      g.steps = *steps;
      quantized = true;
      for (size_t s = 0; s < S; ++s) {
        const int32_t step = (*steps)[s], rounding = RoundingFor(subbands[s], step);
        for (uint32_t p : subbands[s].positions) {
          positions.push_back(p);
          frame_steps.push_back(step);
          frame_roundings.push_back(rounding);
        }
      }
    }
    auto quantize_range = [&](const LaneRange& r) {
      kernel_errors.Note(k.quantize_frames(
          {r.size(), pitch, C.data() + r.begin, q.data() + r.begin, g.coeff.data() + r.begin,
           positions.size(), positions.data(), frame_steps.data(), frame_roundings.data()}));
    };
    // RDOQ goes by subband, over whole samples, before any range is rebuilt.
    if (steps && rdoq) {
      std::vector<int32_t> roundings(S);
      for (size_t s = 0; s < S; ++s) roundings[s] = RoundingFor(subbands[s], (*steps)[s]);
      kernel_errors.Note(rdoq->Quantize(*steps, roundings, q.data(), g.coeff.data()));
    }
    tbb::parallel_for(size_t(0), ranges.size(), [&](size_t i) {
      const LaneRange r = ranges[i];
      if (steps && !rdoq) quantize_range(r);
      if (!rebuild) return;
      const size_t rp = kernels::FramePitch(r.size());
      Buffer rec = GetBuffer(&range_buffers, size_t(n) * rp);
      if (!kernel_errors.Note(ReconstructLanes(ctx, g, plan, r, rec.data(), rp))) {
        PutBuffer(&range_buffers, std::move(rec));
        return;
      }
      // Per lane the decoded float (Grid::ToFloat) minus the input, squared,
      // in a loop that vectorizes (the axis of lane j is j % 3: ranges start
      // on whole vertices); then per vertex, for the sum and the largest.
      double es[4] = {0, 0, 0, 0}, ms[4] = {0, 0, 0, 0};
      std::vector<double> sq(r.size());
      const double gs = cfg.grid.step;
      for (uint32_t t = 0; t < n; ++t) {
        const int32_t* rt = &rec[size_t(t) * rp];
        const float* ft = frames + size_t(t) * lanes + r.begin;
        for (size_t j = 0; j < r.size(); ++j) {
          const double d =
              double(static_cast<float>(lane_origin[j] + double(rt[j]) * gs)) - double(ft[j]);
          sq[j] = d * d;
        }
        // Four partial sums and maxima: one chain through every vertex was a
        // twentieth of the encoder's time.
        size_t j = 0;
        for (; j + 12 <= r.size(); j += 12) {
          for (int u = 0; u < 4; ++u) {
            const double d2 = (sq[j + 3 * u] + sq[j + 3 * u + 1]) + sq[j + 3 * u + 2];
            es[u] += d2;
            ms[u] = ms[u] > d2 ? ms[u] : d2;
          }
        }
        for (; j < r.size(); j += 3) {
          const double d2 = (sq[j] + sq[j + 1]) + sq[j + 2];
          es[0] += d2;
          ms[0] = ms[0] > d2 ? ms[0] : d2;
        }
      }
      PutBuffer(&range_buffers, std::move(rec));
      range_e[i] = (es[0] + es[1]) + (es[2] + es[3]);
      range_m[i] = std::max(std::max(ms[0], ms[1]), std::max(ms[2], ms[3]));
    });
    if (!rebuild) return -1.0;
    double e = 0, m = 0;
    for (size_t i = 0; i < ranges.size(); ++i) {
      e += range_e[i];
      m = std::max(m, range_m[i]);
    }
    enc.error = e;
    enc.max_error2 = m;
    measured_steps = g.steps;
    return e;
  };
  auto code_with_steps = [&](const std::vector<int32_t>& steps) {
    if (!quantized || g.steps != steps) quantize_and_measure(&steps, false);
    enc.coefficients = coder.Encode(subbands, q.data());
    kernel_errors.Note(coder.status());
    coded_steps = steps;
  };
  // The error of what was coded last (measured only if it was not yet).
  auto measure = [&]() {
    if (measured_steps.empty() || measured_steps != g.steps) quantize_and_measure(nullptr, true);
  };

  if (budget.kind == GofBudget::kExact || S == 0) {
    code_with_steps(std::vector<int32_t>(S, 1));
    measure();
    MCW_RETURN_IF_ERROR(AddCorrections(ctx, budget, frames, next_key, &enc));
    MCW_RETURN_IF_ERROR(kernel_errors.status());
    release();
    return enc;
  }

  // Error of the key frame alone: fixed before the allocation starts.
  const double key_error = KeyFrameError(cfg, key, frames);

  // Measured rate-distortion curve of every subband, in parallel.
  std::vector<SubbandRd> rd(S);
  tbb::parallel_for(size_t(0), S, [&](size_t s) {
    rd[s] = MeasureRd(ctx, subbands[s], C.data(), lanes, pitch, rms_grid,
                      budget.kind == GofBudget::kBits, &kernel_errors);
  });
  MCW_RETURN_IF_ERROR(kernel_errors.status());
  auto steps_of = [&](const Allocation& a) {
    std::vector<int32_t> steps(S);
    for (size_t s = 0; s < S; ++s) steps[s] = rd[s].points[a.choice[s]].step;
    return steps;
  };

  if (budget.kind == GofBudget::kDistortion || budget.kind == GofBudget::kMaxError) {
    // The main layer of a max-error GOF aims at an RMS error; the corrections
    // take care of the vertices beyond the bound.
    const double target = budget.kind == GofBudget::kDistortion
                              ? budget.value
                              : budget.rms_hint * budget.rms_hint * double(n) * lanes;
    // Weighted coefficient error allowed (grid units^2) once the key frame's is spent.
    double allowed = std::max(0.0, target - key_error) / step2;
    // Closed loop: the weighted model error is close to, not equal to, the
    // measured one; re-allocate until the measured error sits just under the
    // budget, keeping the best allocation that meets it.
    // The allowances known to land under (lo) and over (hi) the budget
    // bracket the search: a proposal outside them is replaced by their
    // geometric mean, so two allocations on either side of the budget are
    // narrowed down instead of alternating. Allocations already measured
    // are not measured again.
    std::vector<int32_t> best_steps;
    double best_error = -1, lo = 0, hi = INFINITY;
    std::vector<std::pair<std::vector<int32_t>, double>> measured;
    for (int iter = 0, coded = 0; iter < 40 && coded < 12; ++iter) {
      std::vector<int32_t> steps = steps_of(AllocateMinRate(rd, allowed));
      double e = -1;
      for (const auto& [st, err] : measured)
        if (st == steps) e = err;
      if (e < 0) {
        e = quantize_and_measure(&steps, true);  // the error needs no entropy coding
        ++coded;
        measured.push_back({steps, e});
        if (std::getenv("MCW_DEBUG")) {
          std::fprintf(stderr, "  iter %d allowed %.4g budget %.4g key %.4g e %.4g steps", iter,
                       allowed * step2, target, key_error, e);
          for (int32_t st : steps) std::fprintf(stderr, " %d", st);
          std::fprintf(stderr, "\n");
        }
      }
      double next;
      if (e <= target) {
        if (e > best_error) {
          best_error = e;
          best_steps = steps;
        }
        if (e >= 0.98 * target) break;
        lo = std::max(lo, allowed);
        next = allowed * std::min(4.0, std::max(1.1, target / std::max(e, 1e-30)));
      } else {
        // Over: tighten in proportion, and at least by 10% so the discrete
        // curves cannot stall the search.
        hi = std::min(hi, allowed);
        next = allowed * std::min(0.9, 0.99 * target / e);
      }
      if (!(next > lo && next < hi)) next = lo > 0 ? std::sqrt(lo * hi) : 0.5 * hi;
      if (hi < INFINITY && lo > 0 && hi / lo < 1.001)
        break;  // the allocation jumps here: nothing in between
      allowed = next;
    }
    // The allocation moves in jumps (a whole subband a ladder step at a
    // time, often several at once), so the loop can end well under the
    // budget with nothing in between. Then single subbands are coarsened by
    // one step, the one saving the most bits per modelled error first, each
    // kept if the measured error stays under the budget.
    if (!best_steps.empty() && best_error < 0.98 * target) {
      std::vector<size_t> at(S, 0);
      for (size_t s = 0; s < S; ++s)
        while (at[s] + 1 < rd[s].points.size() && rd[s].points[at[s]].step != best_steps[s])
          ++at[s];
      std::vector<bool> blocked(S, false);
      for (int tries = 0; tries < kFillTries; ++tries) {
        size_t pick = S;
        double pick_ratio = 0;
        for (size_t s = 0; s < S; ++s) {
          if (blocked[s] || at[s] + 1 >= rd[s].points.size()) continue;
          const RdPoint &a = rd[s].points[at[s]], &b = rd[s].points[at[s] + 1];
          const double saved = a.bits - b.bits,
                       added = rd[s].weight * std::max(b.dist - a.dist, 1e-30);
          if (saved > 0 && saved / added > pick_ratio) {
            pick_ratio = saved / added;
            pick = s;
          }
        }
        if (pick == S) break;
        std::vector<int32_t> steps = best_steps;
        steps[pick] = rd[pick].points[at[pick] + 1].step;
        const double e = quantize_and_measure(&steps, true);
        if (e > target) {
          blocked[pick] = true;
          continue;
        }
        best_steps = steps;
        best_error = e;
        ++at[pick];
        if (e >= 0.98 * target) break;
      }
    }
    if (best_steps.empty()) {
      // Not reachable by allocation (the key frame alone is over): finest steps.
      for (size_t s = 0; s < S; ++s) best_steps.push_back(rd[s].points[0].step);
    }
    code_with_steps(best_steps);
  } else {
    // Closed loop on the actual coded size: keep the allocation that lands
    // nearest the budget.
    const double target = budget.value - side_bits;
    // The sizes of the allocations coded so far: a search that comes back to
    // one (two allocations either side of the budget, alternating) takes
    // its size from here instead of coding it again. It still counts as a
    // try, so the search and its result are what they were without this.
    double allowed = target, best_gap = INFINITY, last_actual = 0;
    std::vector<int32_t> best_steps, last_steps;
    std::vector<std::pair<std::vector<int32_t>, double>> sizes;
    for (int iter = 0, coded = 0; iter < 24 && coded < 8 && target > 0; ++iter) {
      std::vector<int32_t> steps = steps_of(AllocateMinDistortion(rd, std::max(0.0, allowed)));
      const double direction = last_steps.empty() ? 1.0 : (last_actual < target ? 1.1 : 0.9);
      if (steps == last_steps) {
        allowed *= direction;
        continue;
      }
      last_steps = steps;
      double actual = -1;
      for (const auto& [st, size] : sizes)
        if (st == steps) actual = size;
      if (actual < 0) {
        code_with_steps(steps);
        actual = 8.0 * enc.coefficients.size();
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
      for (size_t s = 0; s < S; ++s) best_steps.push_back(rd[s].points.back().step);
    }
    if (best_steps != coded_steps) code_with_steps(best_steps);
  }
  measure();
  MCW_RETURN_IF_ERROR(AddCorrections(ctx, budget, frames, next_key, &enc));
  MCW_RETURN_IF_ERROR(kernel_errors.status());
  release();
  return enc;
}

// Where the estimate is least reliable, on small meshes (measured on fox,
// 290 vertices: the estimate's choices cost 1.03x of version 1's), and
// coding is cheap, every candidate variant of a GOF with a distortion
// target is coded and the smallest kept: a GOF of at most kTrialSamples
// coordinates (n x 3V) is coded in a few milliseconds, less than the
// affine search of the meshes above it costs.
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
  if (std::getenv("MCW_DEBUG")) {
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

StatusOr<EncodedGof> EncodeGof(const CodecContext& ctx, const float* frames, uint32_t n,
                               EncodedKey key, const EncodedKey* next_key, const GofBudget& budget,
                               const EncodeOptions& options) {
  const CodecConfig& cfg = ctx.config;
  const size_t lanes = cfg.lanes(), pitch = cfg.pitch();
  const kernels::Kernels& k = ctx.kernels;
  EncodedGof enc;
  GofData& g = enc.data;
  g.n = n;
  g.boundary = next_key != nullptr;
  g.layout = MakeLayout(n, g.boundary, cfg.levels, cfg.scheme);
  g.key_step = key.step;
  enc.key = std::move(key.bytes);

  // Grid ints of the GOF's frames (a variant takes them over and lifts
  // them in place) and of the next key frame.
  auto grid_ints = [&] {
    Buffer X = GetBuffer(ctx.buffers, size_t(n) * pitch);
    tbb::parallel_for(uint32_t(0), n, [&](uint32_t t) {
      int32_t* xt = &X[size_t(t) * pitch];
      const float* ft = frames + size_t(t) * lanes;
      cfg.grid.ToInts(ft, xt, lanes);
      std::fill(xt + lanes, xt + pitch, 0);  // the padding, copied with X but never used
    });
    return X;
  };
  Buffer X = grid_ints();
  std::vector<int32_t> B;
  if (g.boundary) {
    B.resize(lanes);
    cfg.grid.ToInts(frames + size_t(n) * lanes, B.data(), lanes);
  }

  const double step2 = cfg.grid.step * cfg.grid.step;
  double rms_grid = budget.rms_hint / cfg.grid.step;
  if (budget.kind == GofBudget::kDistortion)
    rms_grid = std::sqrt(budget.value / (double(n) * lanes) / step2);
  const int32_t disp_step = DisplacementStep(cfg, rms_grid);

  // The GOF with and (where asked or worth trying) without compensation.
  // Both are prepared at once: a file with fewer GOFs than threads still
  // keeps the cores busy.
  Variant plain, comp, chosen;
  const bool try_comp = cfg.compensation != Compensation::kOff && n >= 2;
  // Version 2, auto, a small GOF: every candidate is coded (TrialCoded).
  const bool trial = cfg.format_version >= 2 && TrialCoded(cfg, n, budget);
  GofClusters clusters;
  auto refine = [&] {
    if (!options.refine_clusters) return;
    ClusterReport report;
    RefineClusters(ctx.topo, clusters.p0.data(), clusters.p1.data(), clusters.eps, &clusters.cl,
                   &report);
    enc.refine_seconds = report.refine_seconds;
  };
  if (try_comp && cfg.compensation == Compensation::kOn) {
    clusters = ClusterGof(ctx, X, options);
    MCW_RETURN_IF_ERROR(clusters.status);
    refine();
    comp = PrepareVariant(ctx, std::move(X), B, key, next_key, &clusters.cl, disp_step);
  } else if (try_comp && cfg.compensation == Compensation::kAffine) {
    comp = BestAffineVariant(ctx, X, B, key, next_key, disp_step, options, g.layout, rms_grid);
    PutBuffer(ctx.buffers, std::move(X));
  } else if (try_comp) {
    Buffer Xc = GetBuffer(ctx.buffers, X.size());
    std::copy(X.begin(), X.end(), Xc.begin());
    tbb::parallel_invoke(
        [&] { plain = PrepareVariant(ctx, std::move(X), B, key, next_key, nullptr, disp_step); },
        [&] {
          clusters = ClusterGof(ctx, Xc, options);
          if (clusters.status.ok())
            comp = PrepareVariant(ctx, std::move(Xc), B, key, next_key, &clusters.cl, disp_step);
          else
            comp.status = clusters.status;
        });
    MCW_RETURN_IF_ERROR(plain.status);
    MCW_RETURN_IF_ERROR(comp.status);
  } else {
    plain = PrepareVariant(ctx, std::move(X), B, key, next_key, nullptr, disp_step);
  }
  if (!try_comp) {
    chosen = std::move(plain);
  } else if (cfg.compensation == Compensation::kOn || cfg.compensation == Compensation::kAffine ||
             (comp.clusters <= 1 && !trial)) {
    chosen = std::move(comp);
  } else {
    // Auto: keep compensation only if its estimated cost, side information
    // included, is lower at the steps the target suggests. It is first
    // judged with the least-squares clusters; only when that comes within
    // kWorthRefining of the plain GOF are they refined (Ceres, about a
    // tenth of the encoder's time) and judged again. Over 319 GOFs (six
    // sequences; KG 0.5 and 0.1, GOF 64, 16, 8, bpvf 2) the refined
    // clusters won 69 times, each time with least-squares ones at most
    // 1.149 x plain; 139 GOFs were above 1.2, samba's and horse's all.
    constexpr double kWorthRefining = 1.2;
    CoefficientCoder probe(ctx.topo, cfg.predictor, k), probe2(ctx.topo, cfg.predictor, k);
    double without = 0, with = 0;
    FirstError estimate_errors;
    tbb::parallel_invoke(
        [&] {
          without =
              EstimateCost(k, probe, g.layout, plain, rms_grid, lanes, pitch, &estimate_errors);
        },
        [&] {
          with = EstimateCost(k, probe2, g.layout, comp, rms_grid, lanes, pitch, &estimate_errors);
        });
    MCW_RETURN_IF_ERROR(estimate_errors.status());
    const GofClusters unrefined = clusters;
    if (options.refine_clusters && with < kWorthRefining * without) {
      refine();
      PutBuffer(ctx.buffers, std::move(comp.coeff));
      comp = PrepareVariant(ctx, grid_ints(), B, key, next_key, &clusters.cl, disp_step);
      with = EstimateCost(k, probe, g.layout, comp, rms_grid, lanes, pitch, &estimate_errors);
      MCW_RETURN_IF_ERROR(estimate_errors.status());
    }
    chosen = with < without || comp.clusters <= 1 ? std::move(comp) : std::move(plain);
    // Version 2 files: the affine variant too, kept if its estimate is lower still.
    if (cfg.format_version >= 2) {
      double a = 0;  // its estimate, as EstimateCost gives it
      Buffer Xa = grid_ints();
      Variant affine = BestAffineVariant(ctx, Xa, B, key, next_key, disp_step, options, g.layout,
                                         rms_grid, &unrefined, &a);
      PutBuffer(ctx.buffers, std::move(Xa));
      MCW_RETURN_IF_ERROR(affine.status);
      if (std::getenv("MCW_DEBUG"))
        std::fprintf(stderr, "  auto: off %.0f translation %.0f affine %.0f bits\n", without, with,
                     a);
      if (trial) {
        std::vector<Variant> candidates;
        candidates.push_back(std::move(chosen));
        for (Variant* other : {&plain, &comp, &affine})
          if (!other->coeff.empty()) candidates.push_back(std::move(*other));
        return SmallestCoded(ctx, frames, n, key, next_key, std::move(enc), std::move(candidates),
                             budget, rms_grid);
      }
      if (a < std::min(with, without)) {
        PutBuffer(ctx.buffers, std::move(chosen.coeff));
        chosen = std::move(affine);
      } else {
        PutBuffer(ctx.buffers, std::move(affine.coeff));
      }
    }
  }
  PutBuffer(ctx.buffers,
            std::move(plain.coeff));  // the variant not chosen (the other is moved from)
  PutBuffer(ctx.buffers, std::move(comp.coeff));
  return CodeGofVariant(ctx, frames, n, key, next_key, std::move(enc), std::move(chosen), budget,
                        rms_grid);
}

}  // namespace mcw
