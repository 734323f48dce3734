// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Compressed glTF geometry read into plain accessors (internal to io/):
// KHR_draco_mesh_compression primitives (libdraco) and
// EXT_meshopt_compression buffer views (libmeshoptimizer), so that the glTF
// reader reads them through the same accessor path as a plain file.
// KHR_mesh_quantization needs nothing here: its integer attributes are
// ordinary accessors.
//
// Two steps around tinygltf's parse: StashCompressed edits the JSON so that
// tinygltf accepts it (a Draco primitive's accessors have no bufferView,
// which tinygltf refuses; a meshopt fallback buffer may have no data) and
// records what it took out; DecodeCompressed then decodes into new buffers
// of the parsed model and points the accessors / views at them.
#pragma once

#include <tiny_gltf.h>

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "base/status.h"

namespace mcw {

struct DracoPrimitive {
  int mesh = -1, primitive = -1;
  int view = -1;                         // the bufferView holding the Draco bytes
  std::map<std::string, int> draco_ids;  // glTF attribute name -> Draco attribute unique id
  std::map<std::string, int> accessors;  // glTF attribute name -> accessor (those Draco holds)
  int indices = -1;                      // the index accessor (-1: none)
};

struct MeshoptView {
  int view = -1;
  int buffer = -1;  // the buffer holding the compressed bytes
  size_t byte_offset = 0, byte_length = 0, byte_stride = 0, count = 0;
  std::string mode,
      filter;  // ATTRIBUTES / TRIANGLES / INDICES; NONE / OCTAHEDRAL / QUATERNION / EXPONENTIAL
};

struct CompressedParts {
  std::vector<DracoPrimitive> draco;
  std::vector<MeshoptView> meshopt;
  bool empty() const { return draco.empty() && meshopt.empty(); }
};

// Edits `doc` (the glTF JSON) as said above and lists the compressed parts;
// returns whether the JSON changed. A malformed extension object is left
// as it is (the decode or the reader then reports it).
bool StashCompressed(nlohmann::json* doc, CompressedParts* parts);

// The buffer views whose bytes the compressed parts need (a buffer that
// holds them must be loaded even though no accessor names it).
std::vector<int> CompressedSourceViews(const CompressedParts& parts);
std::vector<int> CompressedSourceBuffers(const CompressedParts& parts);

// Decodes every part into a new buffer of `model` (a bad stream fails as
// bad input naming `file`).
Status DecodeCompressed(const CompressedParts& parts, const std::string& file,
                        tinygltf::Model* model);

}  // namespace mcw
