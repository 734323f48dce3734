// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The Ceres solve behind RefineAffineRobust, built as its own loadable
// module (libmcw_ceres.so) so that only an encode loads Ceres and the
// libraries it pulls in (glog, SuiteSparse, LAPACK, BLAS): a decode, mcw
// info or --version never does. The one symbol it exports is the C
// function below (see refiner.h for the contract and cluster.cc for the
// loader).
#include <ceres/ceres.h>

#include <cstddef>
#include <cstdint>

#include "pipeline/model/refiner.h"

namespace {

struct AffineResidual {
  AffineResidual(const double* p0, const double* p1) : p0_(p0), p1_(p1) {}
  template <typename T>
  bool operator()(const T* const m, T* residual) const {
    for (int r = 0; r < 3; ++r) {
      residual[r] =
          m[4 * r] * p0_[0] + m[4 * r + 1] * p0_[1] + m[4 * r + 2] * p0_[2] + m[4 * r + 3] - p1_[r];
    }
    return true;
  }
  static ceres::CostFunction* Create(const double* p0, const double* p1) {
    return new ceres::AutoDiffCostFunction<AffineResidual, 3, 12>(new AffineResidual(p0, p1));
  }
  const double* p0_;
  const double* p1_;
};

}  // namespace

extern "C" __attribute__((visibility("default"))) int MCW_REFINER_SYMBOL(
    const double* p0, const double* p1, const uint32_t* idx, size_t n, const double* init,
    double scale, double* out) {
  for (int i = 0; i < 12; ++i) out[i] = init[i];
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  ceres::LossFunction* loss = new ceres::CauchyLoss(scale);
  for (size_t i = 0; i < n; ++i) {
    problem.AddResidualBlock(
        AffineResidual::Create(p0 + 3 * size_t(idx[i]), p1 + 3 * size_t(idx[i])), loss, out);
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 25;
  so.num_threads = 1;  // clusters are already solved in parallel with other GOFs
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  return summary.IsSolutionUsable() ? 1 : 0;
}
