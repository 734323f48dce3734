// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// mcw I/O: the sequence model and the readers and writers of animation caches.
//
// This is the one public header of the io library. A sequence is a mesh with
// fixed connectivity plus F frames of V float32 xyz positions. Readers stream:
// they deliver any frame range on demand (PC2/MDD by seek, OBJ folders file by
// file, glTF by evaluating the animation at that frame's time), so a consumer
// can run in memory proportional to the frames it holds, not to the file.
//
// Every function that touches a file reports failure as a Status whose message
// names the file and what is wrong. Nothing here throws.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "../base/status.h"  // relative: resolves in the source tree and installed

namespace mcw {

// Connectivity exactly as the source gave it: polygons of any size, in file
// order, vertex indices 0-based into the position arrays (vertex order kept).
struct Mesh {
  uint32_t vertex_count = 0;
  std::vector<uint32_t> face_offsets{
      0};  // CSR: face f is face_vertices[offsets[f] .. offsets[f+1])
  std::vector<uint32_t> face_vertices;

  size_t face_count() const { return face_offsets.size() - 1; }
  uint32_t face_size(size_t f) const { return face_offsets[f + 1] - face_offsets[f]; }
  const uint32_t* face(size_t f) const { return face_vertices.data() + face_offsets[f]; }
  void AddFace(const uint32_t* v, uint32_t n) {
    face_vertices.insert(face_vertices.end(), v, v + n);
    face_offsets.push_back(static_cast<uint32_t>(face_vertices.size()));
  }
  bool operator==(const Mesh& o) const = default;
};

// Static attributes of a mesh that the animation does not move, kept once per
// sequence so that a decode can write the asset back as the source had it.
// Per-corner arrays follow Mesh::face_vertices (corner c of face f is
// face_offsets[f] + c). Every part is optional: an empty table means the
// source had none of it.
struct MeshAttributes {
  static constexpr uint32_t kNone = 0xFFFFFFFFu;  // a corner without a value
  std::vector<float> uvs;                         // u v per value (OBJ `vt`, glTF TEXCOORD_0)
  std::vector<uint32_t> uv_corners;               // per corner: index into uvs / 2, or kNone
  std::vector<float> normals;                     // x y z per value (OBJ `vn`, glTF NORMAL)
  std::vector<uint32_t> normal_corners;           // per corner: index into normals / 3, or kNone

  // Named statements between faces, in source order: OBJ `mtllib`, `o`, `g`,
  // `usemtl`, `s` (value = the rest of the line, as written); a glTF
  // primitive's material name. `before_face` = how many faces precede it.
  enum class Kind : uint8_t {
    kMaterialLibrary = 0,
    kObject = 1,
    kGroup = 2,
    kMaterial = 3,
    kSmoothing = 4
  };
  struct Statement {
    uint32_t before_face = 0;
    Kind kind = Kind::kGroup;
    std::string value;
    bool operator==(const Statement& o) const = default;
  };
  std::vector<Statement> statements;

