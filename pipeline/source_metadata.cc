// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The metadata that ties an archive to the bytes and settings it was made
// from, and the check mcw batch (and mcwd) run before they keep an archive.
#include <string>

#include "pipeline/mcw.h"

namespace mcw {

std::vector<std::pair<std::string, std::string>> SourceMetadata(const SourceIdentity& source,
                                                                const std::string& settings) {
  return {{"source.name", source.name},
          {"source.kind", source.kind},
          {"source.bytes", std::to_string(source.bytes)},
          {"source.mtime_ns", std::to_string(source.mtime_ns)},
          {"source.xxh3_128", source.xxh3_128},
          {"settings", settings}};
}

Status MatchesSource(const FileInfo& archive, const SourceIdentity& source, const std::string& settings) {
  const std::string *bytes = nullptr, *hash = nullptr, *recorded = nullptr;
  for (const auto& [key, value] : archive.metadata) {
    if (key == "source.bytes") bytes = &value;
    if (key == "source.xxh3_128") hash = &value;
    if (key == "settings") recorded = &value;
  }
  if (!bytes || !hash || !recorded) return BadInputError("it records no source identity or settings");
  if (*bytes != std::to_string(source.bytes) || *hash != source.xxh3_128) {
    return CorruptError("the input changed since it was archived (" + *bytes + " bytes, XXH3-128 " + *hash + "; now " +
                        std::to_string(source.bytes) + " bytes, " + source.xxh3_128 + ")");
  }
  if (*recorded != settings) return CorruptError("it was made with other settings (" + *recorded + ")");
  return Status::Ok();
}

}  // namespace mcw
