// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// WriteSequence: streams a reader into a .pc2, .mdd, .abc, OBJ frame folder or glTF.
#include <algorithm>
#include <vector>

#include "io/alembic.h"
#include "io/file.h"
#include "io/reader_base.h"

namespace mcw {

uint32_t StreamChunkFrames(const FrameReader& reader, uint32_t frames_per_read) {
  const uint64_t frame_bytes = std::max<uint64_t>(1, uint64_t(reader.vertex_count()) * 12);
  const uint32_t preferred = reader.preferred_frames_per_read();
  const uint64_t frames =
      preferred > 0 ? std::min<uint64_t>(preferred, (uint64_t(256) << 20) / frame_bytes)
                    : std::min<uint64_t>(frames_per_read, (uint64_t(16) << 20) / frame_bytes);
  return uint32_t(std::max<uint64_t>(1, frames));
}

Status WriteSequence(FrameReader& reader, const std::string& path, const WriteOptions& options) {
  if (Extension(path) == ".abc") return WriteAlembic(reader, path, options);
  MCW_ASSIGN_OR_RETURN(OutputKind kind, OutputKindForPath(path));
  const uint32_t chunk = std::max<uint32_t>(1, options.frames_per_read);
  if (kind == OutputKind::kGlb || kind == OutputKind::kGltf)
    return WriteGltf(reader, path, options);
  if (kind == OutputKind::kObjFrames) {
    MCW_ASSIGN_OR_RETURN(AtomicDir dir, AtomicDir::Create(path, options.overwrite));
    MCW_RETURN_IF_ERROR(WriteObjFrames(reader, dir));
    return dir.Commit();
  }
  // A vertex cache carries no faces: the mesh goes beside it as OUT.obj,
  // holding frame 0 as positions. Both are checked for clobbering first so a
  // refusal leaves nothing half-written.
  bool with_mesh = options.write_mesh && reader.has_mesh();
  const std::string mesh_path = StripExtension(path) + ".obj";
  if (with_mesh && !options.overwrite && PathExists(mesh_path)) {
    // An OBJ with exactly this topology and these attributes is already
    // there (typically the mesh the input was read with): it serves as it is.
    auto existing = ReadObj(mesh_path);
    if (!existing.ok() || existing->mesh != reader.mesh() ||
        existing->attributes != reader.attributes()) {
      return InvalidArgumentError(mesh_path +
                                  ": exists with another mesh (pass --force to overwrite)");
    }
    with_mesh = false;
  }
  MCW_ASSIGN_OR_RETURN(AtomicFile out, AtomicFile::Create(path, options.overwrite));
  // Frame 0 is kept as it streams past: reading it again afterwards could
  // cost a decode of its GOFs again (an .mcw keeps only the last ones).
  std::vector<float> frame0;
  if (kind == OutputKind::kPc2) {
    MCW_RETURN_IF_ERROR(WritePc2Frames(reader, out, chunk, with_mesh ? &frame0 : nullptr));
  } else {
    MCW_RETURN_IF_ERROR(WriteMddFrames(reader, out, chunk, with_mesh ? &frame0 : nullptr));
  }
  if (with_mesh) {
    if (frame0.size() != size_t(reader.vertex_count()) * 3) {
      frame0.resize(size_t(reader.vertex_count()) * 3);
      MCW_RETURN_IF_ERROR(reader.ReadFrames(0, 1, frame0.data()));
    }
    MCW_ASSIGN_OR_RETURN(AtomicFile mesh_out, AtomicFile::Create(mesh_path, options.overwrite));
    std::string text = FormatObj(reader.mesh(), &reader.attributes(), frame0.data(), true);
    MCW_RETURN_IF_ERROR(mesh_out.Write(text.data(), text.size()));
    MCW_RETURN_IF_ERROR(out.Commit());
    return mesh_out.Commit();
  }
  return out.Commit();
}

}  // namespace mcw
