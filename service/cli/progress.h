// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// One progress line on stderr for the long commands (encode, decode, batch).
#pragma once

#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace mcw::cli {

// Shown only when enabled (the caller passes: stderr is a terminal, and
// neither -q nor --json was given). Redrawn in place with '\r', at most ten
// times a second except for the last step; Clear() erases it, so that a
// line printed to stdout or stderr afterwards starts on a clean line.
// Thread-safe: encode's callback and batch's completion run on workers.
class ProgressLine {
 public:
  explicit ProgressLine(bool enabled);
  ~ProgressLine();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  bool enabled() const { return enabled_; }
  // "WHAT done/total  RATE  ETA s": `work_done` counts the unit the rate is
  // shown in (vertex-frames or files) over the time since construction; the
  // ETA assumes the mean pace of `done` so far holds for what is left.
  void Show(const char* what, uint64_t done, uint64_t total, double work_done,
            const char* rate_unit, double rate_scale = 1.0);
  void Clear();

 private:
  bool enabled_;
  std::mutex mu_;
  std::chrono::steady_clock::time_point start_, last_draw_{};
  size_t width_ = 0;  // characters of the line on screen
};

}  // namespace mcw::cli
