// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// mcwd's event loop: inotify (or polling) on every watched folder, a
// stability guard, a periodic backstop scan, and one input at a time.
#include <poll.h>
#include <signal.h>
#include <sys/inotify.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <map>

#include "io/file.h"
#include "service/daemon/archiver.h"

namespace mcw::daemon {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void OnSignal(int) { g_stop.store(true); }

struct Watch {
  std::unique_ptr<Archiver> archiver;
  int inotify = -1;
  bool dirty = true;
  double next_scan = 0;
  // Candidates by NAME: their signature and since when it has not changed.
  struct Seen {
    std::string signature;
    double since = 0;
  };
  std::map<std::string, Seen> seen;
};

}  // namespace

int Run(const Config& config) {
  Log log(config.log_json);
  Metrics metrics;
  struct sigaction sa = {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);
  signal(SIGXFSZ, SIG_IGN);  // over a file-size limit: EFBIG, handled as "disk full"

  std::vector<Watch> watches;
  for (const WatchConfig& wc : config.watches) {
    Watch w;
    w.archiver = std::make_unique<Archiver>(wc, log, metrics, g_stop);
    Status s = w.archiver->Start();
    if (!s.ok()) {
      log.Event("fatal", {{"message", s.ToString()}});
      return ExitCodeFor(s.code());
    }
    if (!wc.poll) {
      w.inotify = inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
      if (w.inotify < 0 || inotify_add_watch(w.inotify, wc.in.c_str(),
                                             IN_CLOSE_WRITE | IN_MOVED_TO | IN_CREATE | IN_DELETE |
                                                 IN_MOVED_FROM | IN_ATTRIB) < 0) {
        log.Event("fatal",
                  {{"message", wc.in + ": inotify: " + ErrnoMessage(errno) + " (try --poll)"}});
        return 74;
      }
    }
    log.Event("watching", {{"in", wc.in}, {"out", wc.out}, {"mode", wc.poll ? "poll" : "inotify"}});
    watches.push_back(std::move(w));
  }
  Status ms = metrics.Serve(config.metrics_listen, &log);
  if (!ms.ok()) {
    log.Event("fatal", {{"message", ms.ToString()}});
    return ExitCodeFor(ms.code());
  }
  sd_notify(0, "READY=1\nSTATUS=watching");
  if (metrics.Address().empty()) {
    log.Event("ready", {{"watches", watches.size()}});
  } else {
    log.Event("ready", {{"watches", watches.size()}, {"metrics", metrics.Address()}});
  }

  char buf[64 * 1024] __attribute__((aligned(alignof(inotify_event))));
  while (!g_stop.load()) {
    metrics.Beat();
    // Wait for events, a due scan, or a pending candidate's stability.
    double now = MonotonicSeconds(), wake = now + 1.0;
    for (Watch& w : watches) {
      wake = std::min(wake, w.next_scan);
      if (!w.seen.empty()) wake = std::min(wake, now + 0.2);
    }
    std::vector<pollfd> fds;
    for (Watch& w : watches)
      if (w.inotify >= 0) fds.push_back({w.inotify, POLLIN, 0});
    const int timeout = std::max(0, int((wake - now) * 1000));
    ::poll(fds.data(), fds.size(), timeout);
    for (Watch& w : watches) {
      if (w.inotify < 0) continue;
      for (;;) {
        const ssize_t n = ::read(w.inotify, buf, sizeof buf);
        if (n <= 0) break;
        for (char* p = buf; p < buf + n;) {
          const auto* ev = reinterpret_cast<const inotify_event*>(p);
          if (ev->mask & IN_Q_OVERFLOW) {
            log.Event("inotify-overflow",
                      {{"in", w.archiver->config().in}, {"action", "full rescan"}});
          }
          w.dirty = true;
          p += sizeof(inotify_event) + ev->len;
        }
      }
    }
    // Scan where something happened, the periodic backstop, and wherever a
    // candidate waits for its stability period.
    size_t queued = 0;
    for (Watch& w : watches) {
      now = MonotonicSeconds();
      if (!w.dirty && now < w.next_scan && w.seen.empty()) continue;
      const WatchConfig& wc = w.archiver->config();
      w.dirty = false;
      w.next_scan = now + wc.rescan_seconds;
      std::vector<Input> found = ScanFolder(wc.in);
      std::map<std::string, Watch::Seen> seen;
      std::vector<const Input*> ready;
      // By primary part: NAME.pc2 and NAME.glb are two inputs.
      for (const Input& in : found) {
        auto it = w.seen.find(in.parts[0]);
        Watch::Seen s{in.signature, now};
        if (it != w.seen.end() && it->second.signature == in.signature) s.since = it->second.since;
        seen[in.parts[0]] = s;
        if (now - s.since >= wc.stable_seconds && w.archiver->RetryDelay(in.parts[0]) <= 0)
          ready.push_back(&in);
      }
      w.seen = std::move(seen);
      queued += ready.size();
      metrics.QueueDepth(queued);
      for (const Input* in : ready) {
        if (g_stop.load()) break;
        w.archiver->Process(*in);
        w.seen.erase(in->parts[0]);
      }
      w.archiver->RecoverOrphans();  // instances that died meanwhile
    }
    if (config.once) {
      bool idle = true;
      for (Watch& w : watches) idle = idle && w.seen.empty();
      if (idle) break;
    }
  }
  metrics.SetHealthy(false);
  sd_notify(0, "STOPPING=1");
  log.Event("stopped", {{"reason", g_stop.load() ? "signal" : "done"}});
  for (Watch& w : watches)
    if (w.inotify >= 0) ::close(w.inotify);
  return 0;
}

}  // namespace mcw::daemon
