// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// One log line per event: "TIME mcwd EVENT key=value ..." or a JSON object.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <ctime>

#include "service/cli/json.h"
#include "service/daemon/archiver.h"

namespace mcw::daemon {

namespace {

// Length of the valid UTF-8 sequence at s[i], 0 if the byte starts none.
size_t Utf8Length(const std::string& s, size_t i) {
  const uint8_t c = uint8_t(s[i]);
  size_t n = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xe ? 3 : (c >> 3) == 0x1e ? 4 : 0;
  if (n == 0 || i + n > s.size()) return 0;
  for (size_t k = 1; k < n; ++k)
    if ((uint8_t(s[i + k]) & 0xc0) != 0x80) return 0;
  const uint32_t cp =
      n == 1   ? c
      : n == 2 ? ((c & 0x1fu) << 6) | (uint8_t(s[i + 1]) & 0x3fu)
      : n == 3
          ? ((c & 0x0fu) << 12) | ((uint8_t(s[i + 1]) & 0x3fu) << 6) | (uint8_t(s[i + 2]) & 0x3fu)
          : ((c & 0x07u) << 18) | ((uint8_t(s[i + 1]) & 0x3fu) << 12) |
                ((uint8_t(s[i + 2]) & 0x3fu) << 6) | (uint8_t(s[i + 3]) & 0x3fu);
  // No overlong forms, no surrogates, nothing past U+10FFFF.
  if ((n == 2 && cp < 0x80) || (n == 3 && cp < 0x800) ||
      (n == 4 && (cp < 0x10000 || cp > 0x10ffff)) || (cp >= 0xd800 && cp <= 0xdfff)) {
    return 0;
  }
  return n;
}

}  // namespace

// JSON: a byte that is not part of valid UTF-8 becomes U+FFFD (the JSON
// escaper does control characters).
std::string ValidUtf8(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size();) {
    const size_t n = Utf8Length(s, i);
    if (n == 0) {
      out += "\xef\xbf\xbd";
      ++i;
    } else {
      out.append(s, i, n);
      i += n;
    }
  }
  return out;
}

namespace {

// Plain text: control characters, DEL and bytes that are not valid UTF-8
// as \xNN, a backslash as \\ and a quote as \" (so one event stays one
// line and a name reads back exactly); quoted when empty or holding a
// space, a quote or '='.
std::string PlainValue(const std::string& v) {
  std::string out;
  bool quote = v.empty();
  for (size_t i = 0; i < v.size();) {
    const uint8_t c = uint8_t(v[i]);
    const size_t n = Utf8Length(v, i);
    if (n == 0 || c < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
      ++i;
      continue;
    }
    if (c == '\\' || c == '"') out += '\\';
    if (c == ' ' || c == '"' || c == '=') quote = true;
    out.append(v, i, n);
    i += n;
  }
  return quote ? "\"" + out + "\"" : out;
}

}  // namespace

namespace {

// A number as JSON and plain lines print it (no exponent for a few
// hundred seconds, 17 digits at most).
std::string NumberText(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

}  // namespace

void Log::Event(const std::string& event,
                const std::vector<std::pair<std::string, LogValue>>& fields) {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const int ms = int(
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000);
  std::tm tm;
  gmtime_r(&t, &tm);
  char stamp[96];
  std::snprintf(stamp, sizeof stamp, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, ms);
  std::string line;
  if (json_) {
    cli::JsonObject j;
    j.Str("time", stamp).Str("event", event);
    for (const auto& [k, v] : fields) {
      switch (v.kind) {
        case LogValue::Kind::kText:
          j.Str(k, ValidUtf8(v.text));
          break;
        case LogValue::Kind::kInteger:
          j.Int(k, v.integer);
          break;
        case LogValue::Kind::kNumber:
          j.Num(k, v.number);
          break;
        case LogValue::Kind::kBool:
          j.Bool(k, v.text == "true");
          break;
      }
    }
    line = j.str();
  } else {
    line = std::string(stamp) + " mcwd " + event;
    for (const auto& [k, v] : fields) {
      line += " " + k + "=";
      switch (v.kind) {
        case LogValue::Kind::kText:
          line += PlainValue(v.text);
          break;
        case LogValue::Kind::kInteger:
          line += std::to_string(v.integer);
          break;
        case LogValue::Kind::kNumber:
          line += NumberText(v.number);
          break;
        case LogValue::Kind::kBool:
          line += v.text;
          break;
      }
    }
  }
  std::lock_guard<std::mutex> lock(mu_);
  std::fprintf(stderr, "%s\n", line.c_str());
  std::fflush(stderr);
}

}  // namespace mcw::daemon
