// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The encoder's trace of its searches (candidate variants, affine thresholds,
// closed-loop tries, bpvf calibration) on stderr, for development: on when
// MCW_DEBUG is set in the environment. The environment is read once per
// process, not in the encoder's loops; nothing the encoder writes depends on it.
#pragma once

#include <cstdlib>

namespace mcw {

inline bool TraceOn() {
  static const bool on = std::getenv("MCW_DEBUG") != nullptr;
  return on;
}

}  // namespace mcw
