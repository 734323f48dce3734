# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# service: the programs people run, mcw (the CLI) and mcwd (the archiving daemon).
add_executable(mcw
  cli/batch.cc
  cli/codec_args.cc
  cli/convert.cc
  cli/decode.cc
  cli/encode.cc
  cli/eval.cc
  cli/info.cc
  cli/main.cc
  cli/progress.cc)
# The programs use the codec as installed: libmcw.so.0 (release/CMakeLists.txt).
target_link_libraries(mcw PRIVATE mcw_shared CLI11::CLI11)

find_package(tomlplusplus REQUIRED)
find_package(prometheus-cpp REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
add_executable(mcwd
  daemon/archiver.cc
  daemon/config.cc
  daemon/log.cc
  daemon/main.cc
  daemon/metrics.cc
  daemon/run.cc)
target_link_libraries(mcwd PRIVATE mcw_shared CLI11::CLI11 tomlplusplus::tomlplusplus
  prometheus-cpp::core PkgConfig::SYSTEMD)
