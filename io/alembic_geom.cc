// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The Alembic geometry layer: MurmurHash3 keys, Xform matrices, the list of
// meshes, the FrameReader of one PolyMesh/SubD and the `mcw info` text.
//
// Conventions kept here: Alembic stores faces clockwise, mcw counter-clockwise,
// so every face is read in reverse corner order (and written back reversed).
// Positions are in world space unless AlembicOptions::local: the ancestors'
// Xforms are evaluated at each P sample's time (the Xform sample at or before
// it) and applied in double precision, then rounded to float32. A static
// mesh (P and every ancestor Xform store one sample) is one frame: its sample
// 0, at that sample's time, however many times P repeats it.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "io/alembic.h"
#include "io/alembic_plan.h"
#include "io/endian.h"
#include "io/reader_base.h"

namespace mcw::abc {
namespace {

inline uint64_t Rotl(uint64_t x, int r) { return (x << r) | (x >> (64 - r)); }
inline uint64_t Fmix(uint64_t k) {
  k ^= k >> 33;
  k *= 0xff51afd7ed558ccdull;
  k ^= k >> 33;
  k *= 0xc4ceb9fe1a85ec53ull;
  k ^= k >> 33;
  return k;
}

std::string Hex(const std::array<uint8_t, 16>& k) {
  static const char* d = "0123456789abcdef";
  std::string s;
  for (uint8_t b : k) {
    s.push_back(d[b >> 4]);
    s.push_back(d[b & 15]);
  }
  return s;
}

}  // namespace

std::array<uint8_t, 16> Murmur3x64_128(const void* data, size_t size) {
  const uint64_t c1 = 0x87c37b91114253d5ull, c2 = 0x4cf5ad432745937full;
  const auto* p = static_cast<const unsigned char*>(data);
  uint64_t h1 = 0, h2 = 0;
  const size_t blocks = size / 16;
  for (size_t i = 0; i < blocks; ++i) {
    uint64_t k1 = LoadLE64(p + i * 16), k2 = LoadLE64(p + i * 16 + 8);
    k1 *= c1;
    k1 = Rotl(k1, 31);
    k1 *= c2;
    h1 ^= k1;
    h1 = Rotl(h1, 27);
    h1 += h2;
    h1 = h1 * 5 + 0x52dce729;
    k2 *= c2;
    k2 = Rotl(k2, 33);
    k2 *= c1;
    h2 ^= k2;
    h2 = Rotl(h2, 31);
    h2 += h1;
    h2 = h2 * 5 + 0x38495ab5;
  }
  const unsigned char* tail = p + blocks * 16;
  const size_t rest = size & 15;
  uint64_t k1 = 0, k2 = 0;
  for (size_t i = rest; i > 8; --i) k2 |= uint64_t(tail[i - 1]) << (8 * (i - 9));
  for (size_t i = std::min<size_t>(rest, 8); i > 0; --i)
    k1 |= uint64_t(tail[i - 1]) << (8 * (i - 1));
  if (rest > 8) {
    k2 *= c2;
    k2 = Rotl(k2, 33);
    k2 *= c1;
    h2 ^= k2;
  }
  if (rest > 0) {
    k1 *= c1;
    k1 = Rotl(k1, 31);
    k1 *= c2;
    h1 ^= k1;
  }
  h1 ^= size;
  h2 ^= size;
  h1 += h2;
  h2 += h1;
  h1 = Fmix(h1);
  h2 = Fmix(h2);
  h1 += h2;
  h2 += h1;
  std::array<uint8_t, 16> out;
  StoreLE64(out.data(), h1);
  StoreLE64(out.data() + 8, h2);
  return out;
}

Matrix Identity() { return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}; }

Matrix Multiply(const Matrix& a, const Matrix& b) {
  Matrix m{};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += a[i * 4 + k] * b[k * 4 + j];
      m[i * 4 + j] = s;
    }
  return m;
}

