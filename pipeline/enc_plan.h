// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The encoder's plan of one file (pipeline/enc_plan.cc): what is fixed
// before its GOFs are coded (header, grid, key-frame step, the bytes before
// the first GOF), and the coding of one GOF under it (enc_planned_gof.cc).
// Internal to the encoder.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pipeline/format/container.h"
#include "pipeline/gof.h"
#include "pipeline/mcw.h"
#include "pipeline/pool.h"

namespace mcw {

// Seconds on the steady clock: the encoder's timings (EncodeStats::seconds).
inline double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Max-error: RMS levels (fractions of the bound) tried for the main layer.
inline constexpr double kMaxErrorRms[] = {0.25, 0.4, 0.6};

// Default GOF size (frames), chosen by measurement: see bench/README.md.
inline constexpr uint32_t kDefaultGof = 64;

// Everything fixed for a file before its GOFs are coded.
struct FilePlan {
  FileHeader header;
  Topology topo;
  const kernels::Kernels* kernels = nullptr;
  BufferPool buffers;  // the GOF buffers of this file's GOFs, reused from one to the next
  std::unique_ptr<CodecContext> ctx;
  std::vector<uint8_t> head_bytes;  // signature, header chunk, connectivity chunk, metadata, ATTR
  uint64_t header_size = 0, connectivity_size = 0, attributes_size = 0;
  SequenceStats stats;
  std::vector<std::string> warnings;  // for EncodeStats::warnings
  bool rate_out_of_reach = false;     // a bpvf target's warnings say it is out of reach
  double key_rms = 0, kg_aim = 0, bpvf_geometry_target = 0;
  int32_t key_step = 1;
  double t_start = 0;
};

// One coded GOF, ready to be written.
struct GofOutput {
  std::vector<uint8_t> chunk;
  // The GOF as ReadInfo lists it (bytes: the chunk's, framing included),
  // but for its offset and levels (0: the writer's and the decoder's).
  GofInfo info;
  double error = 0, max_error2 = 0, refine_seconds = 0;
};

// The plan of `input`'s file under `*options`: options checked, the
// sequence scanned, the grid chosen (for --bpvf, calibrated on sample GOFs),
// the bytes before the first GOF made. For a --max-error bound near
// float32's resolution it may plan the file lossless instead; `*options`
// then becomes the lossless options and the plan's warnings say so.
StatusOr<std::unique_ptr<FilePlan>> PlanFileWithinBound(FrameReader& input, EncodeOptions* options);

// Codes GOF g of a planned file from its frames (n, plus the next GOF's key
// frame unless it is the last). A pure function of its inputs: the same bytes
// whatever the thread or the order GOFs run in.
StatusOr<GofOutput> EncodeGofOf(const FilePlan& plan, uint32_t g, const std::vector<float>& frames,
                                const EncodeOptions& options);

}  // namespace mcw
