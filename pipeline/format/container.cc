// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
#include "pipeline/format/container.h"

#include <cmath>
#include <cstring>

#include "io/file.h"
#include "pipeline/format/bytes.h"
#include "pipeline/entropy/connectivity.h"
#include "pipeline/format/crc32c.h"

namespace mcw {

namespace {

// A frame name from a hostile file becomes an output file name: keep it to a
// plain base name.
bool SafeFileName(const std::string& s) {
  if (s.empty() || s.size() > 255 || s == "." || s == "..") return false;
  for (char c : s)
    if (c == '/' || c == '\0' || c == '\\') return false;
  return true;
}

class FileSource final : public ByteSource {
 public:
  explicit FileSource(InputFile f) : f_(std::move(f)) {}
  uint64_t size() const override { return f_.size(); }
  Status Read(uint64_t offset, size_t n, uint8_t* out) const override {
    return f_.ReadAt(offset, out, n);
  }
  const std::string& name() const override { return f_.path(); }

 private:
  InputFile f_;
};

class MemorySource final : public ByteSource {
 public:
  MemorySource(std::vector<uint8_t> b, std::string name)
      : b_(std::move(b)), name_(std::move(name)) {}
  uint64_t size() const override { return b_.size(); }
  Status Read(uint64_t offset, size_t n, uint8_t* out) const override {
    if (offset > b_.size() || n > b_.size() - offset)
      return TruncatedError(name_ + ": read past the end");
    if (n > 0) std::memcpy(out, b_.data() + offset, n);  // an empty read may come with a null `out`
    return Status::Ok();
  }
  const std::string& name() const override { return name_; }

 private:
  std::vector<uint8_t> b_;
  std::string name_;
};

std::string TypeName(uint32_t t) {
  std::string s(4, ' ');
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>(t >> (8 * i));
    s[i] = (c >= 32 && c < 127) ? c : '?';
  }
  return s;
}

}  // namespace

StatusOr<std::unique_ptr<ByteSource>> OpenFileSource(const std::string& path) {
  MCW_ASSIGN_OR_RETURN(InputFile f, InputFile::Open(path));
  return std::unique_ptr<ByteSource>(std::make_unique<FileSource>(std::move(f)));
}

std::unique_ptr<ByteSource> MakeMemorySource(std::vector<uint8_t> bytes, std::string name) {
  return std::make_unique<MemorySource>(std::move(bytes), std::move(name));
}

std::vector<uint8_t> SerializeHeader(const FileHeader& h) {
  ByteWriter w;
  const CodecConfig& c = h.config;
  w.U16(h.version);
  w.Var(c.vertices);
  w.Var(c.frames);
  w.Var(c.gof_size);
  w.U8(static_cast<uint8_t>(c.scheme));
  w.Var(c.levels);
  w.U8(static_cast<uint8_t>(c.compensation));
  w.U8(static_cast<uint8_t>(c.predictor));
  w.U8(static_cast<uint8_t>(c.target));
  w.F64(c.target_value);
  w.F64(c.grid.step);
  for (int i = 0; i < 3; ++i) w.F64(c.grid.origin[i]);
  w.Var(h.faces);
  w.Var(h.corners);
  const SourceInfo& s = h.source;
  w.U8(static_cast<uint8_t>(s.format));
  w.F64(s.frame_rate);
  w.F32(s.pc2_start_frame);
  w.F32(s.pc2_sample_rate);
  w.Var(s.mdd_times.size());
  for (float t : s.mdd_times) w.F32(t);
  w.Var(s.frame_names.size());
  for (const std::string& n : s.frame_names) w.Str(n);
  return std::move(w.data());
}

