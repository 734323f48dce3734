# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# bench: measurements behind bench/README.md (run them with scripts/bench).
add_executable(mcw_bench mcw_bench.cc)
target_link_libraries(mcw_bench PRIVATE mcw_pipeline mcw_io)
set_target_properties(mcw_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)

find_package(benchmark REQUIRED)
add_executable(kernels_bench kernels_bench.cc)
target_link_libraries(kernels_bench PRIVATE mcw_kernels benchmark::benchmark)
target_include_directories(kernels_bench PRIVATE ${PROJECT_SOURCE_DIR})
set_target_properties(kernels_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)

# The baselines (Draco, meshoptimizer, zstd) are only needed by scripts/bench;
# scripts/lib/common.sh installs them, and a build without them says so.
find_package(draco QUIET)
find_package(meshoptimizer QUIET)
find_package(zstd QUIET)
if(draco_FOUND AND meshoptimizer_FOUND AND zstd_FOUND)
  add_executable(mcw_baselines baselines.cc)
  target_link_libraries(mcw_baselines PRIVATE mcw_io draco::draco meshoptimizer::meshoptimizer zstd::libzstd_shared
                        Eigen3::Eigen)
  set_target_properties(mcw_baselines PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
  message(STATUS "bench: mcw_baselines (Draco, meshoptimizer, zstd) will be built")
else()
  message(STATUS "bench: mcw_baselines NOT built: needs Debian's libdraco-dev, libmeshoptimizer-dev and "
                 "libzstd-dev (scripts/lib/common.sh installs them); scripts/bench cannot compare without it")
endif()
