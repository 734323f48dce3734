# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# io: the sequence model, readers and writers of animation caches, Status.
add_library(mcw_io
  alembic_archive.cc
  alembic_geom.cc
  alembic_write.cc
  file.cc
  gltf.cc
  mdd.cc
  obj.cc
  pc2.cc
  sequence.cc
  source_id.cc
  status.cc
  write.cc)
target_include_directories(mcw_io PUBLIC ${PROJECT_SOURCE_DIR})
find_package(PkgConfig REQUIRED)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)
target_link_libraries(mcw_io PRIVATE TinyGLTF::TinyGLTF Eigen3::Eigen PkgConfig::XXHASH)
