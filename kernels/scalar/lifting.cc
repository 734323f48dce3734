// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Scalar reference of the scan-based integer lifting transform (the formulas
// are in kernels.h, the index logic in lifting_plan.h):
//   predict (odd k):  d_k = x_{2k+1} - P(E_k, E_{k+1}, E_{k-1}, E_{k+2});
//   update (own even j, j >= 1 when the first sample is fixed):
//                     s_j = E_j + ((D_{j-1} + D_j + 2) >> 2).
// The inverse runs the same steps backwards with the signs flipped.
#include "kernels/lifting_plan.h"
#include "kernels/scalar/scalar.h"

namespace mcw::kernels::scalar {
namespace {

inline int32_t Wrap(uint32_t u) { return static_cast<int32_t>(u); }

struct Level {
  const LiftArgs& a;
  LevelPlan plan;
  explicit Level(const LiftArgs& args) : a(args), plan(args.n, args.boundary != nullptr) {}
  int32_t* sample(size_t j) const { return a.base + j * a.step * a.frame_pitch(); }
  const int32_t* at(size_t index) const { return index == plan.n ? a.boundary : sample(index); }
};

void Predict(const Level& L, int sign) {
  for (size_t k = 0; k < L.plan.h; ++k) {
    int32_t* d = L.sample(L.plan.Odd(k));
    const int32_t* a = L.at(L.plan.Even(k));
    const int32_t* b = L.at(L.plan.Even(k + 1));
    if (L.a.scheme == Scheme::k42) {
      const int32_t* c = L.at(L.plan.Even(static_cast<ptrdiff_t>(k) - 1));
      const int32_t* e = L.at(L.plan.Even(k + 2));
      for (size_t i = 0; i < L.a.lanes; ++i) {
        uint32_t s =
            9u * (uint32_t(a[i]) + uint32_t(b[i])) - (uint32_t(c[i]) + uint32_t(e[i])) + 8u;
        uint32_t p = uint32_t(Wrap(s) >> 4);
        d[i] = sign > 0 ? Wrap(uint32_t(d[i]) - p) : Wrap(uint32_t(d[i]) + p);
      }
    } else {
      for (size_t i = 0; i < L.a.lanes; ++i) {
        uint32_t p = uint32_t(Wrap(uint32_t(a[i]) + uint32_t(b[i]) + 1u) >> 1);
        d[i] = sign > 0 ? Wrap(uint32_t(d[i]) - p) : Wrap(uint32_t(d[i]) + p);
      }
    }
  }
}

void Update(const Level& L, int sign) {
  if (L.a.scheme == Scheme::k20 || L.plan.h == 0) return;
  for (size_t j = L.plan.FirstUpdated(L.a.fixed_first); j < L.plan.m; ++j) {
    int32_t* s = L.sample(2 * j);
    const int32_t* dl = L.sample(L.plan.Detail(static_cast<ptrdiff_t>(j) - 1));
    const int32_t* dr = L.sample(L.plan.Detail(static_cast<ptrdiff_t>(j)));
    for (size_t i = 0; i < L.a.lanes; ++i) {
      uint32_t u = uint32_t(Wrap(uint32_t(dl[i]) + uint32_t(dr[i]) + 2u) >> 2);
      s[i] = sign > 0 ? Wrap(uint32_t(s[i]) + u) : Wrap(uint32_t(s[i]) - u);
    }
  }
}

}  // namespace

void LiftForward(const LiftArgs& a) {
  if (a.n < 2) return;
  Level L(a);
  Predict(L, +1);
  Update(L, +1);
}

void LiftInverse(const LiftArgs& a) {
  if (a.n < 2) return;
  Level L(a);
  Update(L, -1);
  Predict(L, -1);
}

}  // namespace mcw::kernels::scalar
