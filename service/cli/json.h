// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// A minimal JSON object writer for --json outputs (one object per line).
// Field names, types and units follow docs/json.md (one name for one
// quantity in every output of mcw and mcwd); a value that is not known or
// does not apply is null, never a sentinel such as 0 or -1.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>

#include "io/json_text.h"

namespace mcw::cli {

class JsonObject {
 public:
  JsonObject& Num(const std::string& key, double v) {
    Key(key);
    if (!std::isfinite(v)) {
      s_ += "null";
    } else {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.10g", v);
      s_ += buf;
    }
    return *this;
  }
  JsonObject& Int(const std::string& key, long long v) {
    Key(key);
    s_ += std::to_string(v);
    return *this;
  }
  // v, or null when !known.
  JsonObject& Num(const std::string& key, double v, bool known) {
    return known ? Num(key, v) : Null(key);
  }
  JsonObject& Null(const std::string& key) {
    Key(key);
    s_ += "null";
    return *this;
  }
  JsonObject& Int(const std::string& key, long long v, bool known) {
    return known ? Int(key, v) : Null(key);
  }
  JsonObject& Bool(const std::string& key, bool v) {
    Key(key);
    s_ += v ? "true" : "false";
    return *this;
  }
  JsonObject& Str(const std::string& key, const std::string& v) {
    Key(key);
    Quote(v);
    return *this;
  }
  // v, or null when !known.
  JsonObject& Str(const std::string& key, const std::string& v, bool known) {
    return known ? Str(key, v) : Null(key);
  }
  // A pre-built JSON value (object or array).
  JsonObject& Raw(const std::string& key, const std::string& json) {
    Key(key);
    s_ += json;
    return *this;
  }
  std::string str() const { return s_ + "}"; }

 private:
  void Key(const std::string& k) {
    s_ += first_ ? "" : ",";
    first_ = false;
    Quote(k);
    s_ += ':';
  }
  void Quote(const std::string& v) { s_ += JsonQuoted(v); }
  std::string s_ = "{";
  bool first_ = true;
};

}  // namespace mcw::cli
