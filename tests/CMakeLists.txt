# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# Tests mirror the source folders. Every test binary is registered with ctest
# through gtest_discover_tests, so `ctest` lists each case.
include(GoogleTest)

function(mcw_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main mcw_io)
  target_compile_definitions(${name} PRIVATE
    MCW_TEST_DATA_DIR="${MCW_DATA_DIR}"
    MCW_TEST_SAMPLE_DIR="${PROJECT_SOURCE_DIR}/tests/data"
    MCW_BINARY="$<TARGET_FILE:mcw>")
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

mcw_test(io_test
  io/pc2_mdd_test.cc
  io/obj_test.cc
  io/gltf_test.cc
  io/bad_input_test.cc
  io/file_test.cc
  io/stream_test.cc
  io/gltf_compressed_test.cc
  io/gltf_write_test.cc
  io/alembic_test.cc)
find_package(draco REQUIRED)
find_package(meshoptimizer REQUIRED)
# libdraco.so carries a tinygltf of its own (its glTF tools), with other
# struct layouts: tinygltf must come first in the link so that its symbols
# are libtinygltf's (io/CMakeLists.txt links them in that order too).
target_link_libraries(io_test PRIVATE TinyGLTF::TinyGLTF draco::draco meshoptimizer::meshoptimizer)

mcw_test(cli_test cli/batch_test.cc cli/codec_cli_test.cc cli/convert_test.cc cli/output_test.cc cli/damage_test.cc cli/input_test.cc
  cli/metadata_cli_test.cc cli/gltf_cli_test.cc)
target_link_libraries(cli_test PRIVATE mcw_pipeline)
add_dependencies(cli_test mcw)

mcw_test(kernels_test kernels/kernels_test.cc kernels/backends_test.cc)
target_link_libraries(kernels_test PRIVATE mcw_kernels)

mcw_test(pipeline_test
  pipeline/affine_test.cc
  pipeline/allocate_test.cc
  pipeline/attributes_test.cc
  pipeline/backends_codec_test.cc
  pipeline/cluster_test.cc
  pipeline/codec_test.cc
  pipeline/entropy_test.cc
  pipeline/gof_header_test.cc
  pipeline/golden_test.cc
  pipeline/grid_test.cc
  pipeline/hostile_test.cc
  pipeline/metadata_test.cc
  pipeline/parallel_test.cc
  pipeline/reconstruct_test.cc
  pipeline/side_info_test.cc
  pipeline/syntax_test.cc
  pipeline/targets_test.cc
  pipeline/random_access_test.cc
  pipeline/rdoq_test.cc)
target_link_libraries(pipeline_test PRIVATE mcw_pipeline)
target_compile_definitions(pipeline_test PRIVATE MCW_PROJECT_VERSION="${PROJECT_VERSION}"
  MCW_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

mcw_test(service_test service/mcwd_test.cc service/mcwd_safety_test.cc)
target_link_libraries(service_test PRIVATE mcw_pipeline)
target_compile_definitions(service_test PRIVATE MCWD_BINARY="$<TARGET_FILE:mcwd>"
  MCW_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/service/deploy")
add_dependencies(service_test mcwd)
# mcwd killed (strace-injected SIGKILL) at every rename / unlink of each
# multi-part path, then restarted: prints the table of trials (77 skips
# without strace).
add_test(NAME McwdKillTrials COMMAND ${PROJECT_SOURCE_DIR}/tests/service/kill_trials.sh $<TARGET_FILE:mcwd>
  ${PROJECT_SOURCE_DIR}/tests/data ${MCW_DATA_DIR})
set_tests_properties(McwdKillTrials PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)

# mcwd's settings (mcwd.toml and the command line), apart from the daemon tests.
mcw_test(service_config_test service/config_test.cc)
target_compile_definitions(service_config_test PRIVATE MCWD_BINARY="$<TARGET_FILE:mcwd>"
  MCW_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/service/deploy")
add_dependencies(service_config_test mcwd)

# Every JSON output of mcw and mcwd against the names and types of docs/json.md.
add_test(NAME cli.json_names
  COMMAND ${PROJECT_SOURCE_DIR}/tests/cli/json_names_test.py $<TARGET_FILE:mcw> $<TARGET_FILE:mcwd>
          ${PROJECT_SOURCE_DIR}/tests/data ${PROJECT_SOURCE_DIR}/docs/json.md)
set_tests_properties(cli.json_names PROPERTIES TIMEOUT 300)

# The progress lines of encode, decode and batch, on a pseudo-terminal.
add_test(NAME cli.progress
  COMMAND ${PROJECT_SOURCE_DIR}/tests/cli/progress_test.py $<TARGET_FILE:mcw> ${PROJECT_SOURCE_DIR}/tests/data)
set_tests_properties(cli.progress PROPERTIES TIMEOUT 300)

# Release: the licence headers, and the installed tree (programs, libmcw.so.0,
# headers, CMake and pkg-config packages, a program built against them).
add_test(NAME release.spdx_headers COMMAND ${PROJECT_SOURCE_DIR}/tests/release/spdx_check.sh ${PROJECT_SOURCE_DIR})
# The C++ sources are as .clang-format lays them out (clang-format is one of
# the packages scripts/lib/common.sh installs).
find_program(MCW_CLANG_FORMAT NAMES clang-format-14 clang-format REQUIRED)
add_test(NAME release.clang_format
  COMMAND ${PROJECT_SOURCE_DIR}/tests/release/format_check.sh ${PROJECT_SOURCE_DIR} ${MCW_CLANG_FORMAT})
# (With the Python module built, the installed module is imported from P too.)
if(MCW_PYTHON_MODULE)
  set(_installed_python ${MCW_PYTHON_INSTALL_DIR} ${MCW_PYTHON_EXECUTABLE})
else()
  set(_installed_python - -)
endif()
add_test(NAME release.install_tree
  COMMAND ${PROJECT_SOURCE_DIR}/tests/release/install_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${PROJECT_VERSION}
          ${MCW_SANITIZE} ${_installed_python})
set_tests_properties(release.install_tree PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)

# Deploy files: the Kubernetes Job checked against its rules, and the Slurm
# array script run on a one-node cluster the test starts (root only; 77 skips).
add_test(NAME deploy.k8s_indexed_job
  COMMAND ${PROJECT_SOURCE_DIR}/tests/deploy/k8s_job_test.py ${PROJECT_SOURCE_DIR}/service/deploy/k8s-indexed-job.yaml)
add_test(NAME deploy.slurm_array
  COMMAND ${PROJECT_SOURCE_DIR}/tests/deploy/slurm_test.sh $<TARGET_FILE:mcw> ${PROJECT_SOURCE_DIR})
set_tests_properties(deploy.k8s_indexed_job deploy.slurm_array PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

# The `mcw` Python module (python/) run by the Python it was built for, with
# its numpy; when pybind11, the headers or numpy are missing, configure says
# the module is skipped and there is no such test.
if(MCW_PYTHON_MODULE)
  add_test(NAME python.module
    COMMAND ${MCW_PYTHON_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/python/mcw_test.py ${PROJECT_SOURCE_DIR}/tests/data
            ${PROJECT_SOURCE_DIR}/docs/json.md)
  set_tests_properties(python.module PROPERTIES ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python" TIMEOUT 600)
endif()

# A second decoder written from docs/format.md alone, checked against tests/golden.
add_subdirectory(spec_decoder)