  bool empty() const { return uvs.empty() && normals.empty() && statements.empty(); }
  bool operator==(const MeshAttributes& o) const = default;
};

// Checks that every face has at least 3 corners and indexes a vertex < vertex_count.
Status ValidateMesh(const Mesh& mesh, const std::string& file);

enum class SourceFormat : uint8_t {
  kUnknown = 0,
  kPc2 = 1,
  kMdd = 2,
  kObjFrames = 3,
  kGltf = 4,
};
const char* SourceFormatName(SourceFormat f);

// What the source said about itself, kept so that a decode can restore it
// (the PC2 header, MDD frame times, OBJ frame file names).
struct SourceInfo {
  SourceFormat format = SourceFormat::kUnknown;
  double frame_rate = 0;      // frames per second; 0 when the source does not say
  float pc2_start_frame = 0;  // PC2 header fields
  float pc2_sample_rate = 1;
  std::vector<float> mdd_times;          // MDD: one time (seconds) per frame
  std::vector<std::string> frame_names;  // OBJ frames: base file names in frame order
  // Alembic: the frame times in seconds exactly as the source's doubles:
  // uniform (time_step > 0): frame f at time_start + f * time_step, and
  // frame_times empty; cyclic or acyclic: frame_times holds every frame's
  // time (F of them) and time_step is 0. An .mcw keeps them in META as
  // source.time_sampling (TimeSamplingText); HEAD's time table (mdd_times)
  // holds the cyclic/acyclic times rounded to float32.
  double time_step = 0, time_start = 0;
  std::vector<double> frame_times;
  bool operator==(const SourceInfo& o) const = default;
};

// The exact time sampling of `info` as one line, "" when it records none:
// "uniform STEP START" or "times T0 T1 ... T(F-1)", each number printed with
// 17 significant digits (so it reads back as the same double).
std::string TimeSamplingText(const SourceInfo& info);
// Parses TimeSamplingText's line for a sequence of `frames` frames into
// info's time_step/time_start/frame_times; false (info unchanged) when the
// text is malformed, a number is not finite, a uniform step is not > 0, or
// the time count is not `frames`.
bool ParseTimeSamplingText(const std::string& text, uint32_t frames, SourceInfo* info);

// A streaming source of frames. Not thread-safe: one consumer at a time.
class FrameReader {
 public:
  virtual ~FrameReader() = default;
  virtual const std::string& path() const = 0;
  virtual uint32_t vertex_count() const = 0;
  virtual uint32_t frame_count() const = 0;
  // Connectivity; has_mesh() is false for a bare PC2/MDD opened without a mesh.
  virtual bool has_mesh() const = 0;
  virtual const Mesh& mesh() const = 0;
  // The mesh's static attributes (UVs, normals, groups, materials); empty
  // when the source has none or the reader does not keep them.
  virtual const MeshAttributes& attributes() const {
    static const MeshAttributes kEmpty;
    return kEmpty;
  }
  virtual const SourceInfo& info() const = 0;
  // Warnings found while opening (e.g. an old Blender MDD), one line each.
  virtual const std::vector<std::string>& warnings() const = 0;
  // Reads frames [first, first + count) into out, count * V * 3 floats, frame
  // after frame, vertex after vertex, x y z. Fails on NaN/Inf or a short file.
  virtual Status ReadFrames(uint32_t first, uint32_t count, float* out) = 0;
  // How many frames one ReadFrames call should ask for, from a frame that is
  // a multiple of it, to read fastest (an .mcw: a batch of whole GOFs,
  // decoded in parallel straight into the caller's buffer); 0 = no
  // preference. The reader bounds it by its own memory bound (its frames
  // fit in that), so a streaming consumer may take it as its chunk.
  virtual uint32_t preferred_frames_per_read() const { return 0; }
};

// Which bytes an input is: its parts (a .pc2/.mdd and the mesh it would be
// opened with, every regular file of an OBJ frame folder, a .glb, a .gltf and
// the files its URIs name beside it), their total size, the newest mtime, and
// one XXH3-128 over each part's name, size and bytes in that order. An archive
// records it, so a rerun can tell a changed input from the one it was made of.
struct SourceIdentity {
  std::string name;  // base name of the input (NAME of NAME.pc2, a folder's name)
  std::string kind;  // "pc2", "mdd", "obj-frames", "glb" or "gltf"
  uint64_t bytes = 0;
  int64_t mtime_ns = 0;  // nanoseconds since 1970 (UTC) of the newest part
  std::string xxh3_128;  // 32 lower-case hex digits, high half first
  std::vector<std::string> parts;
};

// Options for opening any input.
struct OpenOptions {
  std::string mesh_path;  // OBJ giving the topology of a PC2/MDD ("" = NAME.obj beside it, if any)
  bool require_mesh = false;
  // glTF bake
  std::string clip;  // animation name; "" = the first
  int clip_index =
      -1;  // the animation at this position (0-based); when >= 0 it is used and `clip` ignored
  double fps = 30;
  bool weld = false;  // merge vertices whose whole trajectory is bit-identical
  // A clip longer than this is refused as bad input: its length comes from
  // key times, so a file of a few bytes could otherwise ask for days of
  // baking (the default is over 9 hours at 30 fps). Its frames x vertices
  // are bounded as well, to 2^31 vertex-frames.
  uint32_t max_bake_frames = 1'000'000;
};

// The identity of INPUT as OpenSequence(INPUT, options) would read it (reads
// every part once; fails when a part cannot be read or changes size).
StatusOr<SourceIdentity> IdentifySource(const std::string& input, const OpenOptions& options);

// Opens INPUT by its kind: NAME.pc2, NAME.mdd, a folder of OBJ frames, NAME.glb/.gltf.
StatusOr<std::unique_ptr<FrameReader>> OpenSequence(const std::string& path,
                                                    const OpenOptions& options = {});

StatusOr<std::unique_ptr<FrameReader>> OpenPc2(const std::string& path, const OpenOptions& options);
StatusOr<std::unique_ptr<FrameReader>> OpenMdd(const std::string& path, const OpenOptions& options);
StatusOr<std::unique_ptr<FrameReader>> OpenObjFrames(const std::string& dir);
StatusOr<std::unique_ptr<FrameReader>> OpenGltf(const std::string& path,
                                                const OpenOptions& options);

// What a glTF holds, read without baking anything (mcw info X.glb): its
// scenes, meshes, skins and animation clips, each in file order.
struct GltfContents {
  struct Scene {
    std::string name;
    uint32_t nodes = 0;  // root nodes
  };
  struct MeshEntry {
    std::string name;
    uint32_t primitives = 0;
    uint32_t vertices = 0;       // POSITION elements over its primitives
    uint32_t morph_targets = 0;  // the most of any primitive
    std::string compression;     // "" or the extension its primitives use
  };
  struct Skin {
    std::string name;
    uint32_t joints = 0;
  };
  struct Clip {
    std::string name;
    double duration_seconds = 0;  // its last key time (clips play from 0)
    uint32_t frames = 0;          // frames a bake at `fps` makes (as OpenGltf)
    uint32_t channels = 0;        // channels that move a node
  };
  bool binary = false;  // .glb
  std::string generator;
  int default_scene = -1;  // -1: the file names none
  double fps = 30;
  std::vector<Scene> scenes;
  std::vector<MeshEntry> meshes;
  std::vector<Skin> skins;
  std::vector<Clip> clips;
  std::vector<std::string> extensions_used, extensions_required;
};
// Reads PATH (.glb/.gltf) and lists what it holds; frame counts at `fps`.
StatusOr<GltfContents> InspectGltf(const std::string& path, double fps = 30);
// A clip's name as part of a file name (NAME.CLIP.mcw): letters, digits,
// '-', '_' and '.' kept ('.' not leading), anything else '_', at most 64
// bytes; "clipINDEX" when nothing of the name is left.
std::string ClipFileName(const std::string& clip, size_t index);

// An Alembic object path as part of a file name: ClipFileName of the path
// without its leading '/' ("/sphere1/OUT" -> "sphere1_OUT").
std::string AlembicMeshFileName(const std::string& object, size_t index);

// An OBJ file as a mesh: `v` positions (in order) and `f` faces (v, v/vt, v//vn,
// v/vt/vn, negative indices relative, polygons kept), with its attributes:
// `vt` (u v; a w other than 0 is warned about and not kept), `vn`, each
// corner's vt/vn, and `mtllib`/`o`/`g`/`usemtl`/`s` as written, at their face
// positions. Any other statement is counted into a warning per keyword; a
// corner's vt/vn beyond its table is an error.
struct ObjMesh {
  Mesh mesh;
  std::vector<float> positions;  // vertex_count * 3
  MeshAttributes attributes;
  std::vector<std::string> warnings;  // one line per kind of statement not kept
};
StatusOr<ObjMesh> ReadObj(const std::string& path);

// A whole sequence in memory (tests, small tools). Large consumers stream instead.
struct Sequence {
  Mesh mesh;
  bool has_mesh = false;
  MeshAttributes attributes;
  SourceInfo info;
  uint32_t vertex_count = 0;
  uint32_t frame_count = 0;
  std::vector<float> positions;  // frame_count * vertex_count * 3

