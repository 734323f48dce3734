// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Alembic archives made for the tests from the shared real files.
#pragma once

#include <string>

#include "io/alembic.h"
#include "tests/test_util.h"

namespace mcw::test {

// The Houdini sphere twice (/sphere1/OUT, /sphere2/OUT): an archive with two
// deforming meshes. `break_second`: the second's first face names a vertex
// that does not exist (that mesh alone is bad input). False when the shared
// file is missing or not as expected.
inline bool WriteTwoMeshAbc(const std::string& out, bool break_second) {
  auto a = abc::Archive::Open(DataDir() + "/abc/abctest_houdini.abc");
  if (!a.ok()) return false;
  auto tree = abc::CopyTree(*a);
  if (!tree.ok() || tree->children.size() != 1 || tree->children[0].children.empty()) return false;
  tree->children.push_back(tree->children[0]);
  tree->children[1].name = "sphere2";
  if (break_second) {
    for (abc::WProperty& geom : tree->children[1].children[0].properties) {
      for (abc::WProperty& p : geom.children) {
        if (p.header.name == ".faceIndices" && !p.samples.empty() &&
            p.samples[0].bytes.size() >= 4) {
          p.samples[0].bytes[0] = p.samples[0].bytes[1] = char(0x7f);
        }
      }
    }
  }
  return abc::WriteArchive(out, false, a->metadata(), a->time_samplings(), *tree).ok();
}

}  // namespace mcw::test