namespace {

// The sample of p at or before time t (the first when t precedes them all).
uint32_t SampleAt(const Archive& a, const Property& p, double t) {
  if (p.num_samples <= 1) return 0;
  const TimeSampling& ts = a.SamplingOf(p);
  uint32_t lo = 0, hi = p.num_samples - 1;
  if (ts.TimeOf(0) >= t) return 0;
  while (lo < hi) {  // the last sample whose time <= t
    const uint32_t mid = lo + (hi - lo + 1) / 2;
    if (ts.TimeOf(mid) <= t)
      lo = mid;
    else
      hi = mid - 1;
  }
  return lo;
}

// Values of a scalar or array property's sample as doubles (integers and floats).
Status SampleValues(const Archive& a, const Property& p, uint32_t i, std::vector<double>* out) {
  MCW_ASSIGN_OR_RETURN(Sample s, a.ReadSample(p, i));
  out->clear();
  const uint32_t b = PodBytes(p.pod);
  for (size_t k = 0; k + b <= s.bytes.size(); k += b) {
    const char* q = s.bytes.data() + k;
    switch (p.pod) {
      case Pod::kBool:
      case Pod::kUint8:
        out->push_back(double(uint8_t(q[0])));
        break;
      case Pod::kInt8:
        out->push_back(double(int8_t(q[0])));
        break;
      case Pod::kUint32:
        out->push_back(double(LoadLE32(q)));
        break;
      case Pod::kInt32:
        out->push_back(double(int32_t(LoadLE32(q))));
        break;
      case Pod::kFloat32:
        out->push_back(double(LoadLEFloat(q)));
        break;
      case Pod::kFloat64:
        out->push_back(std::bit_cast<double>(LoadLE64(q)));
        break;
      default:
        return BadInputError(a.path() + ": Alembic: " + p.name + ": " + PodName(p.pod) +
                             " values are not read here");
    }
  }
  return Status::Ok();
}

Matrix AxisAngle(double x, double y, double z, double degrees) {
  const double len = std::sqrt(x * x + y * y + z * z);
  if (len > 0) {
    x /= len;
    y /= len;
    z /= len;
  }
  const double r = degrees * M_PI / 180.0, s = std::sin(r), c = std::cos(r), t = 1 - c;
  return {x * x * t + c,
          x * y * t + z * s,
          x * z * t - y * s,
          0,
          x * y * t - z * s,
          y * y * t + c,
          y * z * t + x * s,
          0,
          x * z * t + y * s,
          y * z * t - x * s,
          z * z * t + c,
          0,
          0,
          0,
          0,
          1};
}

}  // namespace

Status XformAt(const Archive& a, const Object& xform, double t, Matrix* m, bool* inherits) {
  *m = Identity();
  *inherits = true;
  const Property* x = xform.properties.Find(".xform");
  if (!x) return Status::Ok();
  const std::string where = a.path() + ": Alembic: " + xform.full_name + ": ";
  std::vector<double> v;
  if (const Property* inh = x->Find(".inherits");
      inh && inh->type != Property::Type::kCompound && inh->num_samples) {
    MCW_RETURN_IF_ERROR(SampleValues(a, *inh, SampleAt(a, *inh, t), &v));
    if (!v.empty()) *inherits = v[0] != 0;
  }
  const Property* ops = x->Find(".ops");
  const Property* vals = x->Find(".vals");
  if (!ops || ops->type == Property::Type::kCompound || ops->num_samples == 0) return Status::Ok();
  std::vector<double> codes, chans;
  MCW_RETURN_IF_ERROR(SampleValues(a, *ops, 0, &codes));
  if (vals && vals->type != Property::Type::kCompound && vals->num_samples) {
    MCW_RETURN_IF_ERROR(SampleValues(a, *vals, SampleAt(a, *vals, t), &chans));
  }
  // Each op code: type in the high nibble (scale, translate, rotate, matrix,
  // rotateX, rotateY, rotateZ), a hint in the low one. The last op is applied
  // to a point first: M = op_n * ... * op_1 in row-vector form.
  size_t at = 0;
  for (double code : codes) {
    const int type = int(code) >> 4;
    static const size_t kChannels[7] = {3, 3, 4, 16, 1, 1, 1};
    if (type > 6)
      return BadInputError(where + "xform op type " + std::to_string(type) + " does not exist");
    if (chans.size() - std::min(chans.size(), at) < kChannels[type]) {
      return BadInputError(where + "xform ops need more values than .vals holds (" +
                           std::to_string(chans.size()) + ")");
    }
    const double* c = chans.data() + at;
    at += kChannels[type];
    Matrix op = Identity();
    switch (type) {
      case 0:
        op[0] = c[0];
        op[5] = c[1];
        op[10] = c[2];
        break;
      case 1:
        op[12] = c[0];
        op[13] = c[1];
        op[14] = c[2];
        break;
      case 2:
        op = AxisAngle(c[0], c[1], c[2], c[3]);
        break;
      case 3:
        std::copy(c, c + 16, op.begin());
        break;
      case 4:
        op = AxisAngle(1, 0, 0, c[0]);
        break;
      case 5:
        op = AxisAngle(0, 1, 0, c[0]);
        break;
      case 6:
        op = AxisAngle(0, 0, 1, c[0]);
        break;
    }
    *m = Multiply(op, *m);
  }
  for (double d : *m) {
    if (!std::isfinite(d))
      return BadInputError(where + "the transform at time " + std::to_string(t) + " is not finite");
  }
  return Status::Ok();
}