  const float* frame(uint32_t f) const { return positions.data() + size_t(f) * vertex_count * 3; }
  float* frame(uint32_t f) { return positions.data() + size_t(f) * vertex_count * 3; }
};
StatusOr<Sequence> ReadAll(FrameReader& reader);

// A FrameReader over a Sequence held elsewhere (it must outlive the reader).
std::unique_ptr<FrameReader> MakeMemoryReader(const Sequence& sequence,
                                              std::string name = "<memory>");

// Output kinds, chosen from the path: .pc2, .mdd, .glb, .gltf (+ .bin beside
// it), or a folder (trailing '/', an existing directory, or no extension) of
// OBJ frames.
enum class OutputKind { kPc2, kMdd, kObjFrames, kGlb, kGltf };
StatusOr<OutputKind> OutputKindForPath(const std::string& path);

struct WriteOptions {
  bool overwrite = false;         // replace an existing output (never done unless asked)
  bool write_mesh = true;         // .pc2/.mdd: also write OUT.obj (needs a mesh)
  uint32_t frames_per_read = 64;  // streaming chunk
  bool meshopt = false;           // .glb/.gltf: compress the geometry with EXT_meshopt_compression
};

// Streams every frame of `reader` to `path`. A .glb/.gltf holds the mesh with
// the reader's static attributes (UVs, normals, material names) and the
// frames as morph targets driven by a weights animation (io/gltf_write.cc
// says how). The output appears atomically:
// written under a temporary name in the same folder, synced, then renamed; on
// any failure nothing is left behind.
Status WriteSequence(FrameReader& reader, const std::string& path,
                     const WriteOptions& options = {});

// Writes an OBJ mesh (positions + faces, and the attributes when given:
// `mtllib`, `vt`, `vn`, corners v/vt/vn, statements at their face positions) atomically.
Status WriteObj(const std::string& path, const Mesh& mesh, const float* positions, bool overwrite,
                const MeshAttributes* attributes = nullptr);

}  // namespace mcw
