// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The Alembic writer: a tree of objects and properties into an Ogawa file
// (see alembic.h for the layout), and a sequence as one PolyMesh.
//
// Ogawa is written bottom-up: a group lists the positions of its children, so
// every child (a sample, a header block, a child group) is written before the
// group that holds it, and the root group comes last. The 16-byte header at
// the front names the root's position: it is written last (with the
// "frozen" byte that marks the file complete), into the temporary file
// before it is renamed into place, so the samples stream out in one pass.
// A sample payload identical to one already written (same key and size,
// anywhere in the file) is not written again: its block is shared, as
// Alembic's own writer does. Property headers always use 32-bit sizes and
// inline metadata (the reader also takes the compact forms of other writers).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <utility>

#include "io/alembic.h"
#include "io/endian.h"
#include "io/reader_base.h"

namespace mcw::abc {
namespace {

constexpr uint64_t kDataFlag = 0x8000000000000000ull;
constexpr int32_t kLibraryVersion = 10709;  // the Alembic release whose layout this follows

void PutU32(std::string* s, uint32_t v) {
  char b[4];
  StoreLE32(b, v);
  s->append(b, 4);
}
void PutU64(std::string* s, uint64_t v) {
  char b[8];
  StoreLE64(b, v);
  s->append(b, 8);
}
void PutF64(std::string* s, double v) { PutU64(s, std::bit_cast<uint64_t>(v)); }

// Writes the file front to back; the header's root position and "frozen"
// byte are written last (Finish), as Alembic's own writer does. Sample
// payloads go through SampleData(): one already written (same key and
// size) is not written again, its block is pointed at.
class OgawaWriter {
 public:
  explicit OgawaWriter(AtomicFile* out) : out_(out) {}
  uint64_t pos() const { return pos_; }

  // The header, not yet valid: magic, frozen 0 (still being written), version 1, root 0.
  Status Begin() {
    unsigned char h[16] = {'O', 'g', 'a', 'w', 'a', 0x00, 0x00, 0x01};
    pos_ = 16;
    return out_->Write(h, 16);
  }
  // Names the root group and marks the file complete (frozen 0xff).
  Status Finish(uint64_t root) {
    unsigned char r[8];
    StoreLE64(r, root);
    MCW_RETURN_IF_ERROR(out_->Overwrite(8, r, 8));
    const unsigned char frozen = 0xff;
    return out_->Overwrite(5, &frozen, 1);
  }
  // Writes one data block; returns its entry (empty data: the flag alone).
  StatusOr<uint64_t> Data(const void* a, size_t na, const void* b = nullptr, size_t nb = 0) {
    if (na + nb == 0) return kDataFlag;
    const uint64_t at = pos_;
    pos_ += 8 + na + nb;
    char size[8];
    StoreLE64(size, na + nb);
    MCW_RETURN_IF_ERROR(out_->Write(size, 8));
    if (na) MCW_RETURN_IF_ERROR(out_->Write(a, na));
    if (nb) MCW_RETURN_IF_ERROR(out_->Write(b, nb));
    return at | kDataFlag;
  }
  StatusOr<uint64_t> Data(const std::string& s) { return Data(s.data(), s.size()); }
  // A sample's key + payload, written once per distinct (key, size),
  // whatever the property or its pod (an int32 and a uint32 array of the
  // same bytes share one block, as in files of Alembic's own writer); an
  // empty payload is empty data (no key), as Alembic writes it.
  StatusOr<uint64_t> SampleData(const std::array<uint8_t, 16>& key, const std::string& bytes) {
    if (bytes.empty()) return kDataFlag;
    const SampleId id{key, bytes.size()};
    if (auto it = written_.find(id); it != written_.end()) return it->second;
    MCW_ASSIGN_OR_RETURN(uint64_t entry, Data(key.data(), 16, bytes.data(), bytes.size()));
    written_.emplace(id, entry);
    return entry;
  }
  // Writes one group of entries; returns its position (empty group: 0).
  StatusOr<uint64_t> Group(const std::vector<uint64_t>& children) {
    if (children.empty()) return uint64_t(0);
    const uint64_t at = pos_;
    pos_ += 8 + 8 * children.size();
    std::string g;
    PutU64(&g, children.size());
    for (uint64_t c : children) PutU64(&g, c);
    MCW_RETURN_IF_ERROR(out_->Write(g.data(), g.size()));
    return at;
  }

