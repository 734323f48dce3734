// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Fuzz target: the .mcw decoder on arbitrary bytes. It must return errors,
// never crash, hang, or allocate without bound.
#include "pipeline/mcw.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<uint8_t> bytes(data, data + size);
  mcw::DecodeOptions o;
  o.threads = 1;
  auto info = mcw::ReadInfoBytes(bytes);
  auto reader = mcw::OpenMcwBytes(std::move(bytes), o);
  if (!reader.ok()) return 0;
  mcw::FrameReader& r = **reader;
  std::vector<float> frame(size_t(r.vertex_count()) * 3);
  // Every frame, in order (GOFs and their next key frames decoded).
  for (uint32_t f = 0; f < r.frame_count(); ++f) {
    if (!r.ReadFrames(f, 1, frame.data()).ok()) break;
  }
  return 0;
}
