# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# io: the sequence model, readers and writers of animation caches.
add_library(mcw_io
  alembic_archive.cc
  alembic_geom.cc
  alembic_write.cc
  file.cc
  gltf.cc
  gltf_compressed.cc
  gltf_write.cc
  mdd.cc
  obj.cc
  pc2.cc
  sequence.cc
  source_id.cc
  write.cc)
target_include_directories(mcw_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mcw_io PUBLIC mcw_base)
find_package(PkgConfig REQUIRED)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)
# glTF geometry compressed with KHR_draco_mesh_compression / EXT_meshopt_compression.
# TinyGLTF comes before draco: libdraco.so exports a tinygltf of its own
# (other struct layouts), and the first in the link order is the one bound.
find_package(draco REQUIRED)
find_package(meshoptimizer REQUIRED)
target_link_libraries(mcw_io PRIVATE TinyGLTF::TinyGLTF Eigen3::Eigen PkgConfig::XXHASH draco::draco
                      meshoptimizer::meshoptimizer)