Status ParseHeader(const uint8_t* data, size_t size, FileHeader* h) {
  ByteReader r(data, size);
  h->version = r.U16();
  if (r.ok() && h->version > kMcwFormatVersion) {
    return BadInputError("format version " + std::to_string(h->version) +
                         " is newer than this mcw reads (" + std::to_string(kMcwFormatVersion) +
                         "): upgrade mcw");
  }
  if (r.ok() && h->version == 0) return CorruptError("format version 0");
  CodecConfig& c = h->config;
  const uint64_t V = r.Var(), F = r.Var(), gof = r.Var();
  const uint8_t scheme = r.U8();
  const uint64_t levels = r.Var();
  const uint8_t comp = r.U8(), pred = r.U8(), target = r.U8();
  c.target_value = r.F64();
  c.grid.step = r.F64();
  for (int i = 0; i < 3; ++i) c.grid.origin[i] = r.F64();
  h->faces = r.Var();
  h->corners = r.Var();
  if (!r.ok()) return TruncatedError("header chunk too short");
  if (V == 0 || V > kMaxVertices)
    return CorruptError("vertex count " + std::to_string(V) + " out of range");
  if (F == 0 || F > (1u << 31))
    return CorruptError("frame count " + std::to_string(F) + " out of range");
  if (gof == 0 || gof > kMaxGofSize)
    return CorruptError("GOF size " + std::to_string(gof) + " out of range");
  if (scheme > 2 || levels > kMaxLevels || comp > (h->version >= 2 ? 3 : 2) || pred > 1 ||
      target > 3) {
    return CorruptError("unknown codec settings");
  }
  if (!std::isfinite(c.target_value) || c.target_value < 0)
    return CorruptError("invalid target value");
  if (!(c.grid.step > 0) || !std::isfinite(c.grid.step) || !std::isfinite(c.grid.origin[0]) ||
      !std::isfinite(c.grid.origin[1]) || !std::isfinite(c.grid.origin[2])) {
    return CorruptError("invalid coding grid");
  }
  if (h->corners >= (uint64_t(1) << 32) || h->faces > h->corners / 3)
    return CorruptError("face counts out of range");
  c.vertices = static_cast<uint32_t>(V);
  c.frames = static_cast<uint32_t>(F);
  c.gof_size = static_cast<uint32_t>(gof);
  c.scheme = static_cast<kernels::Scheme>(scheme);
  c.levels = static_cast<uint32_t>(levels);
  c.compensation = static_cast<Compensation>(comp);
  c.format_version = h->version;
  c.predictor = static_cast<Predictor>(pred);
  c.target = static_cast<TargetKind>(target);
  SourceInfo& s = h->source;
  const uint8_t fmt = r.U8();
  if (fmt > 4) return CorruptError("unknown source format");
  s.format = static_cast<SourceFormat>(fmt);
  s.frame_rate = r.F64();
  s.pc2_start_frame = r.F32();
  s.pc2_sample_rate = r.F32();
  if (!(s.frame_rate >= 0) || !std::isfinite(s.frame_rate) || !std::isfinite(s.pc2_start_frame) ||
      !std::isfinite(s.pc2_sample_rate)) {
    return CorruptError("invalid source timing");
  }
  const uint64_t times = r.Var();
  if (!r.ok() || (times != 0 && times != F) || times * 4 > r.remaining())
    return CorruptError("bad frame time table");
  s.mdd_times.resize(times);
  for (auto& t : s.mdd_times) {
    t = r.F32();
    if (!std::isfinite(t)) return CorruptError("bad frame time table");
  }
  const uint64_t names = r.Var();
  if (!r.ok() || (names != 0 && names != F) || names > r.remaining())
    return CorruptError("bad frame name table");
  s.frame_names.resize(names);
  for (auto& n : s.frame_names) {
    n = r.Str(255);
    if (!r.ok() || !SafeFileName(n)) return CorruptError("bad frame file name");
  }
  if (!r.ok()) return TruncatedError("header chunk too short");
  if (r.remaining() != 0) return CorruptError("header chunk has trailing bytes");
  return Status::Ok();
}

std::vector<uint8_t> SerializeIndex(const std::vector<IndexEntry>& index) {
  ByteWriter w;
  w.Var(index.size());
  for (const IndexEntry& e : index) {
    w.U64(e.offset);
    w.Var(e.first_frame);
    w.Var(e.frames);
  }
  return std::move(w.data());
}

Status ParseIndex(const uint8_t* data, size_t size, std::vector<IndexEntry>* index) {
  ByteReader r(data, size);
  const uint64_t n = r.Var();
  if (!r.ok() || n > r.remaining() / 10) return CorruptError("index count out of range");
  index->resize(n);
  for (IndexEntry& e : *index) {
    e.offset = r.U64();
    const uint64_t first = r.Var(), frames = r.Var();
    if (first > (1u << 31) || frames > kMaxGofSize) return CorruptError("index entry out of range");
    e.first_frame = static_cast<uint32_t>(first);
    e.frames = static_cast<uint32_t>(frames);
  }
  if (!r.ok() || r.remaining() != 0) return CorruptError("malformed index");
  return Status::Ok();
}

