// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
#include "pipeline/entropy/side_info.h"

#include <algorithm>

#include "pipeline/entropy/range_coder.h"

namespace mcw {

using entropy::BitModel;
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

}  // namespace

std::vector<uint8_t> EncodeLabels(const Topology& topo, const std::vector<uint32_t>& label,
                                  uint32_t clusters) {
  RangeEncoder rc;
  if (clusters <= 1) return {};
  LabelModels m;
  uint32_t next = 0;
  for (uint32_t v : topo.order) {
    bool unanimous = false;
    const uint32_t pred = PredictLabel(topo, label, v, &unanimous);
    const int ctx = pred == UINT32_MAX ? 0 : (unanimous ? 1 : 2);
    const uint32_t l = label[v];
    if (pred != UINT32_MAX) {
      rc.Encode(m.same[ctx], l != pred);
      if (l == pred) continue;
    }
    rc.Encode(m.fresh[ctx], l != next);
    if (l == next) {
      ++next;
      continue;
    }
    m.explicit_label.Encode(rc, l);
  }
  return rc.Finish();
}

Status DecodeLabels(const Topology& topo, const uint8_t* data, size_t size, uint32_t clusters,
                    std::vector<uint32_t>* label) {
  label->assign(topo.V, 0);
  if (clusters <= 1) return Status::Ok();
  RangeDecoder rd(data, size);
  LabelModels m;
  uint32_t next = 0;
  for (uint32_t v : topo.order) {
    bool unanimous = false;
    const uint32_t pred = PredictLabel(topo, *label, v, &unanimous);
    const int ctx = pred == UINT32_MAX ? 0 : (unanimous ? 1 : 2);
    if (pred != UINT32_MAX && !rd.Decode(m.same[ctx])) {
      (*label)[v] = pred;
      continue;
    }
    uint32_t l;
    if (!rd.Decode(m.fresh[ctx])) {
      l = next++;
    } else {
      l = m.explicit_label.Decode(rd);
      if (l >= next) return CorruptError("cluster label out of order");
    }
    if (l >= clusters) return CorruptError("cluster label out of range");
    (*label)[v] = l;
  }
  if (next != clusters) return CorruptError("cluster count does not match the labels");
  if (rd.overrun() > 4) return CorruptError("label stream ends early");
  return Status::Ok();
}

std::vector<uint8_t> EncodeDisplacements(const std::vector<int32_t>& disp, uint32_t frames,
                                         uint32_t clusters) {
  RangeEncoder rc;
  SIntModel first[3], rest[3];
  for (uint32_t c = 0; c < clusters; ++c) {
    for (int a = 0; a < 3; ++a) {
      int64_t d1 = 0, d2 = 0;  // d_{t-1}, d_{t-2}; d_{-1} = 0 is the key frame
      for (uint32_t t = 0; t < frames; ++t) {
        const int64_t d = disp[(size_t(t) * clusters + c) * 3 + a];
        const int64_t pred = t == 0 ? 0 : 2 * d1 - d2;
        const int64_t r = d - pred;
        (t == 0 ? first[a] : rest[a])
            .Encode(rc, static_cast<int32_t>(std::clamp<int64_t>(r, INT32_MIN + 1, INT32_MAX)));
        d2 = d1;
        d1 = d;
      }
    }
  }
  return rc.Finish();
}

Status DecodeDisplacements(const uint8_t* data, size_t size, uint32_t frames, uint32_t clusters,
                           std::vector<int32_t>* disp) {
  disp->assign(size_t(frames) * clusters * 3, 0);
  RangeDecoder rd(data, size);
  SIntModel first[3], rest[3];
  for (uint32_t c = 0; c < clusters; ++c) {
    for (int a = 0; a < 3; ++a) {
      int64_t d1 = 0, d2 = 0;
      for (uint32_t t = 0; t < frames; ++t) {
        const int64_t pred = t == 0 ? 0 : 2 * d1 - d2;
        const int64_t d = pred + (t == 0 ? first[a] : rest[a]).Decode(rd);
        if (d < INT32_MIN / 2 || d > INT32_MAX / 2)
          return CorruptError("displacement out of range");
        (*disp)[(size_t(t) * clusters + c) * 3 + a] = static_cast<int32_t>(d);
        d2 = d1;
        d1 = d;
      }
    }
  }
  if (rd.overrun() > 4) return CorruptError("displacement stream ends early");
  return Status::Ok();
}

}  // namespace mcw
