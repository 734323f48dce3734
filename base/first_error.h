// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// FirstError: the Status of a parallel loop whose tasks can fail.
//
// A task of a tbb::parallel_for cannot return its Status to the loop's
// caller; it notes it here instead, and the caller returns status() once the
// loop is over. The first failure noted is kept (which one, when several
// tasks fail at once, depends on the threads); later tasks may look at
// failed() to skip work whose result would be thrown away.
#pragma once

#include <atomic>
#include <mutex>
#include <utility>

#include "base/status.h"

namespace mcw {

class FirstError {
 public:
  // Keeps s when it is the first failure noted; whether s is OK.
  bool Note(Status s) {
    if (s.ok()) return true;
    std::lock_guard<std::mutex> lock(mu_);
    if (!failed_.load(std::memory_order_relaxed)) {
      first_ = std::move(s);
      failed_.store(true, std::memory_order_release);
    }
    return false;
  }
  bool failed() const { return failed_.load(std::memory_order_acquire); }
  // OK, or the first failure noted.
  Status status() const {
    std::lock_guard<std::mutex> lock(mu_);
    return first_;
  }

 private:
  mutable std::mutex mu_;
  std::atomic<bool> failed_{false};
  Status first_;
};

}  // namespace mcw
