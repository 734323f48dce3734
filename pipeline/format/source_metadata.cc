// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The metadata that ties an archive to the bytes and settings it was made
// from, and the check mcw batch (and mcwd) run before they keep an archive.
#include <cstdlib>
#include <ctime>
#include <string>

#include "pipeline/mcw.h"

namespace mcw {

namespace {

// Now in UTC, or SOURCE_DATE_EPOCH (seconds) where it is set and valid.
std::string CreatedUtc() {
  std::time_t t = std::time(nullptr);
  if (const char* e = std::getenv("SOURCE_DATE_EPOCH")) {
    char* end = nullptr;
    const long long v = std::strtoll(e, &end, 10);
    if (*e && !*end && v >= 0) t = std::time_t(v);
  }
  std::tm tm;
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace

std::vector<std::pair<std::string, std::string>> SourceMetadata(const SourceIdentity& source,
                                                                const std::string& settings,
                                                                const std::string& clip) {
  std::vector<std::pair<std::string, std::string>> m = {
      {"created", CreatedUtc()}, {"source.name", source.name}, {"source.kind", source.kind}};
  if (!clip.empty()) m.emplace_back("source.clip", clip);
  m.insert(m.end(), {{"source.bytes", std::to_string(source.bytes)},
                     {"source.mtime_ns", std::to_string(source.mtime_ns)},
                     {"source.xxh3_128", source.xxh3_128},
                     {"settings", settings}});
  return m;
}

Status MatchesSource(const FileInfo& archive, const SourceIdentity& source,
                     const std::string& settings) {
  const std::string *bytes = nullptr, *hash = nullptr, *recorded = nullptr;
  for (const auto& [key, value] : archive.metadata) {
    if (key == "source.bytes") bytes = &value;
    if (key == "source.xxh3_128") hash = &value;
    if (key == "settings") recorded = &value;
  }
  if (!bytes || !hash || !recorded)
    return BadInputError("it records no source identity or settings");
  if (*bytes != std::to_string(source.bytes) || *hash != source.xxh3_128) {
    return CorruptError("the input changed since it was archived (" + *bytes + " bytes, XXH3-128 " +
                        *hash + "; now " + std::to_string(source.bytes) + " bytes, " +
                        source.xxh3_128 + ")");
  }
  if (*recorded != settings)
    return CorruptError("it was made with other settings (" + *recorded + ")");
  return Status::Ok();
}

}  // namespace mcw
