// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// What an encode of an Alembic archive with no --object writes: the one
// plan `mcw encode`, `mcw batch`, mcwd and `mcw info` share.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "base/status.h"

namespace mcw {

// One PolyMesh or SubD of an Alembic archive, as an encode with no --object
// sees it.
struct AlembicMesh {
  std::string object;              // its full path
  bool deforming = false;          // P or an ancestor Xform has more than one stored sample
  uint32_t frames = 0;             // frames a read gives: P's samples; 1 when static
  uint64_t points = 0, faces = 0;  // of P's and .faceCounts' sample 0
  std::string skip;                // why it is not archived ("" = it is)
};
// One .mcw an encode of an Alembic archive with no --object writes.
struct AlembicOutput {
  std::string object;  // the mesh's path ("" = the archive's only mesh: read as such)
  std::string name;    // MESH of NAME.MESH.mcw; "" = the only output: NAME.mcw
  size_t mesh = 0;     // its position in AlembicPlan::meshes
};
// What `mcw encode`, `mcw batch` and mcwd make of an Alembic archive with
// no --object: every mesh with points and faces (only the deforming ones
// when `deforming_only`), a static one once, as one frame (its sample 0, at
// that sample's time). Two or more: one NAME.MESH.mcw each, in the
// archive's order (MESH: AlembicMeshFileName of its path, ".I" added, I its
// position among the meshes, where two would share a name); one: NAME.mcw.
// A mesh without points or faces is skipped with a note. Nothing to write
// is an error that says why.
struct AlembicPlan {
  std::vector<AlembicMesh> meshes;     // every PolyMesh and SubD, in the archive's order
  std::vector<AlembicOutput> outputs;  // at least one
  std::vector<std::string> notes;      // "PATH: MESH: skipped, ..." for each mesh not archived
};
StatusOr<AlembicPlan> PlanAlembic(const std::string& path, bool deforming_only);

}  // namespace mcw