namespace {

bool IsSchema(const Object& o, const char* prefix) { return o.Schema().rfind(prefix, 0) == 0; }

bool Animated(const Property* p) {
  return p && p->type != Property::Type::kCompound && p->StoredSamples() > 1;
}

void Walk(const Archive& a, const Object& o, std::vector<const Object*>& chain, bool xform_animated,
          std::vector<MeshEntry>* meshes, std::vector<std::string>* skipped) {
  const std::string schema = o.Schema();
  bool animated = xform_animated;
  if (IsSchema(o, "AbcGeom_PolyMesh") || IsSchema(o, "AbcGeom_SubD")) {
    MeshEntry e;
    e.object = &o;
    e.ancestors = chain;
    e.schema = IsSchema(o, "AbcGeom_SubD") ? "SubD" : "PolyMesh";
    e.geom = o.properties.Find(".geom");
    const Property* p = e.geom ? e.geom->Find("P") : nullptr;
    e.samples = p && p->type == Property::Type::kArray ? p->num_samples : 0;
    e.deforming = Animated(p) || xform_animated;
    meshes->push_back(e);
  } else if (IsSchema(o, "AbcGeom_Xform")) {
    const Property* x = o.properties.Find(".xform");
    animated = animated || (x && Animated(x->Find(".vals")));
  } else if (&o != &a.top() && !schema.empty()) {
    skipped->push_back(o.full_name + " (" + schema + ")");
  }
  chain.push_back(&o);
  for (const Object& c : o.children) Walk(a, c, chain, animated, meshes, skipped);
  chain.pop_back();
}

}  // namespace

void ListMeshes(const Archive& a, std::vector<MeshEntry>* meshes,
                std::vector<std::string>* skipped) {
  std::vector<const Object*> chain;
  for (const Object& c : a.top().children) Walk(a, c, chain, false, meshes, skipped);
}

namespace {

// Reads an int32 array sample as uint32 values (negative ones refused).
Status Int32Array(const Archive& a, const Property& p, uint32_t i, std::vector<uint32_t>* out,
                  Sample* keep = nullptr) {
  if (p.type != Property::Type::kArray || (p.pod != Pod::kInt32 && p.pod != Pod::kUint32) ||
      p.extent != 1) {
    return BadInputError(a.path() + ": Alembic: " + p.name + " is not an int32 array");
  }
  MCW_ASSIGN_OR_RETURN(Sample s, a.ReadSample(p, i));
  out->resize(s.bytes.size() / 4);
  for (size_t k = 0; k < out->size(); ++k) {
    const int32_t v = int32_t(LoadLE32(s.bytes.data() + 4 * k));
    if (v < 0 && p.pod == Pod::kInt32)
      return BadInputError(a.path() + ": Alembic: " + p.name + ": negative value " +
                           std::to_string(v));
    (*out)[k] = uint32_t(v);
  }
  if (keep) *keep = std::move(s);
  return Status::Ok();
}

class AlembicReader final : public BasicReader {
 public:
  Status Open(const std::string& path, const OpenOptions& options, const AlembicOptions& alembic) {
    path_ = path;
    MCW_ASSIGN_OR_RETURN(archive_, Archive::Open(path));
    MCW_RETURN_IF_ERROR(PickMesh(alembic));
    MCW_RETURN_IF_ERROR(ReadTopology());
    MCW_RETURN_IF_ERROR(CheckBounds(options));
    MCW_RETURN_IF_ERROR(ReadAttribute("uv", 2, &attributes_.uvs, &attributes_.uv_corners));
    MCW_RETURN_IF_ERROR(ReadAttribute("N", 3, &attributes_.normals, &attributes_.normal_corners));
    local_ = alembic.local;
    KeepFrameTimes(archive_.SamplingOf(*p_));
    info_.format = SourceFormat::kUnknown;  // HEAD keeps format <= 4; META source.kind says "abc"
    return Status::Ok();
  }

