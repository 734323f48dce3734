// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// mcwd: the watch-folder archiving service (internal interfaces).
//
// One process watches one or more input folders. An input is complete when
// all its parts exist and have stopped changing; it is then claimed by an
// atomic rename into this process's working folder (so several mcwd
// processes on one shared folder never take the same input), encoded,
// verified by decoding, written to OUT atomically (temp, fsync, rename, fsync
// of the folder) with a JSON report beside it, and finally moved to IN/done/
// (or deleted with --delete-source). Bad inputs go to the failed folder with
// NAME.reason.json; transient failures go back to IN and are retried with
// back-off. After a crash, a restart (or any other instance) finds the dead
// instance's working folder by its free lock and finishes or returns every
// input in it.
#pragma once

#include <atomic>
#include <concepts>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "pipeline/mcw.h"

namespace mcw::daemon {

struct WatchConfig {
  std::string in, out, failed;  // failed: "" = IN/failed
  EncodeOptions encode;
  bool poll = false;            // no inotify: periodic scans only (NFS)
  bool delete_source = false;   // instead of moving to IN/done/, after verification
  double stable_seconds = 1.0;  // sizes and mtimes unchanged this long
  double rescan_seconds = 30;   // backstop scan period (poll: the scan period)
};

struct Config {
  std::vector<WatchConfig> watches;
  std::string metrics_listen;  // "ADDR:PORT", "" = none
  bool log_json = false;
  bool once = false;  // process what is there, then exit (tests, cron)
};

// Loads mcwd.toml (see README.md for the keys).
StatusOr<Config> LoadConfig(const std::string& path);

// A log field's value: text, a number or a truth value. JSON lines give
// numbers as numbers (docs/json.md); plain lines print all three bare.
struct LogValue {
  enum class Kind { kText, kInteger, kNumber, kBool } kind;
  std::string text;
  long long integer = 0;
  double number = 0;
  LogValue(std::string v) : kind(Kind::kText), text(std::move(v)) {}
  LogValue(const char* v) : kind(Kind::kText), text(v) {}
  template <std::integral T>
  requires(!std::same_as<T, bool>) LogValue(T v)
      : kind(Kind::kInteger), integer(static_cast<long long>(v)) {}
  LogValue(double v) : kind(Kind::kNumber), number(v) {}
  static LogValue Bool(bool v) {
    LogValue l(v ? "true" : "false");
    l.kind = Kind::kBool;
    return l;
  }
};

// One line per event, plain or JSON; thread-safe.
class Log {
 public:
  explicit Log(bool json) : json_(json) {}
  // fields: key/value pairs printed after the event name.
  void Event(const std::string& event, const std::vector<std::pair<std::string, LogValue>>& fields);

 private:
  bool json_;
  std::mutex mu_;
};

// Prometheus metrics and the /metrics + /healthz HTTP endpoint.
class Metrics {
 public:
  Metrics();
  ~Metrics();
  // Starts serving on "ADDR:PORT" (a thread); also pings the systemd watchdog.
  // PORT 0 takes a free port: Address() says which.
  Status Serve(const std::string& listen, Log* log);
  std::string Address() const;  // "ADDR:PORT" being served, or empty
  void Done(uint64_t bytes_in, uint64_t bytes_out, double seconds);
  void Failed();
  void Retried();
  void QueueDepth(size_t n);
  void SetHealthy(bool ok);
  // The main loop and the encoder (after each GOF) call this; the systemd
  // watchdog is pinged only while beats keep coming, so a wedged loop gets
  // the service restarted instead of being kept alive by the side thread.
  void Beat();
  std::string Text() const;  // the Prometheus text exposition

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Runs until SIGTERM/SIGINT (or, with once, until nothing is left to do).
// Returns the process exit code.
int Run(const Config& config);

}  // namespace mcw::daemon
