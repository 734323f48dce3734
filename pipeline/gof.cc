#include "pipeline/gof.h"

#include <cstring>

namespace mcw {

void ReconstructGof(const CodecContext& ctx, const GofData& gof, const int32_t* next_key, int32_t* out) {
  const size_t lanes = ctx.config.lanes(), pitch = ctx.config.pitch();
  const uint32_t V = ctx.config.vertices;
  std::memcpy(out, gof.coeff.data(), size_t(gof.n) * pitch * sizeof(int32_t));
  const std::vector<int32_t> lane_index = kernels::LaneIndex(gof.label.data(), V);
  std::vector<int32_t> boundary;
  if (gof.boundary && next_key) {
    boundary.assign(next_key, next_key + lanes);
    // The boundary was compensated with d_n onto this GOF's key frame.
    const int32_t* dn = gof.disp.data() + size_t(gof.n - 1) * gof.clusters * 3;
    ctx.kernels.apply_displacement(boundary.data(), lane_index.data(), dn, lanes, -1);
  }
  InverseTransform(ctx.kernels, gof.layout, out, lanes, pitch, boundary.empty() ? nullptr : boundary.data());
  for (uint32_t t = 1; t < gof.n; ++t) {
    const int32_t* dt = gof.disp.data() + size_t(t - 1) * gof.clusters * 3;
    ctx.kernels.apply_displacement(out + size_t(t) * pitch, lane_index.data(), dt, lanes, +1);
  }
}

void PackFrames(int32_t* data, uint32_t n, size_t lanes, size_t pitch) {
  // Frame t moves down from t * pitch to t * lanes (<=): in increasing t, a
  // move never overwrites a frame still to be moved.
  for (uint32_t t = 1; t < n; ++t) std::memmove(data + size_t(t) * lanes, data + size_t(t) * pitch, lanes * sizeof(int32_t));
}

}  // namespace mcw