  Status ReadFrames(uint32_t first, uint32_t count, float* out) override {
    MCW_RETURN_IF_ERROR(CheckRange(first, count));
    for (uint32_t f = 0; f < count; ++f) {
      MCW_RETURN_IF_ERROR(ReadFrame(first + f, out + size_t(f) * vertex_count_ * 3));
    }
    return CheckFinite(path_, first, vertex_count_, out, count);
  }

 private:
  Status Bad(const std::string& what) const { return BadInputError(path_ + ": Alembic: " + what); }

  // P's time sampling as the frame times: a uniform one as its step and
  // start (and the frame rate), any other as every frame's time, exactly,
  // and rounded to float32 in the time table HEAD keeps. Times a float32
  // (or a frame rate a double) cannot hold are dropped with a warning.
  void KeepFrameTimes(const TimeSampling& ts) {
    const std::string dropped =
        path_ + ": " + entry_.object->full_name + ": frame times beyond float32 range are not kept";
    if (ts.uniform()) {
      const double last = ts.TimeOf(frame_count_ - 1);
      if (!std::isfinite(1.0 / ts.time_per_cycle) || !std::isfinite(float(ts.times[0])) ||
          !std::isfinite(float(last))) {
        warnings_.push_back(dropped);
        return;
      }
      info_.frame_rate = 1.0 / ts.time_per_cycle;
      info_.time_step = ts.time_per_cycle;
      info_.time_start = ts.times[0];
      return;
    }
    std::vector<double> exact(frame_count_);
    std::vector<float> rounded(frame_count_);
    for (uint32_t f = 0; f < frame_count_; ++f) {
      exact[f] = ts.TimeOf(f);
      rounded[f] = float(exact[f]);
      if (!std::isfinite(rounded[f])) {
        warnings_.push_back(dropped);
        return;
      }
    }
    info_.frame_times = std::move(exact);
    info_.mdd_times = std::move(rounded);
  }

  // --object PATH, else the only deforming mesh, else the only mesh.
  Status PickMesh(const AlembicOptions& options) {
    std::vector<MeshEntry> meshes;
    std::vector<std::string> skipped;
    ListMeshes(archive_, &meshes, &skipped);
    for (const std::string& s : skipped)
      warnings_.push_back(path_ + ": skipped " + s + ": not a PolyMesh or SubD");
    std::vector<const MeshEntry*> pick;
    for (const MeshEntry& e : meshes) {
      if (!options.object.empty() ? e.object->full_name == options.object : e.deforming)
        pick.push_back(&e);
    }
    if (options.object.empty() && pick.empty() && meshes.size() == 1) pick.push_back(&meshes[0]);
    if (pick.size() != 1) {
      std::string names;
      for (const MeshEntry& e : meshes)
        names +=
            (names.empty() ? "" : ", ") + e.object->full_name + (e.deforming ? "" : " (static)");
      if (meshes.empty()) return Bad("no PolyMesh or SubD in the archive");
      if (!options.object.empty())
        return InvalidArgumentError(path_ + ": no mesh " + options.object + " (meshes: " + names +
                                    ")");
      return InvalidArgumentError(path_ + ": " + std::to_string(meshes.size()) +
                                  " meshes; pick one with --object PATH (" + names + ")");
    }
    entry_ = *pick[0];
    if (!entry_.geom) return Bad(entry_.object->full_name + ": no .geom compound");
    p_ = entry_.geom->Find("P");
    counts_ = entry_.geom->Find(".faceCounts");
    indices_ = entry_.geom->Find(".faceIndices");
    if (!p_ || !counts_ || !indices_)
      return Bad(entry_.object->full_name + ": P, .faceCounts or .faceIndices missing");
    if (p_->type != Property::Type::kArray || p_->pod != Pod::kFloat32 || p_->extent != 3) {
      return Bad(entry_.object->full_name + "/P is " + PodName(p_->pod) + "[" +
                 std::to_string(p_->extent) + "], float32[3] expected");
    }
    if (p_->num_samples == 0) return Bad(entry_.object->full_name + ": P has no samples");
    return Status::Ok();
  }

