// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The .mcw container.
//
//   file   := signature header_chunk connectivity_chunk extra_chunk* gof_chunk* index_chunk footer
//   signature := 89 'M' 'C' 'W' 0D 0A 1A 0A      (binary-safe, like PNG's)
//   chunk  := u32 type | u64 payload_length | payload | u32 crc32c(type, length, payload)
//   footer := u64 offset of the index chunk | u32 crc32c of those 8 bytes | "MCWE"
// All integers little-endian. The header chunk holds the format version (a
// reader rejects newer ones), the codec settings, the grid and the source
// metadata; the index lists every GOF chunk's offset and frames, so a decoder
// seeks straight to the GOFs a frame range needs. Every length is checked
// against the file size and every chunk against its CRC before use.
// Between the connectivity and the first GOF come optional chunks: the
// metadata chunk (META: var count, then count x (str key, str value), each str
// a var length and its bytes), the mesh's static attributes (ATTR, format
// 1.1, or ATR2, format 1.2: attributes.h), and chunks of types a reader does not know,
// which it checks (framing, CRC) and skips, so later versions can add some.
// Versions: HEAD's u16 is the major version (a reader refuses a newer one);
// the minor version is META's "format.minor" (absent: 0), raised by a change
// that old readers can ignore (new chunk types, new metadata keys): every
// minor of a major is readable. See docs/format.md, section 5.3.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "io/io.h"
#include "pipeline/entropy/attributes.h"
#include "pipeline/gof.h"

namespace mcw {

constexpr uint8_t kMcwSignature[8] = {0x89, 'M', 'C', 'W', 0x0D, 0x0A, 0x1A, 0x0A};
// The newest major version this code reads (and writes, for files with
// affine GOFs); files without them are written as version 1, byte for byte
// as before (docs/format.md 5.3).
constexpr uint16_t kMcwFormatVersion = 2;
constexpr uint16_t kMcwBaseFormatVersion = 1;
constexpr uint32_t FourCC(char a, char b, char c, char d) {
  return uint32_t(uint8_t(a)) | uint32_t(uint8_t(b)) << 8 | uint32_t(uint8_t(c)) << 16 |
         uint32_t(uint8_t(d)) << 24;
}
constexpr uint32_t kChunkHeader = FourCC('H', 'E', 'A', 'D');
constexpr uint32_t kChunkConnectivity = FourCC('C', 'O', 'N', 'N');
constexpr uint32_t kChunkGof = FourCC('G', 'O', 'F', ' ');
constexpr uint32_t kChunkIndex = FourCC('I', 'N', 'D', 'X');
constexpr uint32_t kChunkMetadata = FourCC('M', 'E', 'T', 'A');
// The mesh's static attributes (attributes.h), one chunk type per coding,
// at most one such chunk per file; older readers skip a type they do not
// know. The encoder writes kChunkAttributes (AttributeCoding::kPredicted,
// format 1.2); kChunkAttributesDelta (kDelta, format 1.1) is read only.
constexpr uint32_t kChunkAttributes = FourCC('A', 'T', 'R', '2');
constexpr uint32_t kChunkAttributesDelta = FourCC('A', 'T', 'T', 'R');
// The minor version (META "format.minor") of a file the encoder writes with
// attributes (1.2; an ATTR file of 1.1 stays readable); files without
// attributes stay 1.0, byte for byte.
constexpr uint32_t kAttributesFormatMinor = 2;
constexpr uint32_t kDeltaAttributesFormatMinor = 1;
constexpr uint32_t kFooterMagic = FourCC('M', 'C', 'W', 'E');
constexpr size_t kChunkFraming = 4 + 8 + 4;
constexpr size_t kFooterSize = 16;
// Limits a reader accepts (hostile files must not size allocations freely).
constexpr uint32_t kMaxVertices = 1u << 26;
constexpr uint32_t kMaxGofSize = 256;
// Lifting levels: 2^8 = 256 frames is the longest GOF, so more are never
// effective (HEAD and GOF chunks with more are refused).
constexpr uint32_t kMaxLevels = 8;

struct FileHeader {
  uint16_t version = kMcwBaseFormatVersion;
  CodecConfig config;
  SourceInfo source;
  uint64_t faces = 0, corners = 0;
};

std::vector<uint8_t> SerializeHeader(const FileHeader& h);
Status ParseHeader(const uint8_t* data, size_t size, FileHeader* h);

// Key/value pairs of the metadata chunk, in file order. The encoder writes
// "encoder" = "mcw " + Version().
using Metadata = std::vector<std::pair<std::string, std::string>>;
std::vector<uint8_t> SerializeMetadata(const Metadata& m);
Status ParseMetadata(const uint8_t* data, size_t size, Metadata* m);

struct IndexEntry {
  uint64_t offset = 0;  // of the chunk (its type field)
  uint32_t first_frame = 0, frames = 0;
};
std::vector<uint8_t> SerializeIndex(const std::vector<IndexEntry>& index);
Status ParseIndex(const uint8_t* data, size_t size, std::vector<IndexEntry>* index);

// Appends one framed chunk to `out`.
void AppendChunk(std::vector<uint8_t>* out, uint32_t type, const std::vector<uint8_t>& payload);
std::vector<uint8_t> MakeFooter(uint64_t index_offset);

// Random access to the bytes of a .mcw (a file or memory).
class ByteSource {
 public:
  virtual ~ByteSource() = default;
  virtual uint64_t size() const = 0;
  virtual Status Read(uint64_t offset, size_t n, uint8_t* out) const = 0;
  virtual const std::string& name() const = 0;
};
StatusOr<std::unique_ptr<ByteSource>> OpenFileSource(const std::string& path);
std::unique_ptr<ByteSource> MakeMemorySource(std::vector<uint8_t> bytes, std::string name);

// Reads and verifies the chunk at `offset` (type must match); payload returned.
Status ReadChunk(const ByteSource& src, uint64_t offset, uint32_t type,
                 std::vector<uint8_t>* payload, uint64_t* next_offset = nullptr);
// The same for a chunk of any type, which is returned in `type`.
Status ReadAnyChunk(const ByteSource& src, uint64_t offset, uint32_t* type,
                    std::vector<uint8_t>* payload, uint64_t* next_offset);

// Everything but the GOFs: header, connectivity, index.
struct Container {
  FileHeader header;
  Mesh mesh;
  std::vector<IndexEntry> index;
  Metadata metadata;
  MeshAttributes attributes;  // from the ATTR or ATR2 chunk; empty without one
  AttributesLayout attributes_layout;
  bool has_attributes = false;  // an ATTR chunk was read
  // header_bytes includes the extra chunks but ATTR / ATR2, whose chunk is attributes_bytes.
  uint64_t header_bytes = 0, connectivity_bytes = 0, index_bytes = 0, attributes_bytes = 0;
};
Status OpenContainer(const ByteSource& src, Container* c);

}  // namespace mcw
