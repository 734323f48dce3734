// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The ordered writer of one encoded file (pipeline/enc_writer.cc): the
// bytes before the GOFs, each GOF's chunk in order, then the index and
// footer, and the file's figures (EncodeStats). Internal to the encoder.
#pragma once

#include <cstdint>
#include <vector>

#include "pipeline/format/container.h"
#include "pipeline/enc_plan.h"
#include "pipeline/encoder.h"

namespace mcw {

// Writes one file's chunks in order to job.sink and keeps its figures;
// job.stats gets them at Finish. Calls come from one thread at a time:
// Begin once, Add for GOFs 0, 1, ... in order, then Finish once.
class FileWriter {
 public:
  FileWriter(const FilePlan& plan, EncodeJob& job) : plan_(plan), job_(job) {}

  // Writes the bytes before the first GOF (FilePlan::head_bytes).
  Status Begin();
  // Writes GOF g's chunk, counts its parts and reports progress.
  Status Add(uint32_t g, const GofOutput& o);
  // Writes the index and the footer and fills job.stats.
  Status Finish();

 private:
  // A bpvf file more than kBpvfTolerance off its target says so, with the
  // rate it got, unless the plan has already said the target is out of reach
  // (issue #19: a rate is met or the result says it is not). The calibration
  // samples a few GOFs; another can stop short of its share at the grid's
  // finest steps (a sequence travelling far) or exceed it at its coarsest.
  void WarnOfAMissedRate();

  const FilePlan& plan_;
  EncodeJob& job_;
  EncodeStats st_;
  std::vector<IndexEntry> index_;
  double exact_error_ = 0, max_err2_ = 0;
  uint64_t clusters_ = 0;
};

}  // namespace mcw
