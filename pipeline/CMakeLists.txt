# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# pipeline: the codec (clustering, compensation, lifting, allocation, entropy
# coding, container) over io and kernels.
add_library(mcw_pipeline
  model/affine.cc
  rate/allocate.cc
  rate/closed_loop.cc
  rate/rd_curve.cc
  entropy/attributes.cc
  model/cluster.cc
  entropy/coefficients.cc
  entropy/connectivity.cc
  entropy/corrections.cc
  format/container.cc
  format/crc32c.cc
  dec_gof.cc
  decoder.cc
  enc_gof.cc
  enc_graph.cc
  enc_options.cc
  enc_plan.cc
  enc_planned_gof.cc
  rate/enc_rate.cc
  enc_writer.cc
  encoder.cc
  gof.cc
  gof_quantizer.cc
  format/gof_header.cc
  model/grid.cc
  memory.cc
  metrics.cc
  rate/rdoq.cc
  names.cc
  entropy/side_info.cc
  format/source_metadata.cc
  model/topology.cc
  model/transform.cc
  version.cc)
target_include_directories(mcw_pipeline PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mcw_pipeline PUBLIC mcw_io mcw_kernels PRIVATE Eigen3::Eigen TBB::tbb ${CMAKE_DL_LIBS})

# The encoder's one use of Ceres (model/refiner.h), a module that the codec
# loads on the first encode refining clusters: a decode loads neither Ceres
# nor glog, SuiteSparse, LAPACK or BLAS. Built beside libmcw.so (lib/), where
# the loader looks first; programs linking the static libraries (the tests)
# find it at its place in the build tree.
add_library(mcw_ceres MODULE model/refine_ceres.cc)
target_include_directories(mcw_ceres PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(mcw_ceres PRIVATE Ceres::ceres)
target_link_options(mcw_ceres PRIVATE -Wl,--exclude-libs,ALL -Wl,--no-undefined)
set_target_properties(mcw_ceres PROPERTIES
  PREFIX lib
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
add_dependencies(mcw_pipeline mcw_ceres)
set_source_files_properties(model/cluster.cc PROPERTIES
  COMPILE_DEFINITIONS MCW_REFINER_BUILD_PATH="${CMAKE_BINARY_DIR}/lib/libmcw_ceres.so")
set_source_files_properties(version.cc PROPERTIES COMPILE_DEFINITIONS MCW_VERSION_STRING="${PROJECT_VERSION}")
