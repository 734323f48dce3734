// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The attributes chunk: a mesh's static attributes (io's MeshAttributes: UVs,
// normals, their per-corner indices, the named statements between faces),
// stored once per file in the extra-chunk region (chunk ATTR or ATR2, one
// per coding). Lossless (float32 bits) by default, or each table quantized
// to a uniform grid of 2^bits - 1 steps over its bounding box.
// docs/format.md, sections 5.4 and 5.5, give their bytes.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "io/io.h"

namespace mcw {

// How one value table (UVs or normals) is stored.
struct AttributeTableInfo {
  uint32_t values = 0;   // entries (pairs for UVs, triples for normals)
  uint32_t corners = 0;  // corners with a value (not kNone)
  uint32_t bits = 0;     // 0: lossless float32; else quantized with this many bits per coordinate
  double step[3] = {0, 0, 0};    // quantized: grid step per coordinate (largest error is step / 2)
  double origin[3] = {0, 0, 0};  // quantized: the box's low corner
};

// What an attributes chunk holds.
struct AttributesLayout {
  AttributeTableInfo uvs, normals;
  uint32_t statements = 0;
};

// How the value tables and corner indices are coded; each coding has its
// own chunk type (docs/format.md, 5.4 and 5.5), so that a reader of an
// earlier minor version skips a coding it does not know.
enum class AttributeCoding : uint8_t {
  kDelta = 0,      // chunk ATTR (format 1.1): differences from the previous value
  kPredicted = 1,  // chunk ATR2 (format 1.2): copies and predictions in traversal order
};

// The payload of `a` for `mesh`; bits = 0 keeps every float bit,
// 1..24 quantizes each table to that many bits per coordinate. `a` must fit
// the mesh (per-corner arrays empty or one per corner, indices in range).
std::vector<uint8_t> SerializeAttributes(const Mesh& mesh, const MeshAttributes& a, uint32_t bits,
                                         AttributesLayout* layout = nullptr,
                                         AttributeCoding coding = AttributeCoding::kPredicted);
// Parses a payload of the given coding against the decoded mesh; a
// corrupt, cut off or out-of-range payload fails with kCorrupt saying what
// is wrong.
Status ParseAttributes(const uint8_t* data, size_t size, const Mesh& mesh, MeshAttributes* a,
                       AttributesLayout* layout,
                       AttributeCoding coding = AttributeCoding::kPredicted);
// Checks that `a` fits `mesh` (what SerializeAttributes needs).
Status ValidateAttributes(const Mesh& mesh, const MeshAttributes& a, const std::string& name);

constexpr uint32_t kMaxAttributeBits = 24;

}  // namespace mcw
