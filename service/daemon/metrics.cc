// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Metrics (prometheus-cpp's registry and text format) served by a small
// HTTP/1.0 loop on its own thread: GET /metrics and GET /healthz. The same
// thread pings the systemd watchdog while the main loop shows signs of life.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <cstring>
#include <prometheus/counter.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>
#include <prometheus/text_serializer.h>
#include <sstream>
#include <thread>

#include "service/daemon/archiver.h"
#include "service/daemon/daemon.h"

namespace mcw::daemon {

struct Metrics::Impl {
  std::shared_ptr<prometheus::Registry> registry = std::make_shared<prometheus::Registry>();
  prometheus::Counter* done;
  prometheus::Counter* failed;
  prometheus::Counter* retried;
  prometheus::Counter* bytes_in;
  prometheus::Counter* bytes_out;
  prometheus::Histogram* encode_seconds;
  prometheus::Gauge* queue;
  std::string address;
  std::atomic<bool> healthy{true};
  std::atomic<bool> stop{false};
  std::atomic<double> last_beat{0};
  int fd = -1;
  std::thread thread;

  Impl() {
    done = &prometheus::BuildCounter()
                .Name("mcwd_files_done_total")
                .Help("Inputs archived and verified")
                .Register(*registry)
                .Add({});
    failed = &prometheus::BuildCounter()
                  .Name("mcwd_files_failed_total")
                  .Help("Inputs moved to the failed folder")
                  .Register(*registry)
                  .Add({});
    retried = &prometheus::BuildCounter()
                   .Name("mcwd_retries_total")
                   .Help("Transient failures, retried later")
                   .Register(*registry)
                   .Add({});
    bytes_in = &prometheus::BuildCounter()
                    .Name("mcwd_bytes_in_total")
                    .Help("Bytes of archived inputs")
                    .Register(*registry)
                    .Add({});
    bytes_out = &prometheus::BuildCounter()
                     .Name("mcwd_bytes_out_total")
                     .Help("Bytes of .mcw written")
                     .Register(*registry)
                     .Add({});
    encode_seconds = &prometheus::BuildHistogram()
                          .Name("mcwd_encode_seconds")
                          .Help("Time to encode and verify one input")
                          .Register(*registry)
                          .Add({}, prometheus::Histogram::BucketBoundaries{0.1, 0.3, 1, 3, 10, 30,
                                                                           100, 300, 1000});
    queue = &prometheus::BuildGauge()
                 .Name("mcwd_queue_depth")
                 .Help("Complete inputs waiting")
                 .Register(*registry)
                 .Add({});
  }
};

Metrics::Metrics() : impl_(std::make_unique<Impl>()) {}

Metrics::~Metrics() {
  impl_->stop = true;
  if (impl_->thread.joinable()) impl_->thread.join();
  if (impl_->fd >= 0) ::close(impl_->fd);
}

void Metrics::Done(uint64_t in, uint64_t out, double seconds) {
  impl_->done->Increment();
  impl_->bytes_in->Increment(double(in));
  impl_->bytes_out->Increment(double(out));
  impl_->encode_seconds->Observe(seconds);
}
void Metrics::Failed() { impl_->failed->Increment(); }
void Metrics::Retried() { impl_->retried->Increment(); }
void Metrics::QueueDepth(size_t n) { impl_->queue->Set(double(n)); }
void Metrics::SetHealthy(bool ok) { impl_->healthy = ok; }
void Metrics::Beat() { impl_->last_beat = MonotonicSeconds(); }

std::string Metrics::Address() const { return impl_->address; }

std::string Metrics::Text() const {
  std::ostringstream s;
  prometheus::TextSerializer().Serialize(s, impl_->registry->Collect());
  return s.str();
}

Status Metrics::Serve(const std::string& listen, Log* log) {
  uint64_t watchdog_usec = 0;
  const bool watchdog = sd_watchdog_enabled(0, &watchdog_usec) > 0;
  Beat();
  if (listen.empty() && !watchdog) return Status::Ok();
  if (!listen.empty()) {
    const size_t colon = listen.rfind(':');
    if (colon == std::string::npos) return InvalidArgumentError("--metrics must be ADDR:PORT");
    sockaddr_in addr = {};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(uint16_t(std::atoi(listen.substr(colon + 1).c_str())));
    if (inet_pton(AF_INET, listen.substr(0, colon).c_str(), &addr.sin_addr) != 1) {
      return InvalidArgumentError("--metrics " + listen + ": not an IPv4 address and port");
    }
    impl_->fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    const int one = 1;
    setsockopt(impl_->fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (impl_->fd < 0 || ::bind(impl_->fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
        ::listen(impl_->fd, 16) != 0) {
      return UnavailableError("--metrics " + listen + ": cannot listen: " + std::strerror(errno));
    }
    sockaddr_in bound = {};
    socklen_t len = sizeof bound;
    char ip[INET_ADDRSTRLEN] = {};
    if (::getsockname(impl_->fd, reinterpret_cast<sockaddr*>(&bound), &len) != 0 ||
        !inet_ntop(AF_INET, &bound.sin_addr, ip, sizeof ip)) {
      return UnavailableError("--metrics " + listen + ": getsockname: " + std::strerror(errno));
    }
    impl_->address = std::string(ip) + ":" + std::to_string(ntohs(bound.sin_port));
  }
  impl_->thread = std::thread([this, log, watchdog, watchdog_usec] {
    const int period_ms = watchdog ? int(std::max<uint64_t>(1, watchdog_usec / 2000)) : 500;
    while (!impl_->stop) {
      // Silence past the watchdog period means the loop is stuck: stop pinging.
      if (watchdog && MonotonicSeconds() - impl_->last_beat < double(watchdog_usec) * 1e-6) {
        sd_notify(0, "WATCHDOG=1");
      }
      if (impl_->fd < 0) {
        std::this_thread::sleep_for(std::chrono::milliseconds(std::min(period_ms, 500)));
        continue;
      }
      pollfd p = {impl_->fd, POLLIN, 0};
      if (::poll(&p, 1, std::min(period_ms, 500)) <= 0) continue;
      const int c = ::accept4(impl_->fd, nullptr, nullptr, SOCK_CLOEXEC);
      if (c < 0) continue;
      timeval tv = {2, 0};
      setsockopt(c, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
      char req[1024] = {};
      const ssize_t n = ::recv(c, req, sizeof req - 1, 0);
      std::string path = "/";
      if (n > 0) {
        const char* sp = std::strchr(req, ' ');
        if (sp) path.assign(sp + 1, std::strcspn(sp + 1, " \r\n"));
      }
      std::string status = "200 OK", type = "text/plain; version=0.0.4", body;
      if (path == "/metrics") {
        body = Text();
      } else if (path == "/healthz") {
        body = impl_->healthy ? "ok\n" : "stopping\n";
        if (!impl_->healthy) status = "503 Service Unavailable";
      } else {
        status = "404 Not Found";
        body = "not found\n";
      }
      const std::string head = "HTTP/1.0 " + status + "\r\nContent-Type: " + type +
                               "\r\nContent-Length: " + std::to_string(body.size()) +
                               "\r\nConnection: close\r\n\r\n";
      const std::string all = head + body;
      (void)::send(c, all.data(), all.size(), MSG_NOSIGNAL);
      ::close(c);
    }
    (void)log;
  });
  return Status::Ok();
}

}  // namespace mcw::daemon
