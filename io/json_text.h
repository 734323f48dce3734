// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The one JSON string quoting of the tree: the CLI's and mcwd's JSON lines
// (service/cli/json.h) and the glTF writer's JSON chunk use it.
#pragma once

#include <cstdio>
#include <string>

namespace mcw {

// v as a JSON string: quoted, with '"', '\\' and control characters escaped
// (bytes from 0x80 up pass through: the caller gives UTF-8).
inline std::string JsonQuoted(const std::string& v) {
  std::string s = "\"";
  for (unsigned char c : v) {
    if (c == '"' || c == '\\') {
      s += '\\';
      s += static_cast<char>(c);
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      s += buf;
    } else {
      s += static_cast<char>(c);
    }
  }
  return s + "\"";
}

}  // namespace mcw
