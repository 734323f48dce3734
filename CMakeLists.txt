# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# mcw: compression of animated mesh sequences (see README.md).
cmake_minimum_required(VERSION 3.25)
project(mcw VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# The codec is also installed as a shared library (release/CMakeLists.txt),
# built from the same objects as the static libraries the tests link.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
include(GNUInstallDirs)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MCW_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MCW_WERROR "Treat warnings as errors" OFF)
option(MCW_BUILD_TESTS "Build the tests" ON)
option(MCW_FUZZ "Build the libFuzzer targets (needs clang; see scripts/fuzz)" OFF)
option(MCW_PYTHON "Build the Python module (python/) when pybind11, the Python headers and numpy are found" ON)

add_compile_options(-Wall -Wextra)
# Floating point must not depend on the compiler's contraction choices.
add_compile_options(-ffp-contract=off)
# Calls inside the shared library stay direct (no interposition through the
# PLT): the position-independent build costs the static one nothing.
add_compile_options(-fno-semantic-interposition)
if(MCW_WERROR)
  add_compile_options(-Werror)
endif()
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  # GCC 12 reports false -Wrestrict warnings inside std::string's own
  # concatenation code (GCC PR 105329); nothing in mcw can fix those.
  add_compile_options(-Wno-restrict)
endif()
if(MCW_SANITIZE)
  # -fno-sanitize=vptr: oneTBB's flow graph (a prebuilt Debian library) hands
  # task objects across its library boundary in a way UBSan's vptr check
  # reports as a bad downcast; every other UBSan check stays on.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize=vptr -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined -fno-sanitize=vptr)
endif()
if(MCW_FUZZ)
  # Coverage instrumentation everywhere; the fuzz binaries add libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  # The usual convention: checksums are not enforced, so mutations reach the parsers.
  add_compile_definitions(FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION)
  add_link_options(-fsanitize=address,undefined)
endif()

# Data for tests and benchmarks: ../shared/data beside the checkout.
set(MCW_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Folder of real animation caches")
get_filename_component(MCW_DATA_DIR "${MCW_DATA_DIR}" ABSOLUTE)

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(TinyGLTF REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Ceres REQUIRED)
find_package(TBB REQUIRED)
find_package(hwy REQUIRED)
find_package(OpenCL REQUIRED)

# Programs land in build/ itself: build/mcw, build/mcwd.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

add_subdirectory(base)
add_subdirectory(io)
add_subdirectory(kernels)
add_subdirectory(pipeline)
add_subdirectory(service)
add_subdirectory(bench)
# The `mcw` Python module, over libmcw.so (configure says whether it is
# built); before release/, whose .deb recommends what the module needs.
add_subdirectory(python)
# libmcw.so, headers, CMake and pkg-config packages, man pages, systemd
# files, and the .deb (cpack).
add_subdirectory(release)

if(MCW_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(MCW_BUILD_TESTS OR MCW_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
