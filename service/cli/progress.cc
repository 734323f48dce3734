// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
#include "service/cli/progress.h"

#include <algorithm>
#include <cstdio>

namespace mcw::cli {

ProgressLine::ProgressLine(bool enabled)
    : enabled_(enabled), start_(std::chrono::steady_clock::now()) {}

ProgressLine::~ProgressLine() { Clear(); }

void ProgressLine::Show(const char* what, uint64_t done, uint64_t total, double work_done,
                        const char* rate_unit, double rate_scale) {
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(mu_);
  const auto now = std::chrono::steady_clock::now();
  if (done < total && width_ != 0 && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  const double seconds = std::chrono::duration<double>(now - start_).count();
  const double rate = seconds > 0 ? work_done / seconds / rate_scale : 0;
  char eta[32] = "";
  if (done > 0 && done < total)
    std::snprintf(eta, sizeof eta, "  ETA %.0f s", seconds * double(total - done) / double(done));
  char line[160];
  const int n = std::snprintf(line, sizeof line, "%s %llu/%llu  %.2f %s%s", what,
                              static_cast<unsigned long long>(done),
                              static_cast<unsigned long long>(total), rate, rate_unit, eta);
  const size_t len = n > 0 ? std::min(size_t(n), sizeof line - 1) : 0;
  // Pad over what the previous, longer line left on screen.
  std::fprintf(stderr, "\r%s%*s", line, int(width_ > len ? width_ - len : 0), "");
  std::fflush(stderr);
  width_ = std::max(width_, len);
}

void ProgressLine::Clear() {
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(mu_);
  if (width_ == 0) return;
  std::fprintf(stderr, "\r%*s\r", int(width_), "");
  std::fflush(stderr);
  width_ = 0;
}

}  // namespace mcw::cli
