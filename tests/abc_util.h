// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Alembic archives made for the tests from the shared real files.
#pragma once

#include <string>
#include <vector>

#include "io/alembic.h"
#include "tests/test_util.h"

namespace mcw::test {

// What the second sphere of WriteTwoMeshAbc is.
enum class SecondMesh {
  kDeforming,  // a copy of the first
  kBroken,     // its first face names a vertex that does not exist (that mesh alone is bad input)
  kStatic,     // every property of its object stores one sample: the first's sample 0
  kNoFaces,    // its .faceCounts and .faceIndices are empty
};

// Every property of a writer's tree with one sample, its first (a static object).
inline void KeepFirstSample(std::vector<abc::WProperty>* props) {
  for (abc::WProperty& p : *props) {
    KeepFirstSample(&p.children);
    if (p.header.type == abc::Property::Type::kCompound || p.samples.empty()) continue;
    p.samples.resize(1);
    p.header.num_samples = 1;
    p.header.first_changed = p.header.last_changed = 0;
  }
}

// The Houdini sphere twice (/sphere1/OUT, /sphere2/OUT): an archive with two
// meshes, the second as `second` says. False when the shared file is missing
// or not as expected.
inline bool WriteTwoMeshAbc(const std::string& out, SecondMesh second) {
  auto a = abc::Archive::Open(DataDir() + "/abc/abctest_houdini.abc");
  if (!a.ok()) return false;
  auto tree = abc::CopyTree(*a);
  if (!tree.ok() || tree->children.size() != 1 || tree->children[0].children.empty()) return false;
  tree->children.push_back(tree->children[0]);
  abc::WObject& sphere2 = tree->children[1];
  sphere2.name = "sphere2";
  if (second == SecondMesh::kStatic) {
    KeepFirstSample(&sphere2.properties);
    KeepFirstSample(&sphere2.children[0].properties);
  }
  for (abc::WProperty& geom : sphere2.children[0].properties) {
    for (abc::WProperty& p : geom.children) {
      const bool topology = p.header.name == ".faceIndices" || p.header.name == ".faceCounts";
      if (second == SecondMesh::kBroken && p.header.name == ".faceIndices" && !p.samples.empty() &&
          p.samples[0].bytes.size() >= 4) {
        p.samples[0].bytes[0] = p.samples[0].bytes[1] = char(0x7f);
      }
      if (second == SecondMesh::kNoFaces && topology)
        for (abc::Sample& s : p.samples) s.bytes.clear();
    }
  }
  return abc::WriteArchive(out, false, a->metadata(), a->time_samplings(), *tree).ok();
}

// Frame 0 of the mesh `object` of an Alembic archive as a read gives it
// (world space); empty when it cannot be read.
inline std::vector<float> AbcFirstFrame(const std::string& path, const std::string& object) {
  auto r = OpenAlembic(path, OpenOptions{}, AlembicOptions{object, false});
  if (!r.ok() || (*r)->frame_count() == 0) return {};
  std::vector<float> xyz(size_t((*r)->vertex_count()) * 3);
  if (!(*r)->ReadFrames(0, 1, xyz.data()).ok()) return {};
  return xyz;
}

}  // namespace mcw::test
