// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Option checks shared by mcw and mcwd, with messages a user can act on
// (CLI11's PositiveNumber lets "inf" through and, for 0, prints the range
// 0 .. 1.8e308 in full: 309 digits).
#pragma once

#include <CLI/CLI.hpp>
#include <cmath>
#include <string>

namespace mcw::cli {

// A positive, finite number: "--kg: must be a positive number, got 0".
inline const CLI::Validator& PositiveFinite() {
  static const CLI::Validator v(
      [](std::string& s) -> std::string {
        double x = 0;
        if (!CLI::detail::lexical_cast(s, x) || !std::isfinite(x) || !(x > 0))
          return "must be a positive number, got " + s;
        return {};
      },
      "POSITIVE");
  return v;
}

}  // namespace mcw::cli