 private:
  using SampleId = std::pair<std::array<uint8_t, 16>, size_t>;
  AtomicFile* out_;
  uint64_t pos_ = 0;
  std::map<SampleId, uint64_t> written_;
};

std::string PropertyHeaders(const std::vector<Property>& props) {
  std::string h;
  for (const Property& p : props) {
    uint32_t info = uint32_t(p.type) | (2u << 2) | (0xffu << 20);
    if (p.type != Property::Type::kCompound) {
      info |= uint32_t(p.pod) << 4 | 0x200 | uint32_t(p.extent) << 12;
      if (p.time_sampling != 0) info |= 0x100;
      if (p.homogenous) info |= 0x400;
    }
    PutU32(&h, info);
    if (p.type != Property::Type::kCompound) {
      PutU32(&h, p.num_samples);
      PutU32(&h, p.first_changed);
      PutU32(&h, p.last_changed);
      if (p.time_sampling != 0) PutU32(&h, p.time_sampling);
    }
    PutU32(&h, uint32_t(p.name.size()));
    h += p.name;
    PutU32(&h, uint32_t(p.metadata.size()));
    h += p.metadata;
  }
  return h;
}

Status WriteProperty(OgawaWriter& w, const WProperty& p, uint64_t* entry, Property* header);

Status WriteCompound(OgawaWriter& w, const std::vector<WProperty>& props, uint64_t* entry) {
  std::vector<uint64_t> kids;
  std::vector<Property> headers;
  for (const WProperty& c : props) {
    uint64_t e = 0;
    headers.emplace_back();
    MCW_RETURN_IF_ERROR(WriteProperty(w, c, &e, &headers.back()));
    kids.push_back(e);
  }
  if (!props.empty()) {
    MCW_ASSIGN_OR_RETURN(uint64_t h, w.Data(PropertyHeaders(headers)));
    kids.push_back(h);
  }
  MCW_ASSIGN_OR_RETURN(*entry, w.Group(kids));
  return Status::Ok();
}

// One stored sample: its payload block (shared when written before) and,
// for an array, its dimensions (empty data for rank 1).
Status AddSample(OgawaWriter& w, const Property& p, const Sample& s, std::vector<uint64_t>* kids) {
  const std::array<uint8_t, 16> key = Murmur3x64_128(s.bytes.data(), s.bytes.size());
  MCW_ASSIGN_OR_RETURN(uint64_t d, w.SampleData(key, s.bytes));
  kids->push_back(d);
  if (p.type == Property::Type::kArray) {
    std::string dims;
    for (uint64_t v : s.dims) PutU64(&dims, v);
    MCW_ASSIGN_OR_RETURN(uint64_t dd, w.Data(dims));
    kids->push_back(dd);
  }
  return Status::Ok();
}

// Every sample produced in order, stored as Alembic's writer stores them:
// sample 0; a sample equal to the one before it is stored (as a repeat of
// that block) only once a later sample differs, and none before the first
// change; *header gets the first and last changed indices.
Status AddProducedSamples(OgawaWriter& w, const WProperty& p, std::vector<uint64_t>* kids,
                          Property* header) {
  header->first_changed = header->last_changed = 0;
  Sample s, prev;
  std::array<uint8_t, 16> prev_key{};
  for (uint32_t i = 0; i < p.header.num_samples; ++i) {
    MCW_RETURN_IF_ERROR(p.produce(i, &s));
    const std::array<uint8_t, 16> key = Murmur3x64_128(s.bytes.data(), s.bytes.size());
    if (i > 0 && key == prev_key && s.dims == prev.dims) continue;
    if (header->first_changed != 0) {
      for (uint32_t j = header->last_changed + 1; j < i; ++j)
        MCW_RETURN_IF_ERROR(AddSample(w, p.header, prev, kids));
    }
    MCW_RETURN_IF_ERROR(AddSample(w, p.header, s, kids));
    if (header->first_changed == 0) header->first_changed = i;
    header->last_changed = i;
    prev_key = key;
    std::swap(prev, s);
  }
  return Status::Ok();
}

// A scalar/array property: its stored samples (key + bytes, and dimensions
// for arrays), then its group; *header is the header as written.
Status WriteProperty(OgawaWriter& w, const WProperty& p, uint64_t* entry, Property* header) {
  *header = p.header;
  header->children.clear();
  if (p.header.type == Property::Type::kCompound) return WriteCompound(w, p.children, entry);
  std::vector<uint64_t> kids;
  if (p.produce) {
    MCW_RETURN_IF_ERROR(AddProducedSamples(w, p, &kids, header));
  } else {
    const uint32_t stored = p.header.StoredSamples();
    if (p.samples.size() < stored) {
      return InternalError("Alembic writer: " + p.header.name + " has " +
                           std::to_string(p.samples.size()) + " samples for " +
                           std::to_string(stored) + " stored");
    }
    for (uint32_t i = 0; i < stored; ++i)
      MCW_RETURN_IF_ERROR(AddSample(w, p.header, p.samples[i], &kids));
  }
  MCW_ASSIGN_OR_RETURN(*entry, w.Group(kids));
  return Status::Ok();
}

// An object: its properties, its children, then the children's headers and
// 32 bytes of (unused, zero) hashes.
Status WriteObject(OgawaWriter& w, const WObject& o, uint64_t* entry) {
  std::vector<uint64_t> kids(1);
  MCW_RETURN_IF_ERROR(WriteCompound(w, o.properties, &kids[0]));
  std::string headers;
  for (const WObject& c : o.children) {
    uint64_t e = 0;
    MCW_RETURN_IF_ERROR(WriteObject(w, c, &e));
    kids.push_back(e);
    PutU32(&headers, uint32_t(c.name.size()));
    headers += c.name;
    headers.push_back(char(0xff));
    PutU32(&headers, uint32_t(c.metadata.size()));
    headers += c.metadata;
  }
  headers.append(32, '\0');
  MCW_ASSIGN_OR_RETURN(uint64_t h, w.Data(headers));
  kids.push_back(h);
  MCW_ASSIGN_OR_RETURN(*entry, w.Group(kids));
  return Status::Ok();
}

WProperty CopyProperty(const Archive& a, const Property& p, Status* status) {
  WProperty w;
  w.header = p;
  w.header.children.clear();
  if (p.type == Property::Type::kCompound) {
    for (const Property& c : p.children) w.children.push_back(CopyProperty(a, c, status));
    return w;
  }
  // One sample per stored one: stored j > 0 is read by sample first_changed + j - 1.
  const uint32_t stored = p.StoredSamples();
  for (uint32_t j = 0; j < stored && status->ok(); ++j) {
    auto s = a.ReadSample(p, j == 0 ? 0 : p.first_changed + j - 1);
    if (!s.ok()) {
      *status = s.status();
      break;
    }
    w.samples.push_back(std::move(*s));
  }
  return w;
}

WObject CopyObject(const Archive& a, const Object& o, Status* status) {
  WObject w;
  w.name = o.name;
  w.metadata = o.metadata;
  for (const Property& c : o.properties.children)
    w.properties.push_back(CopyProperty(a, c, status));
  for (const Object& c : o.children) w.children.push_back(CopyObject(a, c, status));
  return w;
}

}  // namespace

StatusOr<WObject> CopyTree(const Archive& archive) {
  Status status = Status::Ok();
  WObject top = CopyObject(archive, archive.top(), &status);
  MCW_RETURN_IF_ERROR(status);
  return top;
}

namespace {

// The whole file through `w`, the root group last.
Status WriteAll(OgawaWriter& w, const std::string& metadata,
                const std::vector<TimeSampling>& samplings, const WObject& top) {
  MCW_RETURN_IF_ERROR(w.Begin());
  std::vector<uint64_t> root(6);
  char v[4];
  StoreLE32(v, 0);
  MCW_ASSIGN_OR_RETURN(root[0], w.Data(v, 4));
  StoreLE32(v, uint32_t(kLibraryVersion));
  MCW_ASSIGN_OR_RETURN(root[1], w.Data(v, 4));
  MCW_RETURN_IF_ERROR(WriteObject(w, top, &root[2]));
  MCW_ASSIGN_OR_RETURN(root[3], w.Data(metadata));
  std::string ts;
  for (const TimeSampling& t : samplings) {
    PutU32(&ts, t.max_samples);
    PutF64(&ts, t.time_per_cycle);
    PutU32(&ts, uint32_t(t.times.size()));
    for (double x : t.times) PutF64(&ts, x);
  }
  MCW_ASSIGN_OR_RETURN(root[4], w.Data(ts));
  MCW_ASSIGN_OR_RETURN(root[5], w.Data(std::string()));
  MCW_ASSIGN_OR_RETURN(uint64_t at, w.Group(root));
  return w.Finish(at);
}

}  // namespace

Status WriteArchive(const std::string& path, bool overwrite, const std::string& metadata,
                    const std::vector<TimeSampling>& samplings, const WObject& top) {
  MCW_ASSIGN_OR_RETURN(AtomicFile out, AtomicFile::Create(path, overwrite));
  OgawaWriter w(&out);
  MCW_RETURN_IF_ERROR(WriteAll(w, metadata, samplings, top));
  return out.Commit();
}

namespace {

WProperty Leaf(Property::Type type, const std::string& name, Pod pod, uint8_t extent,
               uint32_t samples, uint32_t stored, uint32_t ts, const std::string& metadata) {
  WProperty w;
  Property& p = w.header;
  p.type = type;
  p.name = name;
  p.pod = pod;
  p.extent = extent;
  p.num_samples = samples;
  p.time_sampling = ts;
  p.metadata = metadata;
  // Stored samples 0..stored-1 read samples 0..stored-1; later ones repeat the last.
  p.first_changed = stored <= 1 ? 0 : 1;
  p.last_changed = stored <= 1 ? 0 : stored - 1;
  p.homogenous = type == Property::Type::kArray;
  return w;
}

Sample Int32Sample(const std::vector<uint32_t>& v) {
  Sample s;
  s.bytes.resize(v.size() * 4);
  for (size_t i = 0; i < v.size(); ++i) StoreLE32(s.bytes.data() + 4 * i, v[i]);
  return s;
}

// An indexed, face-varying geometry parameter (uv, N) from per-corner value
// indices in mcw's winding; absent (false) when a corner has no value.
bool IndexedParam(const std::string& name, const std::vector<float>& values,
                  const std::vector<uint32_t>& corners, uint32_t extent, const Mesh& mesh,
                  uint32_t frames, WProperty* out) {
  if (values.empty() || corners.size() != mesh.face_vertices.size()) return false;
  std::vector<uint32_t> index;
  for (size_t f = 0; f < mesh.face_count(); ++f) {
    const uint32_t n = mesh.face_size(f), base = mesh.face_offsets[f];
    for (uint32_t k = n; k-- > 0;) {
      const uint32_t c = corners[base + k];
      if (c == MeshAttributes::kNone || size_t(c) * extent >= values.size()) return false;
      index.push_back(c);
    }
  }
  const std::string pod = "podName=float32_t;podExtent=" + std::to_string(extent);
  out->header.type = Property::Type::kCompound;
  out->header.name = name;
  out->header.metadata = "isGeomParam=true;" + pod + ";geoScope=fvr";
  WProperty vals =
      Leaf(Property::Type::kArray, ".vals", Pod::kFloat32, uint8_t(extent), frames, 1, 1, "");
  Sample v;
  v.bytes.resize(values.size() * 4);
  for (size_t i = 0; i < values.size(); ++i) StoreLEFloat(v.bytes.data() + 4 * i, values[i]);
  vals.samples.push_back(std::move(v));
  WProperty idx = Leaf(Property::Type::kArray, ".indices", Pod::kUint32, 1, frames, 1, 1, "");
  idx.samples.push_back(Int32Sample(index));
  out->children = {std::move(vals), std::move(idx)};
  return true;
}

// Time sampling 1, the frames' times: the source's own when it kept them
// (an Alembic uniform sampling as its step and start; cyclic or acyclic
// ones, exactly, as acyclic; an MDD's float32 times as acyclic), else
// uniform at the source's frame rate (30 fps when unknown) from time 0.
TimeSampling FrameSampling(const SourceInfo& info, uint32_t frames) {
  if (info.time_step > 0) return TimeSampling{frames, info.time_step, {info.time_start}};
  TimeSampling acyclic{frames, kAcyclicTimePerCycle, {}};
  if (info.frame_times.size() == frames) {
    acyclic.times = info.frame_times;
    return acyclic;
  }
  if (info.mdd_times.size() == frames) {
    acyclic.times.assign(info.mdd_times.begin(), info.mdd_times.end());
    return acyclic;
  }
  const double fps = info.frame_rate > 0 ? info.frame_rate : 30.0;
  return TimeSampling{frames, 1.0 / fps, {0.0}};
}

}  // namespace

}  // namespace mcw::abc

