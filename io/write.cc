// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// WriteSequence: streams a reader into a .pc2, .mdd or OBJ frame folder.
#include <vector>

#include "io/file.h"
#include "io/reader_base.h"

namespace mcw {

Status WriteSequence(FrameReader& reader, const std::string& path, const WriteOptions& options) {
  MCW_ASSIGN_OR_RETURN(OutputKind kind, OutputKindForPath(path));
  const uint32_t chunk = std::max<uint32_t>(1, options.frames_per_read);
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
    // An OBJ with exactly this topology is already there (typically the mesh
    // the input was read with): it serves as it is.
    auto existing = ReadObj(mesh_path);
    if (!existing.ok() || existing->mesh != reader.mesh()) {
      return InvalidArgumentError(mesh_path + ": exists with another mesh (pass --force to overwrite)");
    }
    with_mesh = false;
  }
  MCW_ASSIGN_OR_RETURN(AtomicFile out, AtomicFile::Create(path, options.overwrite));
  if (kind == OutputKind::kPc2) {
    MCW_RETURN_IF_ERROR(WritePc2Frames(reader, out, chunk));
  } else {
    MCW_RETURN_IF_ERROR(WriteMddFrames(reader, out, chunk));
  }
  if (with_mesh) {
    std::vector<float> frame0(size_t(reader.vertex_count()) * 3);
    MCW_RETURN_IF_ERROR(reader.ReadFrames(0, 1, frame0.data()));
    MCW_ASSIGN_OR_RETURN(AtomicFile mesh_out, AtomicFile::Create(mesh_path, options.overwrite));
    std::string text = FormatObj(reader.mesh(), frame0.data(), true);
    MCW_RETURN_IF_ERROR(mesh_out.Write(text.data(), text.size()));
    MCW_RETURN_IF_ERROR(out.Commit());
    return mesh_out.Commit();
  }
  return out.Commit();
}

}  // namespace mcw
