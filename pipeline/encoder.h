// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Internal interface of the whole-sequence encoder: the output sinks and the
// jobs of its flow graph (pipeline/enc_graph.cc; the entry points of mcw.h
// in pipeline/encoder.cc).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "pipeline/mcw.h"

namespace mcw {

// Where the encoder writes: a file being built or memory.
class OutputSink {
 public:
  virtual ~OutputSink() = default;
  virtual Status Write(const uint8_t* p, size_t n) = 0;
  uint64_t written() const { return written_; }

 protected:
  uint64_t written_ = 0;
};

// One file to encode: input, settings, where it goes; `stats` and `status`
// are filled by EncodeFiles.
struct EncodeJob {
  FrameReader* input = nullptr;
  EncodeOptions options;
  OutputSink* sink = nullptr;
  // Optional hooks, all called from the graph's serial nodes:
  //   open:   when the source reaches the job (may set input and sink);
  //   commit: after the job's last byte is written (e.g. rename into place);
  //   settle: once, when the job is done or has failed (release, report).
  std::function<Status(EncodeJob&)> open, commit;
  std::function<void(EncodeJob&)> settle;
  EncodeStats stats;
  Status status;
  std::atomic<bool> done{false};  // all its GOFs were written (status ok) or it failed
};

// Encodes several files in one oneTBB flow graph: a source node reads GOFs
// (file after file, each file planned first), a limiter bounds the GOFs in
// flight, GOFs encode in parallel, a sequencer restores the order and a
// serial node writes each file's chunks. Threads and the in-flight bound come
// from the first job's options. Returns only once every job is settled.
void EncodeFiles(std::vector<EncodeJob*>& jobs);

}  // namespace mcw
