# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# kernels: the codec's hot loops, in three backends that give the same bits:
# the scalar reference, Highway SIMD (dynamic dispatch) and OpenCL (PoCL here).
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/opencl/kernels.cl MCW_KERNELS_CL)
configure_file(opencl/kernels_cl.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/kernels/opencl/kernels_cl.h @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS opencl/kernels.cl)

add_library(mcw_kernels
  kernels.cc
  highway/kernels_hwy.cc
  opencl/opencl.cc
  scalar/affine.cc
  scalar/elementwise.cc
  scalar/lifting.cc)
target_include_directories(mcw_kernels PUBLIC ${PROJECT_SOURCE_DIR} PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(mcw_kernels PUBLIC mcw_base hwy::hwy OpenCL::OpenCL)
# Bit-exact doubles across backends: no fused multiply-add contraction.
target_compile_options(mcw_kernels PRIVATE -ffp-contract=off)
# The scalar reference stays scalar: without this the compiler vectorizes its
# simplest loops itself, and it would no longer be the baseline the SIMD and
# OpenCL backends are measured against (bench/README.md).
set_source_files_properties(scalar/affine.cc scalar/elementwise.cc scalar/lifting.cc
  PROPERTIES COMPILE_OPTIONS "-fno-tree-vectorize;-fno-tree-slp-vectorize")
