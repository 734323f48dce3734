// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Shared plumbing of the readers (internal to io/).
#pragma once

#include <string>
#include <vector>

#include "io/io.h"

namespace mcw {

// Holds what every reader reports about itself; a format fills it at open.
class BasicReader : public FrameReader {
 public:
  const std::string& path() const override { return path_; }
  uint32_t vertex_count() const override { return vertex_count_; }
  uint32_t frame_count() const override { return frame_count_; }
  bool has_mesh() const override { return has_mesh_; }
  const Mesh& mesh() const override { return mesh_; }
  const MeshAttributes& attributes() const override { return attributes_; }
  const SourceInfo& info() const override { return info_; }
  const std::vector<std::string>& warnings() const override { return warnings_; }

 protected:
  // Checks a read range against the frame count.
  Status CheckRange(uint32_t first, uint32_t count) const;

  std::string path_;
  uint32_t vertex_count_ = 0;
  uint32_t frame_count_ = 0;
  bool has_mesh_ = false;
  Mesh mesh_;
  MeshAttributes attributes_;
  SourceInfo info_;
  std::vector<std::string> warnings_;
};

// Fails naming file, frame and vertex at the first NaN or infinite coordinate.
Status CheckFinite(const std::string& file, uint32_t first_frame, uint32_t vertex_count,
                   const float* xyz, size_t frames);

// For a bare vertex cache (PC2/MDD): loads options.mesh_path, or NAME.obj beside
// the cache when no mesh is named, and checks its vertex count. The mesh's
// attributes and the OBJ's warnings come with it.
Status AttachMesh(const std::string& cache_path, uint32_t vertex_count, const OpenOptions& options,
                  Mesh* mesh, bool* has_mesh, MeshAttributes* attributes,
                  std::vector<std::string>* warnings);

}  // namespace mcw

namespace mcw {
class AtomicFile;
class AtomicDir;
// Frames per read of a writer streaming `reader`: the reader's preferred
// read when it has one (bounded to 256 MiB of floats), else frames_per_read
// bounded to 16 MiB of floats; at least one frame. The bound in bytes
// keeps a (possibly crafted) huge vertex count from sizing a buffer of
// many frames up front.
uint32_t StreamChunkFrames(const FrameReader& reader, uint32_t frames_per_read);
// Format writers used by WriteSequence; they stream `reader` into the open
// output, and copy frame 0 into `first_frame` (when given) as it passes.
Status WritePc2Frames(FrameReader& reader, AtomicFile& out, uint32_t frames_per_read,
                      std::vector<float>* first_frame = nullptr);
Status WriteMddFrames(FrameReader& reader, AtomicFile& out, uint32_t frames_per_read,
                      std::vector<float>* first_frame = nullptr);
Status WriteObjFrames(FrameReader& reader, AtomicDir& out);
// A .glb, or a .gltf with PATH-without-extension.bin beside it (io/gltf_write.cc).
Status WriteGltf(FrameReader& reader, const std::string& path, const WriteOptions& options);
// One OBJ file's text: the leading `mtllib`/`o` statements, the `v`, `vt`
// and `vn` tables, then the `f` lines (v, v/vt, v//vn or v/vt/vn by what the
// corner has) with the other statements at their face positions; floats in
// shortest round-trip form (float32 exact). `attributes` may be null.
std::string FormatObj(const Mesh& mesh, const MeshAttributes* attributes, const float* positions,
                      bool with_faces);
}  // namespace mcw
