// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The interface between the codec and libmcw_ceres.so, the module that
// holds the encoder's one use of Ceres (the robust refinement of a
// cluster's affine motion). The codec loads it on the first encode that
// refines clusters (LoadRefiner in cluster.h), so a program that only
// decodes never loads Ceres' libraries.
#pragma once

#include <cstddef>
#include <cstdint>

// The module's file name, and the C symbol it exports; the number is the
// version of this interface (a module of another version is not loaded).
#define MCW_REFINER_MODULE "libmcw_ceres.so"
#define MCW_REFINER_SYMBOL mcw_ceres_refine_affine_v1
#define MCW_REFINER_SYMBOL_NAME "mcw_ceres_refine_affine_v1"

// Minimises 1/2 sum_j rho(||M h0_j - p1_j||^2) over the 12 entries of M
// (row-major 3 x 4, as mcw::Affine), rho the Cauchy loss of scale `scale`,
// over the n points idx[0..n) of p0 / p1 (x y z each), from `init`. Writes
// the solution to `out` and returns 1 when Ceres calls it usable; otherwise
// returns 0 (`out` then holds no meaningful value).
extern "C" {
using McwRefineAffineFn = int (*)(const double* p0, const double* p1, const uint32_t* idx, size_t n,
                                  const double* init, double scale, double* out);
}
