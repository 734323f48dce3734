// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The layout of a GOF chunk's payload (docs/format.md 6.1): its
// fields, then its sections. One definition of the field order serves both
// directions (gof_header.cc), so the writer and the reader cannot drift.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "base/status.h"

namespace mcw {

struct GofHeader {
  // flags
  static constexpr uint8_t kBoundary = 1;     // the next GOF's key frame is the right boundary
  static constexpr uint8_t kCorrections = 2;  // a corrections section follows the coefficients
  static constexpr uint8_t kAffine = 4;       // blended affine compensation (format version 2)
  uint8_t flags = 0;
  uint64_t n = 0;  // frames
  uint64_t levels = 0, clusters = 0, disp_step = 0, key_step = 0;
  uint64_t blend_radius = 0, affine_shift = 0;  // stored only with kAffine
  std::vector<int32_t> steps;                   // per subband, each 1 .. 2^30
  // The sections, as ranges of bytes (the writer's inputs; inside the
  // payload after ParseGofHeader, which copies nothing).
  const uint8_t *key = nullptr, *labels = nullptr, *disp = nullptr, *coef = nullptr,
                *corr = nullptr;
  size_t key_size = 0, labels_size = 0, disp_size = 0, coef_size = 0, corr_size = 0;
};

// The payload for `h`: its fields, then key, labels, displacements,
// coefficients and (with kCorrections) corrections, each length-prefixed.
std::vector<uint8_t> SerializeGofHeader(const GofHeader& h);

// Parses a payload written by SerializeGofHeader. Every field is range
// checked before it sizes anything (n 1 .. 65536, levels <= 16, at most
// levels + 1 steps, nonzero clusters, steps within 1 .. 2^30, blend radius
// and shift within affine.h's bounds, no unknown flag), the sections must
// lie inside the payload and nothing may follow them: otherwise kCorrupt.
// The section pointers of *h point into `payload`.
Status ParseGofHeader(const uint8_t* payload, size_t size, GofHeader* h);

}  // namespace mcw
