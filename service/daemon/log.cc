// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// One log line per event: "TIME mcwd EVENT key=value ..." or a JSON object.
#include <chrono>
#include <cstdio>
#include <ctime>

#include "service/cli/json.h"
#include "service/daemon/daemon.h"

namespace mcw::daemon {

void Log::Event(const std::string& event, const std::vector<std::pair<std::string, std::string>>& fields) {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const int ms = int(std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000);
  std::tm tm;
  gmtime_r(&t, &tm);
  char stamp[96];
  std::snprintf(stamp, sizeof stamp, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1,
                tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, ms);
  std::string line;
  if (json_) {
    cli::JsonObject j;
    j.Str("time", stamp).Str("event", event);
    for (const auto& [k, v] : fields) j.Str(k, v);
    line = j.str();
  } else {
    line = std::string(stamp) + " mcwd " + event;
    for (const auto& [k, v] : fields) {
      const bool quote = v.find(' ') != std::string::npos || v.empty();
      line += " " + k + "=" + (quote ? "\"" + v + "\"" : v);
    }
  }
  std::lock_guard<std::mutex> lock(mu_);
  std::fprintf(stderr, "%s\n", line.c_str());
  std::fflush(stderr);
}

}  // namespace mcw::daemon
