// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// mcwd.toml, read with toml++.
#include <toml++/toml.h>

#include "service/daemon/daemon.h"

namespace mcw::daemon {

namespace {

Status ReadTarget(const toml::table& t, const std::string& where, EncodeOptions* o) {
  int n = 0;
  if (auto v = t["kg"].value<double>()) {
    o->target = TargetKind::kKg;
    o->target_value = *v;
    ++n;
  }
  if (auto v = t["bpvf"].value<double>()) {
    o->target = TargetKind::kBpvf;
    o->target_value = *v;
    ++n;
  }
  if (auto v = t["max_error"].value<double>()) {
    o->target = TargetKind::kMaxError;
    o->target_value = *v;
    ++n;
  }
  if (t["lossless"].value_or(false)) {
    o->target = TargetKind::kLossless;
    o->target_value = 0;
    ++n;
  }
  if (n > 1) return InvalidArgumentError(where + ": give one of kg, bpvf, max_error, lossless");
  if (n == 0) {
    o->target = TargetKind::kKg;
    o->target_value = 0.5;
  }
  if (o->target != TargetKind::kLossless && !(o->target_value > 0)) {
    return InvalidArgumentError(where + ": the target must be positive");
  }
  o->threads = int(t["threads"].value_or(int64_t(0)));
  o->gof = uint32_t(t["gof"].value_or(int64_t(0)));
  return Status::Ok();
}

}  // namespace

StatusOr<Config> LoadConfig(const std::string& path) {
  // Debian's toml++ reports parse errors as exceptions: they stop here.
  toml::table root;
  try {
    root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    return BadInputError(path + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
  } catch (const std::exception& e) {
    return BadInputError(path + ": " + e.what());
  }
  Config c;
  c.metrics_listen = root["metrics"]["listen"].value_or(std::string());
  c.log_json = root["log"]["json"].value_or(false);
  const toml::array* ws = root["watch"].as_array();
  if (!ws || ws->empty()) return BadInputError(path + ": no [[watch]] section");
  for (size_t i = 0; i < ws->size(); ++i) {
    const toml::table* t = ws->get(i)->as_table();
    const std::string where = path + ": [[watch]] #" + std::to_string(i + 1);
    if (!t) return BadInputError(where + ": not a table");
    WatchConfig w;
    w.in = (*t)["in"].value_or(std::string());
    w.out = (*t)["out"].value_or(std::string());
    w.failed = (*t)["failed"].value_or(std::string());
    if (w.in.empty() || w.out.empty()) return BadInputError(where + ": needs in and out");
    w.poll = (*t)["poll"].value_or(false);
    w.delete_source = (*t)["delete_source"].value_or(false);
    w.stable_seconds = (*t)["stable_seconds"].value_or(1.0);
    w.rescan_seconds = (*t)["rescan_seconds"].value_or(30.0);
    MCW_RETURN_IF_ERROR(ReadTarget(*t, where, &w.encode));
    c.watches.push_back(w);
  }
  return c;
}

}  // namespace mcw::daemon
