# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# pipeline: the codec (clustering, compensation, lifting, allocation, entropy
# coding, container) over io and kernels.
add_library(mcw_pipeline
  affine.cc
  allocate.cc
  attributes.cc
  cluster.cc
  coefficients.cc
  connectivity.cc
  corrections.cc
  container.cc
  crc32c.cc
  dec_gof.cc
  decoder.cc
  enc_gof.cc
  enc_graph.cc
  enc_options.cc
  enc_plan.cc
  enc_planned_gof.cc
  enc_rate.cc
  enc_writer.cc
  encoder.cc
  gof.cc
  gof_header.cc
  grid.cc
  memory.cc
  metrics.cc
  rdoq.cc
  names.cc
  side_info.cc
  source_metadata.cc
  topology.cc
  transform.cc
  version.cc)
target_include_directories(mcw_pipeline PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mcw_pipeline PUBLIC mcw_io mcw_kernels PRIVATE Ceres::ceres Eigen3::Eigen TBB::tbb)
set_source_files_properties(version.cc PROPERTIES COMPILE_DEFINITIONS MCW_VERSION_STRING="${PROJECT_VERSION}")