  // Faces from sample 0; a later topology sample that differs is refused.
  Status ReadTopology() {
    const std::string& name = entry_.object->full_name;
    std::vector<uint32_t> counts, indices, other;
    MCW_RETURN_IF_ERROR(Int32Array(archive_, *counts_, 0, &counts));
    MCW_RETURN_IF_ERROR(Int32Array(archive_, *indices_, 0, &indices));
    for (const Property* prop : {counts_, indices_}) {
      std::vector<uint32_t>& ref = prop == counts_ ? counts : indices;
      for (uint32_t i = 1; i < prop->num_samples; ++i) {
        if (prop->StoredIndex(i) == prop->StoredIndex(i - 1)) continue;
        MCW_RETURN_IF_ERROR(Int32Array(archive_, *prop, i, &other));
        if (other != ref) {
          return Bad(name + ": the topology changes at sample " + std::to_string(i) + " (" +
                     prop->name + " differs from sample 0); mcw needs fixed connectivity");
        }
      }
    }
    MCW_ASSIGN_OR_RETURN(Sample p0, archive_.ReadSample(*p_, 0));
    const uint64_t v = p0.bytes.size() / 12;
    if (v == 0 || v > 0xFFFFFFF0u)
      return Bad(name + "/P sample 0 has " + std::to_string(v) + " points");
    vertex_count_ = uint32_t(v);
    frame_count_ = entry_.deforming ? p_->num_samples : 1;  // a static mesh: once
    mesh_.vertex_count = vertex_count_;
    uint64_t used = 0;
    for (uint32_t n : counts) used += n;
    if (used != indices.size()) {
      return Bad(name + ": .faceCounts add up to " + std::to_string(used) +
                 " corners, .faceIndices has " + std::to_string(indices.size()));
    }
    size_t at = 0;
    std::vector<uint32_t> face;
    for (uint32_t n : counts) {
      face.assign(indices.begin() + at, indices.begin() + at + n);
      std::reverse(face.begin(), face.end());  // clockwise -> counter-clockwise
      mesh_.AddFace(face.data(), n);
      at += n;
    }
    has_mesh_ = true;
    return ValidateMesh(mesh_, path_);
  }

  // A geometry parameter (uv, N), plain or indexed, of any scope, as values
  // and one value index per mcw corner. Only sample 0 is kept (mcw's
  // attributes are static): an animated one is kept at sample 0 with a
  // warning; a form mcw cannot use is skipped with a warning.
  Status ReadAttribute(const char* name, uint32_t extent, std::vector<float>* values,
                       std::vector<uint32_t>* corners) {
    const Property* param = entry_.geom->Find(name);
    if (!param) return Status::Ok();
    const std::string what = entry_.object->full_name + "/" + name;
    const Property* vals = param->type == Property::Type::kCompound ? param->Find(".vals") : param;
    const Property* idx =
        param->type == Property::Type::kCompound ? param->Find(".indices") : nullptr;
    if (!vals || vals->type != Property::Type::kArray || vals->pod != Pod::kFloat32 ||
        vals->extent != extent || vals->num_samples == 0 ||
        (idx && (idx->type != Property::Type::kArray || idx->num_samples == 0))) {
      warnings_.push_back(path_ + ": " + what + ": not a float32[" + std::to_string(extent) +
                          "] parameter, skipped");
      return Status::Ok();
    }
    if (vals->StoredSamples() > 1 || (idx && idx->StoredSamples() > 1)) {
      warnings_.push_back(path_ + ": " + what + " changes over time; sample 0 is kept");
    }
    MCW_ASSIGN_OR_RETURN(Sample v, archive_.ReadSample(*vals, 0));
    std::vector<uint32_t> index;
    if (idx) MCW_RETURN_IF_ERROR(Int32Array(archive_, *idx, 0, &index));
    const size_t value_count = v.bytes.size() / (4 * extent);
    const size_t elements = idx ? index.size() : value_count;
    // The scope: as the metadata says, else from the element count.
    std::string scope = MetaGet(param->metadata, "geoScope");
    if (scope.empty()) scope = MetaGet(vals->metadata, "geoScope");
    const size_t corner_total = mesh_.face_vertices.size();
    if (scope.empty()) {
      scope = elements == corner_total         ? "fvr"
              : elements == vertex_count_      ? "vtx"
              : elements == mesh_.face_count() ? "uni"
                                               : "con";
    }
    const size_t need = scope == "fvr"                       ? corner_total
                        : (scope == "vtx" || scope == "var") ? vertex_count_
                        : scope == "uni"                     ? mesh_.face_count()
                                                             : 1;
    if (elements < need) {
      return Bad(what + ": " + std::to_string(elements) + " elements for scope " + scope + " (" +
                 std::to_string(need) + " needed)");
    }
    values->resize(value_count * extent);
    for (size_t i = 0; i < values->size(); ++i) (*values)[i] = LoadLEFloat(v.bytes.data() + 4 * i);
    corners->assign(corner_total, MeshAttributes::kNone);
    for (size_t f = 0; f < mesh_.face_count(); ++f) {
      const uint32_t n = mesh_.face_size(f), base = mesh_.face_offsets[f];
      for (uint32_t k = 0; k < n; ++k) {
        // mcw corner k is Alembic corner n-1-k of the face (the winding is reversed).
        const size_t abc_corner = base + (n - 1 - k);
        const size_t e = scope == "fvr"                       ? abc_corner
                         : (scope == "vtx" || scope == "var") ? mesh_.face(f)[k]
                         : scope == "uni"                     ? f
                                                              : 0;
        const size_t value = idx ? index[e] : e;
        if (value >= value_count) {
          return Bad(what + ": index " + std::to_string(value) + " of " +
                     std::to_string(value_count) + " values");
        }
        (*corners)[base + k] = uint32_t(value);
      }
    }
    return Status::Ok();
  }

