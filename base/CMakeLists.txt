# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# base: what every library of mcw uses (Status, StatusOr).
add_library(mcw_base status.cc)
target_include_directories(mcw_base PUBLIC ${PROJECT_SOURCE_DIR})
