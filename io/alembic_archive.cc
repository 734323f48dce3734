// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The Ogawa container and the Alembic object/property layer (see alembic.h).
#include <cmath>
#include <cstring>
#include <limits>

#include "io/alembic.h"
#include "io/endian.h"

namespace mcw::abc {
namespace {

constexpr uint64_t kDataFlag = 0x8000000000000000ull;
constexpr char kOgawaMagic[5] = {'O', 'g', 'a', 'w', 'a'};
constexpr unsigned char kHdf5Magic[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};

// A cursor over a header buffer; every read checks the bytes left.
class Cursor {
 public:
  explicit Cursor(const std::string& s)
      : p_(reinterpret_cast<const unsigned char*>(s.data())), n_(s.size()) {}
  bool done() const { return pos_ >= n_; }
  size_t left() const { return n_ - pos_; }
  bool U8(uint32_t* v) {
    if (left() < 1) return false;
    *v = p_[pos_++];
    return true;
  }
  bool U32(uint32_t* v) {
    if (left() < 4) return false;
    *v = LoadLE32(p_ + pos_);
    pos_ += 4;
    return true;
  }
  bool F64(double* v) {
    if (left() < 8) return false;
    uint64_t bits = LoadLE64(p_ + pos_);
    std::memcpy(v, &bits, 8);
    pos_ += 8;
    return true;
  }
  // A size-hinted integer: 0 = u8, 1 = u16, 2 = u32.
  bool Hinted(uint32_t hint, uint32_t* v) {
    if (hint == 0) return U8(v);
    if (hint == 1) {
      if (left() < 2) return false;
      *v = uint32_t(p_[pos_]) | uint32_t(p_[pos_ + 1]) << 8;
      pos_ += 2;
      return true;
    }
    if (hint == 2) return U32(v);
    return false;
  }
  bool Bytes(uint32_t n, std::string* out) {
    if (left() < n) return false;
    out->assign(reinterpret_cast<const char*>(p_ + pos_), n);
    pos_ += n;
    return true;
  }