  Status CheckBounds(const OpenOptions& options) {
    if (frame_count_ > options.max_bake_frames) {
      return Bad(entry_.object->full_name + ": " + std::to_string(frame_count_) +
                 " samples, more than the " + std::to_string(options.max_bake_frames) +
                 " frames allowed");
    }
    if (uint64_t(frame_count_) * vertex_count_ > (uint64_t(1) << 31)) {
      return Bad(entry_.object->full_name + ": " + std::to_string(frame_count_) + " samples of " +
                 std::to_string(vertex_count_) + " points is more than 2^31 vertex-frames");
    }
    return Status::Ok();
  }

  // The world matrix of the mesh at time t (identity under --local).
  Status WorldAt(double t, Matrix* m, bool* identity) const {
    *m = Identity();
    *identity = true;
    if (local_) return Status::Ok();
    for (size_t k = entry_.ancestors.size(); k-- > 0;) {
      const Object* o = entry_.ancestors[k];
      if (!IsSchema(*o, "AbcGeom_Xform")) continue;
      Matrix local;
      bool inherits = true;
      MCW_RETURN_IF_ERROR(XformAt(archive_, *o, t, &local, &inherits));
      *m = Multiply(*m, local);
      if (!inherits) break;
    }
    *identity = *m == Identity();
    return Status::Ok();
  }

  Status ReadFrame(uint32_t f, float* out) {
    MCW_ASSIGN_OR_RETURN(Sample s, archive_.ReadSample(*p_, f));
    if (s.bytes.size() != size_t(vertex_count_) * 12) {
      return Bad(entry_.object->full_name + ": the point count changes at sample " +
                 std::to_string(f) + " (" + std::to_string(s.bytes.size() / 12) +
                 " points, sample 0 has " + std::to_string(vertex_count_) +
                 "); mcw needs fixed connectivity");
    }
    Matrix m;
    bool identity = true;
    MCW_RETURN_IF_ERROR(WorldAt(archive_.SamplingOf(*p_).TimeOf(f), &m, &identity));
    for (size_t i = 0; i < size_t(vertex_count_) * 3; ++i)
      out[i] = LoadLEFloat(s.bytes.data() + 4 * i);
    if (identity) return Status::Ok();
    for (size_t i = 0; i < vertex_count_; ++i) {
      float* p = out + 3 * i;
      const double x = p[0], y = p[1], z = p[2];
      p[0] = float(x * m[0] + y * m[4] + z * m[8] + m[12]);
      p[1] = float(x * m[1] + y * m[5] + z * m[9] + m[13]);
      p[2] = float(x * m[2] + y * m[6] + z * m[10] + m[14]);
    }
    return Status::Ok();
  }

  Archive archive_;
  MeshEntry entry_;
  const Property* p_ = nullptr;
  const Property* counts_ = nullptr;
  const Property* indices_ = nullptr;
  bool local_ = false;
};

void DescribeProperty(const Archive& a, const Property& p, int depth, std::string* out) {
  const std::string pad(size_t(depth) * 2, ' ');
  for (const Property& c : p.children) {
    if (c.type == Property::Type::kCompound) {
      *out += pad + c.name + " {}\n";
      DescribeProperty(a, c, depth + 1, out);
      continue;
    }
    const TimeSampling& ts = a.SamplingOf(c);
    *out += pad + c.name + ": " + (c.type == Property::Type::kArray ? "array " : "scalar ") +
            PodName(c.pod) + "[" + std::to_string(c.extent) + "], " +
            std::to_string(c.num_samples) + " samples (" + std::to_string(c.StoredSamples()) +
            " stored), time sampling " + std::to_string(c.time_sampling) + " (" + ts.KindName() +
            ")\n";
  }
}

void DescribeObject(const Archive& a, const Object& o, int depth, std::string* out) {
  const std::string pad(size_t(depth) * 2, ' ');
  const std::string schema = o.Schema();
  *out += pad + o.full_name + (schema.empty() ? "" : "  [" + schema + "]") + "\n";
  DescribeProperty(a, o.properties, depth + 2, out);
  for (const Object& c : o.children) DescribeObject(a, c, depth + 1, out);
}

}  // namespace