void AppendChunk(std::vector<uint8_t>* out, uint32_t type, const std::vector<uint8_t>& payload) {
  ByteWriter w;
  w.U32(type);
  w.U64(payload.size());
  uint32_t crc = Crc32c(w.data().data(), w.size());
  crc = Crc32c(payload.data(), payload.size(), crc);
  out->insert(out->end(), w.data().begin(), w.data().end());
  out->insert(out->end(), payload.begin(), payload.end());
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<uint8_t>(crc >> (8 * i)));
}

std::vector<uint8_t> MakeFooter(uint64_t index_offset) {
  ByteWriter w;
  w.U64(index_offset);
  w.U32(Crc32c(w.data().data(), 8));
  w.U32(kFooterMagic);
  return std::move(w.data());
}

namespace {

// expected == 0: any type.
Status ReadChunkOf(const ByteSource& src, uint64_t offset, uint32_t expected, uint32_t* type,
                   std::vector<uint8_t>* payload, uint64_t* next_offset) {
  const std::string where = src.name() + ": chunk at byte " + std::to_string(offset);
  if (offset > src.size() || src.size() - offset < kChunkFraming)
    return TruncatedError(where + " is cut off");
  uint8_t head[12];
  MCW_RETURN_IF_ERROR(src.Read(offset, 12, head));
  ByteReader r(head, 12);
  const uint32_t got_type = r.U32();
  const uint64_t len = r.U64();
  if (expected != 0 && got_type != expected) {
    return CorruptError(where + ": expected " + TypeName(expected) + ", found " +
                        TypeName(got_type));
  }
  if (len > src.size() - offset - kChunkFraming)
    return TruncatedError(where + ": length runs past the end of the file");
  payload->resize(len);
  MCW_RETURN_IF_ERROR(src.Read(offset + 12, len, payload->data()));
  uint8_t tail[4];
  MCW_RETURN_IF_ERROR(src.Read(offset + 12 + len, 4, tail));
  const uint32_t want = uint32_t(tail[0]) | uint32_t(tail[1]) << 8 | uint32_t(tail[2]) << 16 |
                        uint32_t(tail[3]) << 24;
  const uint32_t crc = Crc32c(payload->data(), payload->size(), Crc32c(head, 12));
#ifndef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION
  // (Fuzz builds skip this check so that mutated inputs reach the parsers
  // behind it; everywhere else a mismatch is an error.)
  if (crc != want)
    return CorruptError(where + " (" + TypeName(got_type) + "): CRC mismatch, the data is corrupt");
#else
  (void)crc;
  (void)want;
#endif
  if (type) *type = got_type;
  if (next_offset) *next_offset = offset + kChunkFraming + len;
  return Status::Ok();
}

}  // namespace

Status ReadChunk(const ByteSource& src, uint64_t offset, uint32_t type,
                 std::vector<uint8_t>* payload, uint64_t* next_offset) {
  return ReadChunkOf(src, offset, type, nullptr, payload, next_offset);
}

Status ReadAnyChunk(const ByteSource& src, uint64_t offset, uint32_t* type,
                    std::vector<uint8_t>* payload, uint64_t* next_offset) {
  return ReadChunkOf(src, offset, 0, type, payload, next_offset);
}

std::vector<uint8_t> SerializeMetadata(const Metadata& m) {
  ByteWriter w;
  w.Var(m.size());
  for (const auto& [key, value] : m) {
    w.Str(key);
    w.Str(value);
  }
  return std::move(w.data());
}

Status ParseMetadata(const uint8_t* data, size_t size, Metadata* m) {
  ByteReader r(data, size);
  const uint64_t n = r.Var();
  // Each pair takes two bytes at least: the count cannot exceed the payload.
  if (!r.ok() || n > size / 2) return CorruptError("metadata: bad entry count");
  m->clear();
  for (uint64_t i = 0; i < n; ++i) {
    const uint8_t *k = nullptr, *v = nullptr;
    size_t kn = 0, vn = 0;
    if (!r.Blob(&k, &kn) || !r.Blob(&v, &vn))
      return CorruptError("metadata: entry " + std::to_string(i) + " is cut off");
    m->emplace_back(std::string(reinterpret_cast<const char*>(k), kn),
                    std::string(reinterpret_cast<const char*>(v), vn));
  }
  if (!r.ok() || r.remaining() != 0) return CorruptError("metadata: bytes after the last entry");
  return Status::Ok();
}

