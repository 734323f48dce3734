// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Connectivity coding: the faces exactly as given (polygons, face order,
// corner order and vertex numbering all kept), coded once per file.
//
// Faces are coded in order. Most faces share an edge with an earlier one;
// such a face is coded as a back reference to the most recent face holding
// the opposite half-edge (its distance, which of its edges, and where the
// edge sits among this face's corners), and only its remaining corners are
// coded. A corner is, in order of preference: one of the 32 most recently
// used vertices (move-to-front cache), a vertex never seen before (coded as
// the difference to the previous new vertex, since meshes often number
// vertices in the order faces introduce them), a mesh neighbour of the
// face's corners already known (index among them), or, rarely, explicit.
//
// Draco's edgebreaker codes a triangle in about 2 bits but renumbers both
// the vertices and the faces; carrying those two permutations would cost
// log2(V!) + log2(F!) bits, more than this coder spends on the whole mesh.
#pragma once

#include <cstdint>
#include <vector>

#include "io/io.h"

namespace mcw {

std::vector<uint8_t> EncodeConnectivity(const Mesh& mesh);
// Counts from the header bound what the decoder builds; every decoded index
// is checked.
Status DecodeConnectivity(const uint8_t* data, size_t size, uint32_t vertex_count,
                          uint64_t face_count, uint64_t corner_count, Mesh* mesh);

}  // namespace mcw