std::string KeyHex(const std::array<uint8_t, 16>& key) { return Hex(key); }

}  // namespace mcw::abc

namespace mcw {

StatusOr<std::unique_ptr<FrameReader>> OpenAlembic(const std::string& path,
                                                   const OpenOptions& options,
                                                   const AlembicOptions& alembic) {
  auto r = std::make_unique<abc::AlembicReader>();
  MCW_RETURN_IF_ERROR(r->Open(path, options, alembic));
  return std::unique_ptr<FrameReader>(std::move(r));
}

namespace {

// Point and face counts of a mesh's sample 0 (0 where P or .faceCounts is
// missing or has no sample).
Status MeshSize(const abc::Archive& a, const abc::MeshEntry& e, uint64_t* points, uint64_t* faces) {
  using abc::Property;
  *points = *faces = 0;
  const Property* p = e.geom ? e.geom->Find("P") : nullptr;
  const Property* counts = e.geom ? e.geom->Find(".faceCounts") : nullptr;
  if (p && p->type == Property::Type::kArray && p->num_samples) {
    MCW_ASSIGN_OR_RETURN(abc::Sample s, a.ReadSample(*p, 0));
    *points = s.bytes.size() / (uint64_t(abc::PodBytes(p->pod)) * std::max<uint8_t>(p->extent, 1));
  }
  if (counts && counts->type == Property::Type::kArray && counts->num_samples) {
    MCW_ASSIGN_OR_RETURN(abc::Sample s, a.ReadSample(*counts, 0));
    *faces = s.bytes.size() / abc::PodBytes(counts->pod);
  }
  return Status::Ok();
}

// The mesh as an encode sees it; `skip` says why it is not archived.
StatusOr<AlembicMesh> SeeMesh(const abc::Archive& a, const abc::MeshEntry& e, bool deforming_only) {
  AlembicMesh m;
  m.object = e.object->full_name;
  m.deforming = e.deforming;
  m.frames = e.deforming ? e.samples : std::min<uint32_t>(e.samples, 1);
  MCW_RETURN_IF_ERROR(MeshSize(a, e, &m.points, &m.faces));
  m.skip = m.points == 0                    ? "no points"
           : m.faces == 0                   ? "no faces"
           : deforming_only && !m.deforming ? "static (--deforming-only)"
                                            : "";
  return m;
}

// Why nothing of the archive is written.
Status NothingToWrite(const std::string& path, const std::vector<AlembicMesh>& meshes) {
  if (meshes.empty()) return BadInputError(path + ": Alembic: no PolyMesh or SubD in the archive");
  std::string why;
  for (const AlembicMesh& m : meshes) why += (why.empty() ? "" : ", ") + m.object + ": " + m.skip;
  return BadInputError(path + ": Alembic: no mesh to archive (" + why + ")");
}

// The name of each output: AlembicMeshFileName, ".I" added where an earlier
// output has it; none when there is one output.
void NameOutputs(AlembicPlan* plan) {
  if (plan->outputs.size() < 2) return;
  std::vector<std::string> names;
  for (AlembicOutput& o : plan->outputs) {
    o.name = AlembicMeshFileName(o.object, o.mesh);
    if (std::find(names.begin(), names.end(), o.name) != names.end())
      o.name += "." + std::to_string(o.mesh);
    names.push_back(o.name);
  }
}

// PlanAlembic of `archive`, open from `path`.
StatusOr<AlembicPlan> PlanOpenArchive(const abc::Archive& archive, const std::string& path,
                                      bool deforming_only) {
  std::vector<abc::MeshEntry> entries;
  std::vector<std::string> other;
  abc::ListMeshes(archive, &entries, &other);
  AlembicPlan plan;
  size_t deforming = 0;
  for (const abc::MeshEntry& e : entries) {
    MCW_ASSIGN_OR_RETURN(AlembicMesh m, SeeMesh(archive, e, deforming_only));
    if (!m.skip.empty()) plan.notes.push_back(path + ": " + m.object + ": skipped, " + m.skip);
    if (m.skip.empty()) plan.outputs.push_back({m.object, std::string(), plan.meshes.size()});
    deforming += m.deforming;
    plan.meshes.push_back(std::move(m));
  }
  if (plan.outputs.empty()) return NothingToWrite(path, plan.meshes);
  // One output that a plain open reads anyway (the only mesh, or the only
  // deforming one) is read as such: its archive records no mesh path.
  const AlembicMesh& first = plan.meshes[plan.outputs[0].mesh];
  if (plan.outputs.size() == 1 && (plan.meshes.size() == 1 || (first.deforming && deforming == 1)))
    plan.outputs[0].object.clear();
  NameOutputs(&plan);
  return plan;
}

// What an encode with no --object writes (`plan`), as text.
std::string DescribePlan(const StatusOr<AlembicPlan>& plan) {
  if (!plan.ok())
    return "an encode with no --object writes nothing: " + plan.status().message() + "\n";
  std::string out =
      "an encode with no --object writes (-o OUT.mcw; mcw batch and mcwd: NAME for OUT):\n";
  for (const AlembicOutput& o : plan->outputs) {
    const AlembicMesh& m = plan->meshes[o.mesh];
    out += "  OUT" + (o.name.empty() ? std::string() : "." + o.name) + ".mcw  " + m.object + ", " +
           (m.deforming ? "deforming, " : "static, ") + std::to_string(m.frames) +
           (m.frames == 1 ? " frame\n" : " frames\n");
  }
  for (const AlembicMesh& m : plan->meshes)
    if (!m.skip.empty()) out += "  skipped: " + m.object + " (" + m.skip + ")\n";
  return out;
}

}  // namespace

StatusOr<AlembicPlan> PlanAlembic(const std::string& path, bool deforming_only) {
  MCW_ASSIGN_OR_RETURN(abc::Archive archive, abc::Archive::Open(path));
  return PlanOpenArchive(archive, path, deforming_only);
}

std::string AlembicMeshFileName(const std::string& object, size_t index) {
  return ClipFileName(object.empty() || object[0] != '/' ? object : object.substr(1), index);
}

StatusOr<std::string> DescribeAlembic(const std::string& path, StatusOr<AlembicPlan>* plan) {
  using namespace abc;
  MCW_ASSIGN_OR_RETURN(Archive a, Archive::Open(path));
  std::string out = path + ": Alembic (Ogawa), file version " + std::to_string(a.file_version()) +
                    ", library " + std::to_string(a.library_version()) + "\n";
  const std::string app = MetaGet(a.metadata(), "_ai_Application");
  if (!app.empty()) out += "  application: " + app + "\n";
  const std::string date = MetaGet(a.metadata(), "_ai_DateWritten");
  if (!date.empty()) out += "  written: " + date + "\n";
  out += "time samplings:\n";
  for (size_t i = 0; i < a.time_samplings().size(); ++i) {
    const TimeSampling& ts = a.time_samplings()[i];
    char line[200];
    std::snprintf(line, sizeof line,
                  "  %zu: %s, %zu time(s) per cycle, time per cycle %g, first %g, %u samples\n", i,
                  ts.KindName(), ts.times.size(), ts.acyclic() ? 0.0 : ts.time_per_cycle,
                  ts.times[0], ts.max_samples);
    out += line;
  }
  std::vector<MeshEntry> meshes;
  std::vector<std::string> skipped;
  ListMeshes(a, &meshes, &skipped);
  out += "meshes:\n";
  for (const MeshEntry& e : meshes) {
    uint64_t points = 0, faces = 0;
    MCW_RETURN_IF_ERROR(MeshSize(a, e, &points, &faces));
    out += "  " + e.object->full_name + "  " + e.schema + ", " + std::to_string(e.samples) +
           " samples, " + (e.deforming ? "deforming" : "static (one frame)") + ", " +
           std::to_string(points) + " points, " + std::to_string(faces) + " faces\n";
  }
  for (const std::string& s : skipped) out += "  skipped: " + s + "\n";
  StatusOr<AlembicPlan> made = PlanOpenArchive(a, path, false);
  out += DescribePlan(made);
  if (plan) *plan = std::move(made);
  out += "objects:\n";
  for (const Object& c : a.top().children) DescribeObject(a, c, 1, &out);
  return out;
}

}  // namespace mcw