namespace mcw {

Status WriteAlembic(FrameReader& reader, const std::string& path, const WriteOptions& options) {
  using namespace abc;
  if (!reader.has_mesh())
    return InvalidArgumentError(path + ": an Alembic output needs the mesh's faces (give --mesh)");
  const uint32_t V = reader.vertex_count(), F = reader.frame_count();
  const Mesh& mesh = reader.mesh();
  // Faces back to Alembic's clockwise order.
  std::vector<uint32_t> counts, indices;
  for (size_t f = 0; f < mesh.face_count(); ++f) {
    const uint32_t n = mesh.face_size(f);
    counts.push_back(n);
    for (uint32_t k = n; k-- > 0;) indices.push_back(mesh.face(f)[k]);
  }
  std::vector<TimeSampling> samplings = {TimeSampling{1, 1.0, {0.0}},
                                         FrameSampling(reader.info(), F)};
  // P streams from the reader in chunks; .selfBnds comes from the same frames.
  const uint32_t chunk =
      std::min(StreamChunkFrames(reader, options.frames_per_read), std::max<uint32_t>(F, 1));
  std::vector<float> buf;
  uint32_t buf_first = 0, buf_count = 0;
  std::vector<double> bounds(size_t(F) * 6);
  auto frame = [&](uint32_t f, const float** out) -> Status {
    if (f < buf_first || f >= buf_first + buf_count) {
      buf_first = f - f % chunk;
      buf_count = std::min(chunk, F - buf_first);
      buf.resize(size_t(buf_count) * V * 3);
      MCW_RETURN_IF_ERROR(reader.ReadFrames(buf_first, buf_count, buf.data()));
    }
    *out = buf.data() + size_t(f - buf_first) * V * 3;
    return Status::Ok();
  };
  WProperty p = Leaf(Property::Type::kArray, "P", Pod::kFloat32, 3, F, F, 1,
                     "geoScope=vtx;interpretation=point");
  p.produce = [&](uint32_t i, Sample* s) -> Status {
    const float* xyz = nullptr;
    MCW_RETURN_IF_ERROR(frame(i, &xyz));
    s->bytes.resize(size_t(V) * 12);
    double* b = &bounds[size_t(i) * 6];
    for (int k = 0; k < 3; ++k) b[k] = INFINITY, b[3 + k] = -INFINITY;
    for (size_t v = 0; v < size_t(V) * 3; ++v) {
      StoreLEFloat(s->bytes.data() + 4 * v, xyz[v]);
      b[v % 3] = std::min<double>(b[v % 3], xyz[v]);
      b[3 + v % 3] = std::max<double>(b[3 + v % 3], xyz[v]);
    }
    s->dims.clear();
    return Status::Ok();
  };
  WProperty bnds =
      Leaf(Property::Type::kScalar, ".selfBnds", Pod::kFloat64, 6, F, F, 1, "interpretation=box");
  bnds.produce = [&](uint32_t i, Sample* s) -> Status {
    s->bytes.clear();
    for (int k = 0; k < 6; ++k) PutF64(&s->bytes, bounds[size_t(i) * 6 + k]);
    return Status::Ok();
  };
  WProperty fi = Leaf(Property::Type::kArray, ".faceIndices", Pod::kInt32, 1, F, 1, 1, "");
  fi.samples.push_back(Int32Sample(indices));
  WProperty fc = Leaf(Property::Type::kArray, ".faceCounts", Pod::kInt32, 1, F, 1, 1, "");
  fc.samples.push_back(Int32Sample(counts));
  WProperty geom;
  geom.header.type = Property::Type::kCompound;
  geom.header.name = ".geom";
  geom.header.metadata =
      "schema=AbcGeom_PolyMesh_v1;schemaBaseType=AbcGeom_GeomBase_v1;schemaObjTitle=AbcGeom_"
      "PolyMesh_v1:.geom";
  geom.children = {std::move(p), std::move(bnds), std::move(fi), std::move(fc)};
  // UVs and normals, when every corner has one (kept once, as sample 0 of F).
  const MeshAttributes& at = reader.attributes();
  WProperty uv, n;
  if (IndexedParam("uv", at.uvs, at.uv_corners, 2, mesh, F, &uv))
    geom.children.push_back(std::move(uv));
  if (IndexedParam("N", at.normals, at.normal_corners, 3, mesh, F, &n))
    geom.children.push_back(std::move(n));
  WObject object;
  object.name = BaseName(StripExtension(path));
  if (object.name.empty()) object.name = "mesh";
  object.metadata =
      "schema=AbcGeom_PolyMesh_v1;schemaBaseType=AbcGeom_GeomBase_v1;schemaObjTitle=AbcGeom_"
      "PolyMesh_v1:.geom";
  object.properties.push_back(std::move(geom));
  WObject top;
  top.name = "ABC";
  top.children.push_back(std::move(object));
  const std::string metadata =
      "_ai_Application=mcw;_ai_Description=written by mcw from " + BaseName(reader.path());
  return WriteArchive(path, options.overwrite, metadata, samplings, top);
}

}  // namespace mcw
