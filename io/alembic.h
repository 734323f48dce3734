// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Alembic (.abc) archives in the Ogawa container: the layers under the
// FrameReader (internal to io/ and its tests).
//
// Ogawa, little-endian: a 16-byte header "Ogawa", frozen byte (0xff), version
// 0x00 0x01, u64 position of the root group. A group at P is u64 n then n u64
// child entries; an entry with the top bit set is data (its low 63 bits the
// position of u64 size + size bytes), otherwise a group. Position 0 is an empty
// group / empty data.
//
// Alembic on Ogawa: the root group holds [file version, library version,
// top object, archive metadata, time samplings, indexed metadata]. An object
// group is [properties, child objects..., child headers + 32 hash bytes]; a
// compound property group is [child properties..., property headers]; a
// scalar property group holds one data per stored sample, an array property
// two (the sample, then its dimensions). A sample's data starts with its
// 16-byte key, the MurmurHash3 x64 128 of the rest.
//
// Every offset and size read is checked against the file size before use; the
// tree is walked at most kMaxDepth levels deep, and its node count and the
// header bytes parsed for it are bounded by the file size (a shared subtree
// counts once per use), so a crafted file can make neither a cycle nor an
// exponential DAG nor a huge allocation.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "io/alembic_plan.h"
#include "io/endian.h"
#include "io/file.h"
#include "io/io.h"

namespace mcw {

// Alembic reading options beyond OpenOptions (whose `clip` names the mesh
// when OpenSequence opens an .abc).
struct AlembicOptions {
  std::string object;  // full path of the mesh ("" = the only deforming one, else the only one)
  bool local = false;  // positions object-local instead of world space (parent Xforms applied)
};
// An Alembic archive (Ogawa only): one PolyMesh or SubD whose connectivity is
// fixed, P per sample as frames (conventions in io/alembic_geom.cc).
// options.max_bake_frames bounds its sample count.
StatusOr<std::unique_ptr<FrameReader>> OpenAlembic(const std::string& path,
                                                   const OpenOptions& options,
                                                   const AlembicOptions& alembic);
// The object tree, meshes, samples and time samplings of an Alembic archive,
// and what an encode with no --object writes of it, as text. `plan`, when
// given, gets that PlanAlembic(path, false), made from the same open archive
// (its error where it has nothing to write; the text says why).
StatusOr<std::string> DescribeAlembic(const std::string& path,
                                      StatusOr<AlembicPlan>* plan = nullptr);
// Writes an Ogawa Alembic file: one PolyMesh named after the output, P and
// .selfBnds per frame, the faces (clockwise, as Alembic keeps them), UVs and
// normals when every corner has one, a uniform time sampling at the
// source's frame rate (30 fps when it has none) from time 0 unless the
// source kept its frame times (SourceInfo: an Alembic sampling exactly,
// uniform as uniform, cyclic/acyclic as acyclic; MDD times as acyclic), archive
// metadata naming mcw as the writer. Needs a mesh. WriteSequence calls it
// for an OUT.abc.
Status WriteAlembic(FrameReader& reader, const std::string& path, const WriteOptions& options = {});

}  // namespace mcw

namespace mcw::abc {

inline uint64_t LoadLE64(const void* p) {
  const unsigned char* b = static_cast<const unsigned char*>(p);
  return uint64_t(LoadLE32(b)) | uint64_t(LoadLE32(b + 4)) << 32;
}
inline void StoreLE64(void* p, uint64_t v) {
  unsigned char* b = static_cast<unsigned char*>(p);
  StoreLE32(b, static_cast<uint32_t>(v));
  StoreLE32(b + 4, static_cast<uint32_t>(v >> 32));
}

// MurmurHash3 x64 128, seed 0, as the Alembic keys use it: h1 then h2, each
// little-endian.
std::array<uint8_t, 16> Murmur3x64_128(const void* data, size_t size);

// Alembic plain-old-data types (the numbering of the format).
enum class Pod : uint8_t {
  kBool = 0,
  kUint8 = 1,
  kInt8 = 2,
  kUint16 = 3,
  kInt16 = 4,
  kUint32 = 5,
  kInt32 = 6,
  kUint64 = 7,
  kInt64 = 8,
  kFloat16 = 9,
  kFloat32 = 10,
  kFloat64 = 11,
  kString = 12,
  kWstring = 13,
};
const char* PodName(Pod p);
// Bytes of one value (strings: 1, wstrings: 4).
uint32_t PodBytes(Pod p);

// "k=v;k=v" metadata; Get returns "" for a missing key.
std::string MetaGet(const std::string& meta, const std::string& key);

// The time per cycle that marks an acyclic sampling (the format's constant).
inline constexpr double kAcyclicTimePerCycle = std::numeric_limits<double>::max() / 32.0;

// One time sampling of the archive.
struct TimeSampling {
  uint32_t max_samples = 0;
  double time_per_cycle = 1;
  std::vector<double> times;  // per cycle (uniform: one; acyclic: every time)
  bool acyclic() const;
  bool uniform() const { return !acyclic() && times.size() == 1; }
  const char* KindName() const;
  // Time of sample i (acyclic: i must be < times.size(); the last otherwise).
  double TimeOf(uint32_t i) const;
};

struct Property {
  enum class Type : uint8_t { kCompound = 0, kScalar = 1, kArray = 2 };
  Type type = Type::kCompound;
  std::string name, metadata;
  Pod pod = Pod::kUint8;
  uint8_t extent = 1;
  bool homogenous = false;
  uint32_t num_samples = 0, first_changed = 0, last_changed = 0, time_sampling = 0;
  uint64_t group = 0;              // the property's Ogawa group entry
  std::vector<Property> children;  // compound only

