// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Decoder side of a GOF: parses a chunk payload, decodes labels,
// displacements and coefficients, and dequantizes. Every field is checked
// before it sizes anything.
#include <algorithm>
#include <cstring>

#include "pipeline/model/affine.h"
#include "pipeline/format/bytes.h"
#include "pipeline/entropy/coefficients.h"
#include "pipeline/gof.h"
#include "pipeline/format/gof_header.h"
#include "pipeline/entropy/side_info.h"

namespace mcw {
namespace {

// The affine section (6.8): the parameters, each translation within
// -2^30 .. 2^30 grid units once scaled, and the per-lane displacements they
// give (g's labels, clusters and steps already set, g->coeff[0] the key frame).
Status DecodeAffineDisplacements(const CodecContext& ctx, const uint8_t* data, size_t size,
                                 uint32_t nd, GofData* g) {
  MCW_RETURN_IF_ERROR(DecodeAffineParams(data, size, nd, g->clusters, &g->affine_params));
  for (size_t i = 0; i < g->affine_params.size(); ++i) {
    if (i % kAffineParams < 9) continue;
    const int64_t b = int64_t(g->affine_params[i]) * g->disp_step;
    if (b < -(int64_t(1) << 30) || b > (int64_t(1) << 30))
      return CorruptError("affine translation out of range");
  }
  return AffineLaneDisplacements(ctx, g->coeff.data(), g);
}

// The key frame: one sample of quantized values, dequantized with its step.
Status DecodeKey(const CodecContext& ctx, const GofHeader& h, int32_t* out) {
  const size_t lanes = ctx.config.lanes();
  Subband ks;
  ks.key = true;
  ks.positions = {0};
  std::vector<int32_t> q(lanes);
  CoefficientCoder coder(ctx.topo, ctx.config.predictor, ctx.kernels);
  MCW_RETURN_IF_ERROR(coder.Decode({ks}, h.key, h.key_size, q.data()));
  return ctx.kernels.dequantize(q.data(), out, lanes, static_cast<int32_t>(h.key_step));
}

// Zeroes the subbands' samples past their decoded prefixes (counts, see
// SamplesNeeded): the inverse lifting reads every sample, and what it makes
// of these is never used, but it reads defined values.
void ClearUnread(const GofLayout& layout, const std::vector<uint32_t>& counts, size_t pitch,
                 int32_t* coeff) {
  for (size_t i = 0; i < layout.subbands.size(); ++i) {
    const std::vector<uint32_t>& positions = layout.subbands[i].positions;
    for (size_t k = counts[i]; k < positions.size(); ++k)
      std::memset(coeff + size_t(positions[k]) * pitch, 0, pitch * sizeof(int32_t));
  }
}

}  // namespace

Status AffineLaneDisplacements(const CodecContext& ctx, const int32_t* key, GofData* g) {
  const size_t lanes = ctx.config.lanes();
  const uint32_t nd = g->n - 1 + (g->boundary ? 1 : 0);
  const BlendSetup setup = MakeBlendSetup(ctx.topo, g->label, g->clusters, g->blend_radius, key);
  g->lane_disp.resize(size_t(nd) * lanes);
  for (uint32_t t = 0; t < nd; ++t) {
    if (!BlendedDisplacement(setup, &g->affine_params[size_t(t) * g->clusters * kAffineParams],
                             g->disp_step, g->affine_shift, &g->lane_disp[size_t(t) * lanes])) {
      return CorruptError("affine displacement out of range");
    }
  }
  return Status::Ok();
}

Status ParseGofSizes(const uint8_t* payload, size_t size, ParsedGof* out, uint32_t* clusters,
                     uint32_t* levels) {
  GofHeader h;
  MCW_RETURN_IF_ERROR(ParseGofHeader(payload, size, &h));
  out->key_bytes = h.key_size;
  out->label_bytes = h.labels_size;
  out->disp_bytes = h.disp_size;
  out->coef_bytes = h.coef_size;
  out->corrections_size = h.corr_size;
  *clusters = static_cast<uint32_t>(h.clusters);
  *levels = static_cast<uint32_t>(h.levels);
  return Status::Ok();
}

Status DecodeGof(const CodecContext& ctx, uint32_t expected_n, bool expected_boundary,
                 const uint8_t* payload, size_t size, const int32_t* decoded_key, ParsedGof* out,
                 uint32_t first, uint32_t end) {
  const CodecConfig& cfg = ctx.config;
  GofHeader h;
  MCW_RETURN_IF_ERROR(ParseGofHeader(payload, size, &h));
  if (h.n != expected_n) return CorruptError("GOF frame count disagrees with the file header");
  if (bool(h.flags & GofHeader::kBoundary) != expected_boundary)
    return CorruptError("GOF boundary flag disagrees with its position");
  if (h.levels != EffectiveLevels(expected_n, cfg.levels))
    return CorruptError("GOF level count disagrees with the header");
  if (h.clusters > cfg.vertices) return CorruptError("more clusters than vertices");
  if ((h.flags & GofHeader::kAffine) && cfg.format_version < 2)
    return CorruptError("affine GOF in a format version 1 file");
  GofData& g = out->data;
  g.n = expected_n;
  g.boundary = expected_boundary;
  g.layout = MakeLayout(g.n, g.boundary, cfg.levels, cfg.scheme);
  if (h.steps.size() != g.layout.subbands.size())
    return CorruptError("GOF step count disagrees with its layout");
  g.clusters = static_cast<uint32_t>(h.clusters);
  g.disp_step = static_cast<int32_t>(h.disp_step);
  g.key_step = static_cast<int32_t>(h.key_step);
  g.steps = h.steps;
  const size_t lanes = cfg.lanes(), pitch = cfg.pitch();
  // Every position is overwritten below (key frame, then each subband):
  // resize only, so a reused GofData costs no clearing.
  g.coeff.resize(size_t(g.n) * pitch);
  if (decoded_key) {
    std::memcpy(g.coeff.data(), decoded_key, lanes * sizeof(int32_t));
  } else {
    MCW_RETURN_IF_ERROR(DecodeKey(ctx, h, g.coeff.data()));
  }
  MCW_RETURN_IF_ERROR(DecodeLabels(ctx.topo, h.labels, h.labels_size, g.clusters, &g.label));
  const uint32_t nd = g.n - 1 + (g.boundary ? 1 : 0);
  g.affine = (h.flags & GofHeader::kAffine) != 0;
  g.blend_radius = static_cast<uint32_t>(h.blend_radius);
  g.affine_shift = static_cast<uint32_t>(h.affine_shift);
  if (g.affine) {
    g.disp.clear();
    MCW_RETURN_IF_ERROR(DecodeAffineDisplacements(ctx, h.disp, h.disp_size, nd, &g));
  } else {
    std::vector<int32_t> units;
    MCW_RETURN_IF_ERROR(DecodeDisplacements(h.disp, h.disp_size, nd, g.clusters, &units));
    g.disp.resize(units.size());
    for (size_t i = 0; i < units.size(); ++i) {
      const int64_t d = int64_t(units[i]) * g.disp_step;
      if (d < -(int64_t(1) << 30) || d > (int64_t(1) << 30))
        return CorruptError("displacement out of range");
      g.disp[i] = static_cast<int32_t>(d);
    }
    g.affine_params.clear();
    g.lane_disp.clear();
  }
  // Dequantized as each sample is decoded, straight into the coefficients:
  // no GOF-sized buffer of quantized values to write and read back.
  const bool partial = (first > 0 || end < g.n) && h.corr_size == 0;
  const std::vector<uint32_t> counts =
      partial ? SamplesNeeded(g.layout, first, std::min(end, g.n)) : std::vector<uint32_t>();
  CoefficientCoder coder(ctx.topo, cfg.predictor, ctx.kernels);
  MCW_RETURN_IF_ERROR(coder.Decode(g.layout.subbands, h.coef, h.coef_size, g.coeff.data(),
                                   g.steps.data(), partial ? counts.data() : nullptr));
  if (partial) ClearUnread(g.layout, counts, pitch, g.coeff.data());
  out->corrections.assign(h.corr, h.corr + h.corr_size);
  out->corrections_size = h.corr_size;
  out->key_bytes = h.key_size;
  out->label_bytes = h.labels_size;
  out->disp_bytes = h.disp_size;
  out->coef_bytes = h.coef_size;
  return Status::Ok();
}

void GridToFloats(const Grid& grid, const int32_t* q, float* out, size_t lanes) {
  // Six lanes at a time (two vertices): a whole number of vertices and of
  // 2- or 4-wide double vectors, so the origins form constant vectors. The
  // same double operations as ToFloat (no contraction: -ffp-contract=off).
  const double o[6] = {grid.origin[0], grid.origin[1], grid.origin[2],
                       grid.origin[0], grid.origin[1], grid.origin[2]};
  const double step = grid.step;
  size_t i = 0;
  for (; i + 6 <= lanes; i += 6)
    for (size_t j = 0; j < 6; ++j) out[i + j] = static_cast<float>(o[j] + double(q[i + j]) * step);
  for (; i < lanes; ++i) out[i] = grid.ToFloat(q[i], int(i % 3));
}

Status DecodeGofKeyFrame(const CodecContext& ctx, const uint8_t* payload, size_t size,
                         int32_t* out) {
  GofHeader h;
  MCW_RETURN_IF_ERROR(ParseGofHeader(payload, size, &h));
  return DecodeKey(ctx, h, out);
}

}  // namespace mcw
