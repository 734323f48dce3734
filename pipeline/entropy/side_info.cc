// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
#include "pipeline/entropy/side_info.h"

#include <algorithm>
#include <string>

#include "pipeline/entropy/range_coder.h"

namespace mcw {

using entropy::BitModel;
using entropy::kDecodes;
using entropy::RangeDecoder;
using entropy::RangeEncoder;
using entropy::SIntModel;
using entropy::UIntModel;

namespace {

// The most common label among v's traversed neighbours (ties: the one seen
// first), and whether they all agree. UINT32_MAX when v has none.
uint32_t PredictLabel(const Topology& topo, const std::vector<uint32_t>& label, uint32_t v,
                      bool* unanimous) {
  const uint32_t b = topo.prior_offsets[v], e = topo.prior_offsets[v + 1];
  *unanimous = true;
  if (b == e) return UINT32_MAX;
  uint32_t best = label[topo.prior[b]], best_count = 0;
  for (uint32_t i = b; i < e; ++i) {
    const uint32_t l = label[topo.prior[i]];
    if (l != label[topo.prior[b]]) *unanimous = false;
    uint32_t count = 0;
    for (uint32_t j = b; j < e; ++j) count += label[topo.prior[j]] == l;
    if (count > best_count) {
      best = l;
      best_count = count;
    }
  }
  return best;
}

struct LabelModels {
  BitModel same[3];  // context: no neighbour / unanimous / mixed
  BitModel fresh[3];
  UIntModel explicit_label;
};

// The label syntax, one definition for both directions (range_coder.h):
// label holds topo.V labels, read when encoding and written when decoding
// (all zero on entry). Per vertex in traversal order: "the predicted
// label" (when a traversed neighbour has one), else "the next new
// cluster", else the label explicitly. Decoding checks the canonical
// numbering and the cluster count.
template <class Coder, class Labels>
Status CodeLabels(Coder& rc, const Topology& topo, uint32_t clusters, Labels& label) {
  LabelModels m;
  uint32_t next = 0;
  for (uint32_t v : topo.order) {
    bool unanimous = false;
    const uint32_t pred = PredictLabel(topo, label, v, &unanimous);
    const int ctx = pred == UINT32_MAX ? 0 : (unanimous ? 1 : 2);
    const uint32_t in = label[v];  // decoding: 0, ignored
    uint32_t l;
    if (pred != UINT32_MAX && !rc.Code(m.same[ctx], in != pred)) {
      l = pred;
    } else if (!rc.Code(m.fresh[ctx], in != next)) {
      l = next++;
    } else {
      l = m.explicit_label.Code(rc, in);
      if constexpr (kDecodes<Coder>)
        if (l >= next) return CorruptError("cluster label out of order");
    }
    if constexpr (kDecodes<Coder>) {
      if (l >= clusters) return CorruptError("cluster label out of range");
      label[v] = l;
    }
  }
  if constexpr (kDecodes<Coder>)
    if (next != clusters) return CorruptError("cluster count does not match the labels");
  return Status::Ok();
}

// The displacement syntax, one definition for both directions: disp holds
// frames x clusters x 3 values, read when encoding and written when
// decoding. Per cluster and axis along time, the residual to the
// second-order prediction 2 d_{t-1} - d_{t-2} (d_{-1} = 0: the key frame).
// Both directions hold the same bounds: a displacement within
// [INT32_MIN / 2, INT32_MAX / 2], a residual within (INT32_MIN, INT32_MAX].
// The encoder refuses a value beyond them (kInvalidArgument) rather than
// write a stream that decodes to other values.
template <class Coder, class Values>
Status CodeDisplacements(Coder& rc, uint32_t frames, uint32_t clusters, Values& disp) {
  SIntModel first[3], rest[3];
  for (uint32_t c = 0; c < clusters; ++c) {
    for (int a = 0; a < 3; ++a) {
      int64_t d1 = 0, d2 = 0;  // d_{t-1}, d_{t-2}
      for (uint32_t t = 0; t < frames; ++t) {
        const size_t i = (size_t(t) * clusters + c) * 3 + a;
        const int64_t pred = t == 0 ? 0 : 2 * d1 - d2;
        int64_t d = disp[i], r_in = 0;
        if constexpr (!kDecodes<Coder>) {
          r_in = d - pred;
          if (d < INT32_MIN / 2 || d > INT32_MAX / 2 || r_in <= INT32_MIN || r_in > INT32_MAX)
            return InvalidArgumentError("displacement " + std::to_string(d) + " (frame " +
                                        std::to_string(t) + ", cluster " + std::to_string(c) +
                                        ") is beyond the format's range");
        }
        const int32_t r = (t == 0 ? first[a] : rest[a]).Code(rc, static_cast<int32_t>(r_in));
        if constexpr (kDecodes<Coder>) {
          d = pred + r;
          if (d < INT32_MIN / 2 || d > INT32_MAX / 2)
            return CorruptError("displacement out of range");
          disp[i] = static_cast<int32_t>(d);
        }
        d2 = d1;
        d1 = d;
      }
    }
  }
  return Status::Ok();
}

}  // namespace

std::vector<uint8_t> EncodeLabels(const Topology& topo, const std::vector<uint32_t>& label,
                                  uint32_t clusters) {
  if (clusters <= 1) return {};
  RangeEncoder rc;
  CodeLabels(rc, topo, clusters, label).IgnoreError();  // encoding checks nothing
  return rc.Finish();
}

Status DecodeLabels(const Topology& topo, const uint8_t* data, size_t size, uint32_t clusters,
                    std::vector<uint32_t>* label) {
  label->assign(topo.V, 0);
  if (clusters <= 1) return Status::Ok();
  RangeDecoder rd(data, size);
  MCW_RETURN_IF_ERROR(CodeLabels(rd, topo, clusters, *label));
  if (rd.overrun() > 4) return CorruptError("label stream ends early");
  return Status::Ok();
}

StatusOr<std::vector<uint8_t>> EncodeDisplacements(const std::vector<int32_t>& disp,
                                                   uint32_t frames, uint32_t clusters) {
  RangeEncoder rc;
  MCW_RETURN_IF_ERROR(CodeDisplacements(rc, frames, clusters, disp));
  return rc.Finish();
}

Status DecodeDisplacements(const uint8_t* data, size_t size, uint32_t frames, uint32_t clusters,
                           std::vector<int32_t>* disp) {
  disp->assign(size_t(frames) * clusters * 3, 0);
  RangeDecoder rd(data, size);
  MCW_RETURN_IF_ERROR(CodeDisplacements(rd, frames, clusters, *disp));
  if (rd.overrun() > 4) return CorruptError("displacement stream ends early");
  return Status::Ok();
}

}  // namespace mcw