  const Property* Find(const std::string& child) const;
  // How many samples the file stores (repeats at either end are not stored).
  uint32_t StoredSamples() const;
  // The stored sample that sample i reads.
  uint32_t StoredIndex(uint32_t i) const;
};

struct Object {
  std::string name, full_name, metadata;
  Property properties;  // the object's top compound
  std::vector<Object> children;
  std::string Schema() const { return MetaGet(metadata, "schema"); }
};

// A sample as stored: key, payload bytes and (arrays) dimensions.
struct Sample {
  std::array<uint8_t, 16> key{};
  std::string bytes;
  std::vector<uint64_t> dims;  // empty for scalars and rank-1 arrays read from size
  uint32_t stored_index = 0;
  uint64_t entry = 0;  // read: the Ogawa entry of its data (samples stored once share one)
};

class Archive {
 public:
  static constexpr int kMaxDepth = 64;
  // Opens PATH; refuses HDF5 Alembic and anything that is not an Ogawa file.
  static StatusOr<Archive> Open(const std::string& path);

  const std::string& path() const { return file_.path(); }
  uint64_t file_size() const { return file_.size(); }
  int32_t file_version() const { return file_version_; }
  int32_t library_version() const { return library_version_; }
  const std::string& metadata() const { return metadata_; }
  const std::vector<TimeSampling>& time_samplings() const { return time_samplings_; }
  const Object& top() const { return top_; }

  // Sample i of a scalar or array property (i < num_samples).
  StatusOr<Sample> ReadSample(const Property& p, uint32_t i) const;
  // Sample i as `count` values of T (checks pod size and value count).
  const TimeSampling& SamplingOf(const Property& p) const;

 private:
  Status ParseRoot();
  Status ParseObject(uint64_t group, Object* o, int depth);
  Status ParseCompound(uint64_t group, Property* p, const std::string& where, int depth);
  Status ParsePropertyHeaders(const std::string& data, std::vector<Property>* out,
                              const std::string& where);
  Status ParseObjectHeaders(const std::string& data, std::vector<Object>* out,
                            const std::string& parent);
  Status ReadGroup(uint64_t entry, std::vector<uint64_t>* children) const;
  Status ReadData(uint64_t entry, std::string* out, uint64_t max_bytes) const;
  // Counts tree nodes and the header bytes parsed for them against budgets
  // linear in the file size (a shared subtree is parsed once per use).
  Status Charge(uint64_t nodes, uint64_t bytes = 0);
  Status Bad(const std::string& what) const;

  InputFile file_;
  int32_t file_version_ = 0, library_version_ = 0;
  std::string metadata_;
  std::vector<TimeSampling> time_samplings_;
  std::vector<std::string> indexed_metadata_;
  Object top_;
  uint64_t nodes_ = 0, node_budget_ = 0, bytes_ = 0, byte_budget_ = 0;
  // The last sampled property's group entries: reading frame after frame
  // of P must not reread its 2F entries each time.
  mutable uint64_t cached_group_ = 0;
  mutable std::vector<uint64_t> cached_children_;
};

// A 4x4 double matrix in Alembic's (Imath's) row-vector convention: p' = p * M.
using Matrix = std::array<double, 16>;
Matrix Identity();
Matrix Multiply(const Matrix& a, const Matrix& b);  // a * b
// The local matrix of an Xform object at time t (identity when it has no ops),
// and whether it inherits its parent's transform.
Status XformAt(const Archive& archive, const Object& xform, double t, Matrix* m, bool* inherits);

// One PolyMesh or SubD of an archive, as mcw sees it.
struct MeshEntry {
  const Object* object = nullptr;
  std::vector<const Object*> ancestors;  // root first, the mesh's parent last
  std::string schema;                    // "PolyMesh" or "SubD"
  const Property* geom = nullptr;        // the ".geom" compound
  uint32_t samples = 0;                  // of P
  bool deforming = false;                // P or an ancestor Xform has more than one stored sample
};
// Every PolyMesh and SubD below the top object; other schemas (curves,
// points, NURBS, cameras, lights...) go to `skipped` as "PATH (schema)".
void ListMeshes(const Archive& archive, std::vector<MeshEntry>* meshes,
                std::vector<std::string>* skipped);

// The writer's tree: a property header (Property's fields, children aside)
// with either its stored samples (`samples`, as the header's first/last
// changed indices say) or every sample produced on demand in order
// (`produce`, samples 0 .. num_samples-1: the writer then stores them as
// Alembic's own writer does, a sample equal to the one before it only
// once a later one differs, and sets the changed indices). Keys are
// computed from the bytes; identical payloads (same key and size) are
// stored once in the whole file, every use pointing at that block.
struct WProperty {
  Property header;
  std::vector<Sample> samples;
  std::function<Status(uint32_t index, Sample* out)> produce;
  std::vector<WProperty> children;  // compound only
};
struct WObject {
  std::string name, metadata;
  std::vector<WProperty> properties;  // the object's top compound
  std::vector<WObject> children;
};
// The whole tree of an archive with every stored sample read (for re-emitting).
StatusOr<WObject> CopyTree(const Archive& archive);
// Writes an Ogawa Alembic file atomically: archive metadata, time samplings
// (index 0 first), the top object's tree, in one pass (the header's root
// position is filled in last).
Status WriteArchive(const std::string& path, bool overwrite, const std::string& metadata,
                    const std::vector<TimeSampling>& samplings, const WObject& top);

// The digest as 32 lower-case hex digits.
std::string KeyHex(const std::array<uint8_t, 16>& key);

}  // namespace mcw::abc