namespace {

// The signature, then the header chunk (c->header): returns where the
// header chunk ends.
StatusOr<uint64_t> ReadSignatureAndHeader(const ByteSource& src, Container* c) {
  const std::string& name = src.name();
  if (src.size() < sizeof kMcwSignature)
    return TruncatedError(name + ": too short for an .mcw file");
  uint8_t sig[8];
  MCW_RETURN_IF_ERROR(src.Read(0, 8, sig));
  if (std::memcmp(sig, kMcwSignature, 8) != 0)
    return BadInputError(name + ": not an .mcw file (bad signature)");
  std::vector<uint8_t> payload;
  uint64_t next = 0;
  MCW_RETURN_IF_ERROR(ReadChunk(src, 8, kChunkHeader, &payload, &next));
  Status hs = ParseHeader(payload.data(), payload.size(), &c->header);
  if (!hs.ok()) return hs.WithContext(name);
  // Sizes from the header are checked against the file before they size
  // anything: every vertex costs the key frames at least a bit per 64 bytes
  // of file in any file mcw writes, so a small file cannot claim a huge mesh.
  if (uint64_t(c->header.config.vertices) > 64 * src.size()) {
    return CorruptError(name + ": header claims " + std::to_string(c->header.config.vertices) +
                        " vertices, impossible in a file of " + std::to_string(src.size()) +
                        " bytes");
  }
  return next;
}

// The connectivity chunk at `at` (c->mesh, c->connectivity_bytes).
Status ReadConnectivity(const ByteSource& src, uint64_t at, Container* c) {
  std::vector<uint8_t> payload;
  uint64_t next = 0;
  MCW_RETURN_IF_ERROR(ReadChunk(src, at, kChunkConnectivity, &payload, &next));
  c->connectivity_bytes = next - at;
  Status cs = DecodeConnectivity(payload.data(), payload.size(), c->header.config.vertices,
                                 c->header.faces, c->header.corners, &c->mesh);
  if (!cs.ok()) return cs.WithContext(src.name());
  return Status::Ok();
}

// The footer, then the index chunk it points at, after `extras_at` (where
// the chunks after the connectivity start): c->index, c->index_bytes, its
// GOF count checked against the header. Returns where the index starts.
StatusOr<uint64_t> ReadFooterAndIndex(const ByteSource& src, uint64_t extras_at, Container* c) {
  const std::string& name = src.name();
  if (src.size() < extras_at + kFooterSize)
    return TruncatedError(name + ": file is cut off (no index)");
  uint8_t foot[kFooterSize];
  MCW_RETURN_IF_ERROR(src.Read(src.size() - kFooterSize, kFooterSize, foot));
  ByteReader fr(foot, kFooterSize);
  const uint64_t index_at = fr.U64();
  const uint32_t fcrc = fr.U32(), magic = fr.U32();
  if (magic != kFooterMagic) return TruncatedError(name + ": file is cut off (no footer)");
#ifndef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION
  if (fcrc != Crc32c(foot, 8)) return CorruptError(name + ": footer CRC mismatch");
#else
  (void)fcrc;
#endif
  if (index_at < extras_at || index_at > src.size() - kFooterSize)
    return CorruptError(name + ": index offset out of range");
  std::vector<uint8_t> payload;
  uint64_t next = 0;
  MCW_RETURN_IF_ERROR(ReadChunk(src, index_at, kChunkIndex, &payload, &next));
  if (next != src.size() - kFooterSize)
    return CorruptError(name + ": bytes between index and footer");
  c->index_bytes = next - index_at + kFooterSize;
  Status is = ParseIndex(payload.data(), payload.size(), &c->index);
  if (!is.ok()) return is.WithContext(name);
  // The index must tile the frames with GOFs of the header's size, in order.
  if (c->index.size() != c->header.config.gof_count())
    return CorruptError(name + ": index has the wrong number of GOFs");
  return index_at;
}

// One attributes chunk (ATTR or ATR2) at `at`, its payload read: c->attributes,
// c->attributes_layout, c->attributes_bytes. A second one is corrupt.
Status ParseAttributesChunk(const ByteSource& src, uint64_t at, uint64_t next, uint32_t type,
                            const std::vector<uint8_t>& payload, Container* c) {
  const std::string what = TypeName(type) + " chunk at byte " + std::to_string(at);
  if (c->has_attributes)
    return CorruptError(src.name() + ": a second attributes chunk (" + what + ")");
  const AttributeCoding coding =
      type == kChunkAttributes ? AttributeCoding::kPredicted : AttributeCoding::kDelta;
  Status as = ParseAttributes(payload.data(), payload.size(), c->mesh, &c->attributes,
                              &c->attributes_layout, coding);
  if (!as.ok()) return as.WithContext(src.name() + ": " + what);
  c->has_attributes = true;
  c->attributes_bytes = next - at;
  return Status::Ok();
}

// The extra chunks in [at, end), from the connectivity to the first GOF (or
// the index): metadata and attributes are read, other types are checked and
// skipped (counted with the header). Returns where the last of them ends
// (`end` in a well-formed file).
StatusOr<uint64_t> ReadExtraChunks(const ByteSource& src, uint64_t at, uint64_t end, Container* c) {
  const std::string& name = src.name();
  std::vector<uint8_t> payload;
  while (at < end) {
    uint32_t type = 0;
    uint64_t next = 0;
    MCW_RETURN_IF_ERROR(ReadAnyChunk(src, at, &type, &payload, &next));
    if (next > end)
      return CorruptError(name + ": chunk at byte " + std::to_string(at) +
                          " overlaps the first GOF");
    if (type == kChunkHeader || type == kChunkConnectivity || type == kChunkGof ||
        type == kChunkIndex) {
      return CorruptError(name + ": a " + TypeName(type) + " chunk at byte " + std::to_string(at) +
                          ", where only other chunk types may be");
    }
    if (type == kChunkMetadata) {
      Status ms = ParseMetadata(payload.data(), payload.size(), &c->metadata);
      if (!ms.ok()) return ms.WithContext(name);
    }
    if (type == kChunkAttributes || type == kChunkAttributesDelta) {
      MCW_RETURN_IF_ERROR(ParseAttributesChunk(src, at, next, type, payload, c));
    } else {
      c->header_bytes += next - at;
    }
    at = next;
  }
  return at;
}

// GOF chunks follow one another with nothing between them, the first right
// after the extra chunks (at `gofs_at`), the index (at `index_at`) right
// after the last: every byte of the file belongs to a chunk (each GOF's CRC
// is checked when it is decoded, or by mcw verify).
Status CheckGofChunksTile(const ByteSource& src, uint64_t gofs_at, uint64_t index_at,
                          const Container& c) {
  const std::string& name = src.name();
  const CodecConfig& cfg = c.header.config;
  uint64_t prev_end = gofs_at;
  for (uint32_t g = 0; g < c.index.size(); ++g) {
    const IndexEntry& e = c.index[g];
    if (e.first_frame != cfg.gof_first(g) || e.frames != cfg.gof_frames(g) ||
        e.offset != prev_end || e.offset + kChunkFraming > index_at) {
      return CorruptError(name + ": index entry " + std::to_string(g) + " is inconsistent");
    }
    uint8_t head[12];
    MCW_RETURN_IF_ERROR(src.Read(e.offset, sizeof head, head));
    ByteReader hr(head, sizeof head);
    const uint32_t type = hr.U32();
    const uint64_t length = hr.U64();
    if (type != kChunkGof || length > index_at - e.offset - kChunkFraming) {
      return CorruptError(name + ": GOF " + std::to_string(g) + " at byte " +
                          std::to_string(e.offset) + " is not a GOF chunk inside the file");
    }
    prev_end = e.offset + kChunkFraming + length;
  }
  if (prev_end != index_at) {
    return CorruptError(name + ": " + std::to_string(index_at - prev_end) +
                        " bytes between the last GOF and the index");
  }
  return Status::Ok();
}

}  // namespace

Status OpenContainer(const ByteSource& src, Container* c) {
  MCW_ASSIGN_OR_RETURN(c->header_bytes, ReadSignatureAndHeader(src, c));
  const uint64_t conn_at = c->header_bytes;
  MCW_RETURN_IF_ERROR(ReadConnectivity(src, conn_at, c));
  const uint64_t extras_at = conn_at + c->connectivity_bytes;
  MCW_ASSIGN_OR_RETURN(const uint64_t index_at, ReadFooterAndIndex(src, extras_at, c));
  const uint64_t extras_end = c->index.empty() ? index_at : c->index[0].offset;
  MCW_ASSIGN_OR_RETURN(const uint64_t gofs_at, ReadExtraChunks(src, extras_at, extras_end, c));
  // An Alembic source's exact frame times (META source.time_sampling; one
  // that does not fit F frames is ignored: metadata never makes a file corrupt).
  for (const auto& [key, value] : c->metadata) {
    if (key == "source.time_sampling")
      ParseTimeSamplingText(value, c->header.config.frames, &c->header.source);
  }
  return CheckGofChunksTile(src, gofs_at, index_at, *c);
}

}  // namespace mcw
