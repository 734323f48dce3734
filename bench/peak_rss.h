// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Peak resident memory of a stretch of work inside one process, for the
// benchmark tables. Linux keeps the peak in VmHWM (/proc/self/status) and
// lowers it to the current RSS when "5" is written to /proc/self/clear_refs,
// so a benchmark resets it, runs, and reads it back.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace mcw::bench {

inline void ResetPeakRss() {
  if (std::FILE* f = std::fopen("/proc/self/clear_refs", "w")) {
    std::fputs("5", f);
    std::fclose(f);
  }
}

// MiB; 0 where /proc is not there.
inline double PeakRssMiB() {
  double kib = 0;
  if (std::FILE* f = std::fopen("/proc/self/status", "r")) {
    char line[256];
    while (std::fgets(line, sizeof line, f))
      if (std::strncmp(line, "VmHWM:", 6) == 0) kib = std::atof(line + 6);
    std::fclose(f);
  }
  return kib / 1024.0;
}

}  // namespace mcw::bench
