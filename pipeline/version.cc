// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The one place the release number enters the code: MCW_VERSION_STRING comes
// from CMake's project(VERSION) (pipeline/CMakeLists.txt).
#include "pipeline/mcw.h"

#ifndef MCW_VERSION_STRING
#error "MCW_VERSION_STRING must be defined by the build"
#endif

namespace mcw {

const char* Version() { return MCW_VERSION_STRING; }

}  // namespace mcw