 private:
  const unsigned char* p_;
  size_t n_, pos_ = 0;
};

}  // namespace

const char* PodName(Pod p) {
  static const char* kNames[] = {"bool",    "uint8",   "int8",   "uint16", "int16",
                                 "uint32",  "int32",   "uint64", "int64",  "float16",
                                 "float32", "float64", "string", "wstring"};
  const auto i = static_cast<uint8_t>(p);
  return i < 14 ? kNames[i] : "unknown";
}

uint32_t PodBytes(Pod p) {
  switch (p) {
    case Pod::kBool:
    case Pod::kUint8:
    case Pod::kInt8:
    case Pod::kString:
      return 1;
    case Pod::kUint16:
    case Pod::kInt16:
    case Pod::kFloat16:
      return 2;
    case Pod::kUint32:
    case Pod::kInt32:
    case Pod::kFloat32:
    case Pod::kWstring:
      return 4;
    case Pod::kUint64:
    case Pod::kInt64:
    case Pod::kFloat64:
      return 8;
  }
  return 1;
}

std::string MetaGet(const std::string& meta, const std::string& key) {
  size_t start = 0;
  while (start <= meta.size()) {
    size_t end = meta.find(';', start);
    if (end == std::string::npos) end = meta.size();
    const size_t eq = meta.find('=', start);
    if (eq != std::string::npos && eq < end && meta.compare(start, eq - start, key) == 0 &&
        eq - start == key.size()) {
      return meta.substr(eq + 1, end - eq - 1);
    }
    start = end + 1;
  }
  return "";
}

bool TimeSampling::acyclic() const { return time_per_cycle == kAcyclicTimePerCycle; }

const char* TimeSampling::KindName() const {
  if (acyclic()) return "acyclic";
  return times.size() == 1 ? "uniform" : "cyclic";
}

double TimeSampling::TimeOf(uint32_t i) const {
  if (times.empty()) return 0;
  if (acyclic()) return times[std::min<size_t>(i, times.size() - 1)];
  const size_t n = times.size();
  return times[i % n] + double(i / n) * time_per_cycle;
}

const Property* Property::Find(const std::string& child) const {
  for (const Property& c : children)
    if (c.name == child) return &c;
  return nullptr;
}

uint32_t Property::StoredSamples() const {
  if (num_samples == 0) return 0;
  if (first_changed == 0 && last_changed == 0) return 1;
  return last_changed - first_changed + 2;
}

uint32_t Property::StoredIndex(uint32_t i) const {
  if (i < first_changed || (first_changed == 0 && last_changed == 0)) return 0;
  if (i >= last_changed) return last_changed - first_changed + 1;
  return i - first_changed + 1;
}

Status Archive::Bad(const std::string& what) const {
  return BadInputError(file_.path() + ": Alembic: " + what);
}

Status Archive::Charge(uint64_t nodes, uint64_t bytes) {
  nodes_ += nodes;
  bytes_ += bytes;
  if (nodes_ > node_budget_ || bytes_ > byte_budget_) {
    return Bad("the object/property tree is larger than a file of " + std::to_string(file_.size()) +
               " bytes can hold (a loop or a subtree shared too often)");
  }
  return Status::Ok();
}

Status Archive::ReadGroup(uint64_t entry, std::vector<uint64_t>* children) const {
  children->clear();
  if (entry & kDataFlag) return Bad("a data entry where a group was expected");
  if (entry == 0) return Status::Ok();
  const uint64_t size = file_.size();
  if (entry > size || size - entry < 8)
    return Bad("group at " + std::to_string(entry) + " lies beyond the file end");
  unsigned char b[8];
  MCW_RETURN_IF_ERROR(file_.ReadAt(entry, b, 8));
  const uint64_t n = LoadLE64(b);
  if (n > (size - entry - 8) / 8) {
    return Bad("group at " + std::to_string(entry) + " claims " + std::to_string(n) +
               " children, beyond the file end");
  }
  std::vector<unsigned char> raw(n * 8);
  if (n) MCW_RETURN_IF_ERROR(file_.ReadAt(entry + 8, raw.data(), raw.size()));
  children->resize(n);
  for (uint64_t i = 0; i < n; ++i) (*children)[i] = LoadLE64(raw.data() + i * 8);
  return Status::Ok();
}

Status Archive::ReadData(uint64_t entry, std::string* out, uint64_t max_bytes) const {
  out->clear();
  if (!(entry & kDataFlag)) return Bad("a group entry where data was expected");
  const uint64_t pos = entry & ~kDataFlag;
  if (pos == 0) return Status::Ok();
  const uint64_t size = file_.size();
  if (pos > size || size - pos < 8)
    return Bad("data at " + std::to_string(pos) + " lies beyond the file end");
  unsigned char b[8];
  MCW_RETURN_IF_ERROR(file_.ReadAt(pos, b, 8));
  const uint64_t n = LoadLE64(b);
  if (n > size - pos - 8) {
    return Bad("data at " + std::to_string(pos) + " claims " + std::to_string(n) +
               " bytes, beyond the file end");
  }
  if (n > max_bytes)
    return Bad("data at " + std::to_string(pos) + " is " + std::to_string(n) +
               " bytes, too large here");
  out->resize(n);
  if (n) MCW_RETURN_IF_ERROR(file_.ReadAt(pos + 8, out->data(), n));
  return Status::Ok();
}

StatusOr<Archive> Archive::Open(const std::string& path) {
  Archive a;
  MCW_ASSIGN_OR_RETURN(a.file_, InputFile::Open(path));
  unsigned char h[16] = {};
  if (a.file_.size() >= 8) MCW_RETURN_IF_ERROR(a.file_.ReadAt(0, h, 8));
  if (a.file_.size() >= 8 && std::memcmp(h, kHdf5Magic, 8) == 0) {
    return BadInputError(path + ": HDF5 Alembic, only Ogawa is supported");
  }
  if (a.file_.size() < 16)
    return BadInputError(path + ": not an Alembic file (" + std::to_string(a.file_.size()) +
                         " bytes)");
  MCW_RETURN_IF_ERROR(a.file_.ReadAt(0, h, 16));
  if (std::memcmp(h, kOgawaMagic, 5) != 0)
    return BadInputError(path + ": not an Alembic file (no Ogawa signature)");
  if (h[5] != 0xff)
    return BadInputError(path + ": Alembic: the Ogawa file was never finished (not frozen)");
  const uint32_t version = uint32_t(h[6]) << 8 | h[7];
  if (version != 1)
    return BadInputError(path + ": Alembic: Ogawa version " + std::to_string(version) +
                         " (only 1 exists)");
  // Each node costs at least a few bytes of header; shared subtrees may reuse
  // bytes, so the bound is generous but linear in the file size.
  a.node_budget_ = a.file_.size() / 2 + 256;
  a.byte_budget_ = 8 * a.file_.size() + (uint64_t(16) << 20);
  MCW_RETURN_IF_ERROR(a.ParseRoot());
  return a;
}

Status Archive::ParseRoot() {
  unsigned char h[8];
  MCW_RETURN_IF_ERROR(file_.ReadAt(8, h, 8));
  std::vector<uint64_t> root;
  MCW_RETURN_IF_ERROR(ReadGroup(LoadLE64(h), &root));
  if (root.size() < 6)
    return Bad("the archive group has " + std::to_string(root.size()) + " children (6 expected)");
  std::string d;
  // Versions, archive metadata.
  MCW_RETURN_IF_ERROR(ReadData(root[0], &d, 64));
  if (d.size() != 4)
    return Bad("the file version is " + std::to_string(d.size()) + " bytes (4 expected)");
  file_version_ = int32_t(LoadLE32(d.data()));
  if (file_version_ != 0)
    return Bad("file version " + std::to_string(file_version_) + " (only 0 is known)");
  MCW_RETURN_IF_ERROR(ReadData(root[1], &d, 64));
  if (d.size() != 4)
    return Bad("the library version is " + std::to_string(d.size()) + " bytes (4 expected)");
  library_version_ = int32_t(LoadLE32(d.data()));
  MCW_RETURN_IF_ERROR(ReadData(root[3], &metadata_, file_.size()));
  // Time samplings: u32 max samples, f64 time per cycle, u32 n, n f64 times.
  MCW_RETURN_IF_ERROR(ReadData(root[4], &d, file_.size()));
  Cursor c(d);
  while (!c.done()) {
    TimeSampling ts;
    uint32_t n = 0;
    if (!c.U32(&ts.max_samples) || !c.F64(&ts.time_per_cycle) || !c.U32(&n))
      return Bad("truncated time sampling");
    if (n == 0 || n > c.left() / 8)
      return Bad("time sampling " + std::to_string(time_samplings_.size()) + " claims " +
                 std::to_string(n) + " times");
    ts.times.resize(n);
    for (double& t : ts.times) {
      if (!c.F64(&t) || !std::isfinite(t))
        return Bad("time sampling " + std::to_string(time_samplings_.size()) +
                   ": a time that is not a finite number");
    }
    if (!ts.acyclic() && !(std::isfinite(ts.time_per_cycle) && ts.time_per_cycle > 0)) {
      return Bad("time sampling " + std::to_string(time_samplings_.size()) +
                 ": time per cycle is not a positive number");
    }
    time_samplings_.push_back(std::move(ts));
  }
  if (time_samplings_.empty()) time_samplings_.push_back(TimeSampling{0, 1, {0}});
  // Indexed metadata: u8 size + string each; index 0 is the empty string.
  MCW_RETURN_IF_ERROR(ReadData(root[5], &d, file_.size()));
  indexed_metadata_.assign(1, "");
  Cursor m(d);
  while (!m.done()) {
    uint32_t n;
    std::string s;
    if (!m.U8(&n) || !m.Bytes(n, &s)) return Bad("truncated indexed metadata");
    indexed_metadata_.push_back(std::move(s));
  }
  // The top object.
  top_.name = "ABC";
  top_.full_name = "/";
  top_.metadata = metadata_;
  if (root[2] & kDataFlag) return Bad("the top object is data, not a group");
  return ParseObject(root[2], &top_, 0);
}

Status Archive::ParseObject(uint64_t group, Object* o, int depth) {
  if (depth > kMaxDepth)
    return Bad(o->full_name + ": objects nested deeper than " + std::to_string(kMaxDepth));
  MCW_RETURN_IF_ERROR(Charge(1));
  std::vector<uint64_t> kids;
  MCW_RETURN_IF_ERROR(ReadGroup(group, &kids));
  MCW_RETURN_IF_ERROR(Charge(0, 8 * kids.size()));
  if (kids.empty()) return Status::Ok();
  if (kids.size() < 2)
    return Bad(o->full_name + ": object group has 1 child (properties and headers expected)");
  // Child headers: the last child, ending in 32 bytes of hashes.
  std::string headers;
  MCW_RETURN_IF_ERROR(ReadData(kids.back(), &headers, file_.size()));
  MCW_RETURN_IF_ERROR(Charge(0, headers.size()));
  MCW_RETURN_IF_ERROR(ParseObjectHeaders(headers, &o->children, o->full_name));
  if (o->children.size() != kids.size() - 2) {
    return Bad(o->full_name + ": " + std::to_string(o->children.size()) + " child headers for " +
               std::to_string(kids.size() - 2) + " child objects");
  }
  o->properties.name = "";
  if (kids[0] & kDataFlag) return Bad(o->full_name + ": the properties are data, not a group");
  MCW_RETURN_IF_ERROR(ParseCompound(kids[0], &o->properties, o->full_name, depth + 1));
  for (size_t i = 0; i < o->children.size(); ++i) {
    if (kids[i + 1] & kDataFlag)
      return Bad(o->children[i].full_name + ": the object is data, not a group");
    MCW_RETURN_IF_ERROR(ParseObject(kids[i + 1], &o->children[i], depth + 1));
  }
  return Status::Ok();
}

Status Archive::ParseObjectHeaders(const std::string& data, std::vector<Object>* out,
                                   const std::string& parent) {
  if (data.size() <= 32) return Status::Ok();
  const std::string body = data.substr(0, data.size() - 32);
  Cursor c(body);
  const std::string prefix = parent == "/" ? "" : parent;
  while (!c.done()) {
    Object o;
    uint32_t name_size = 0, md_index = 0;
    if (!c.U32(&name_size) || !c.Bytes(name_size, &o.name) || !c.U8(&md_index))
      return Bad(parent + ": truncated object header");
    if (md_index == 0xff) {
      uint32_t n = 0;
      if (!c.U32(&n) || !c.Bytes(n, &o.metadata))
        return Bad(parent + ": truncated object metadata");
    } else if (md_index < indexed_metadata_.size()) {
      o.metadata = indexed_metadata_[md_index];
    } else {
      return Bad(parent + ": object metadata index " + std::to_string(md_index) + " out of range");
    }
    if (o.name.empty() || o.name.find('/') != std::string::npos)
      return Bad(parent + ": an object name that is empty or holds '/'");
    o.full_name = prefix + "/" + o.name;
    MCW_RETURN_IF_ERROR(Charge(1));
    out->push_back(std::move(o));
  }
  return Status::Ok();
}

Status Archive::ParseCompound(uint64_t group, Property* p, const std::string& where, int depth) {
  if (depth > kMaxDepth)
    return Bad(where + ": properties nested deeper than " + std::to_string(kMaxDepth));
  p->type = Property::Type::kCompound;
  p->group = group;
  std::vector<uint64_t> kids;
  MCW_RETURN_IF_ERROR(ReadGroup(group, &kids));
  MCW_RETURN_IF_ERROR(Charge(0, 8 * kids.size()));
  if (kids.empty()) return Status::Ok();
  std::string headers;
  MCW_RETURN_IF_ERROR(ReadData(kids.back(), &headers, file_.size()));
  MCW_RETURN_IF_ERROR(Charge(0, headers.size()));
  MCW_RETURN_IF_ERROR(ParsePropertyHeaders(headers, &p->children, where));
  if (p->children.size() != kids.size() - 1) {
    return Bad(where + ": " + std::to_string(p->children.size()) + " property headers for " +
               std::to_string(kids.size() - 1) + " properties");
  }
  for (size_t i = 0; i < p->children.size(); ++i) {
    Property& c = p->children[i];
    const std::string at = where + "/" + c.name;
    if (kids[i] & kDataFlag) return Bad(at + ": the property is data, not a group");
    if (c.type == Property::Type::kCompound) {
      MCW_RETURN_IF_ERROR(ParseCompound(kids[i], &c, at, depth + 1));
    } else {
      c.group = kids[i];
    }
  }
  return Status::Ok();
}

Status Archive::ParsePropertyHeaders(const std::string& data, std::vector<Property>* out,
                                     const std::string& where) {
  Cursor c(data);
  while (!c.done()) {
    Property p;
    uint32_t info = 0;
    const std::string bad = where + ": property header " + std::to_string(out->size());
    if (!c.U32(&info)) return Bad(bad + ": truncated");
    const uint32_t ptype = info & 3, hint = (info >> 2) & 3;
    if (ptype == 3) return Bad(bad + ": property type 3 does not exist");
    if (hint == 3) return Bad(bad + ": size hint 3 does not exist");
    p.type = static_cast<Property::Type>(ptype);
    if (p.type != Property::Type::kCompound) {
      const uint32_t pod = (info >> 4) & 0xf;
      if (pod > 13) return Bad(bad + ": POD type " + std::to_string(pod) + " does not exist");
      p.pod = static_cast<Pod>(pod);
      p.extent = static_cast<uint8_t>((info >> 12) & 0xff);
      p.homogenous = (info & 0x400) != 0;
      if (!c.Hinted(hint, &p.num_samples)) return Bad(bad + ": truncated");
      if (info & 0x200) {
        if (!c.Hinted(hint, &p.first_changed) || !c.Hinted(hint, &p.last_changed))
          return Bad(bad + ": truncated");
      } else if (info & 0x800) {
        p.first_changed = p.last_changed = 0;
      } else {
        p.first_changed = 1;
        p.last_changed = p.num_samples == 0 ? 0 : p.num_samples - 1;
      }
      if (p.num_samples > 0 && !(p.first_changed == 0 && p.last_changed == 0) &&
          (p.first_changed == 0 || p.last_changed < p.first_changed - 1 ||
           p.last_changed >= p.num_samples)) {
        return Bad(bad + ": changed samples " + std::to_string(p.first_changed) + ".." +
                   std::to_string(p.last_changed) + " of " + std::to_string(p.num_samples));
      }
      if (info & 0x100) {
        if (!c.Hinted(hint, &p.time_sampling)) return Bad(bad + ": truncated");
      }
      if (p.time_sampling >= time_samplings_.size()) {
        return Bad(bad + ": time sampling " + std::to_string(p.time_sampling) + " of " +
                   std::to_string(time_samplings_.size()));
      }
    }
    uint32_t name_size = 0;
    if (!c.Hinted(hint, &name_size) || !c.Bytes(name_size, &p.name))
      return Bad(bad + ": truncated name");
    const uint32_t md_index = (info >> 20) & 0xff;
    if (md_index == 0xff) {
      uint32_t n = 0;
      if (!c.Hinted(hint, &n) || !c.Bytes(n, &p.metadata)) return Bad(bad + ": truncated metadata");
    } else if (md_index < indexed_metadata_.size()) {
      p.metadata = indexed_metadata_[md_index];
    } else {
      return Bad(bad + ": metadata index " + std::to_string(md_index) + " out of range");
    }
    MCW_RETURN_IF_ERROR(Charge(1));
    out->push_back(std::move(p));
  }
  return Status::Ok();
}

const TimeSampling& Archive::SamplingOf(const Property& p) const {
  return time_samplings_[p.time_sampling < time_samplings_.size() ? p.time_sampling : 0];
}

StatusOr<Sample> Archive::ReadSample(const Property& p, uint32_t i) const {
  if (p.type == Property::Type::kCompound)
    return InternalError(path() + ": ReadSample of a compound property");
  if (i >= p.num_samples) {
    return Bad(p.name + ": sample " + std::to_string(i) + " asked, the property has " +
               std::to_string(p.num_samples));
  }
  if (p.group != cached_group_ || p.group == 0) {
    cached_group_ = 0;
    MCW_RETURN_IF_ERROR(ReadGroup(p.group, &cached_children_));
    cached_group_ = p.group;
  }
  const std::vector<uint64_t>& kids = cached_children_;
  Sample s;
  s.stored_index = p.StoredIndex(i);
  const uint64_t per = p.type == Property::Type::kArray ? 2 : 1;
  if (uint64_t(s.stored_index) * per + per > kids.size()) {
    return Bad(p.name + ": sample " + std::to_string(i) + " is stored sample " +
               std::to_string(s.stored_index) + " but the property stores " +
               std::to_string(kids.size() / per));
  }
  std::string raw;
  s.entry = kids[s.stored_index * per];
  MCW_RETURN_IF_ERROR(ReadData(kids[s.stored_index * per], &raw, file_.size()));
  if (!raw.empty() && raw.size() < 16)
    return Bad(p.name + ": sample " + std::to_string(i) + " is shorter than its key");
  if (!raw.empty()) {
    std::memcpy(s.key.data(), raw.data(), 16);
    s.bytes = raw.substr(16);
  }
  const uint32_t value_bytes = PodBytes(p.pod) * std::max<uint32_t>(p.extent, 1);
  if (p.pod != Pod::kString && p.pod != Pod::kWstring && s.bytes.size() % value_bytes != 0) {
    return Bad(p.name + ": sample " + std::to_string(i) + " is " + std::to_string(s.bytes.size()) +
               " bytes, not a whole number of " + PodName(p.pod) + "[" + std::to_string(p.extent) +
               "] values");
  }
  if (per == 2) {
    std::string dims;
    MCW_RETURN_IF_ERROR(ReadData(kids[s.stored_index * 2 + 1], &dims, 8 * 64));
    if (dims.size() % 8 != 0)
      return Bad(p.name + ": sample " + std::to_string(i) + ": dimensions not whole u64s");
    for (size_t k = 0; k < dims.size(); k += 8) s.dims.push_back(LoadLE64(dims.data() + k));
  }
  return s;
}

}  // namespace mcw::abc
