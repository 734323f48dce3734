# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# Built by tests/release/install_test.sh against an installed mcw, as a
# studio's own tool would be: -DCMAKE_PREFIX_PATH=PREFIX.
cmake_minimum_required(VERSION 3.16)
project(mcw_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(mcw 0.1 REQUIRED)
add_executable(mcw_consumer consumer.cc)
target_link_libraries(mcw_consumer PRIVATE mcw::mcw)
