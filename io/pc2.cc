// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// PC2 (POINTCACHE2) vertex caches, as written by 3ds Max and Blender.
//
// Layout, little-endian:
//   char[12] "POINTCACHE2\0" | int32 version (1) | int32 points |
//   float start_frame | float sample_rate | int32 samples |
//   samples * points * float32 xyz
// The reader checks the file length against the header before reading any
// frame, then serves frame ranges by seeking.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "io/endian.h"
#include "io/file.h"
#include "io/reader_base.h"

namespace mcw {
namespace {

constexpr char kPc2Magic[12] = {'P', 'O', 'I', 'N', 'T', 'C', 'A', 'C', 'H', 'E', '2', '\0'};
constexpr uint64_t kPc2HeaderBytes = 32;

class Pc2Reader final : public BasicReader {
 public:
  Status Open(const std::string& path, const OpenOptions& options) {
    path_ = path;
    MCW_ASSIGN_OR_RETURN(file_, InputFile::Open(path));
    unsigned char h[kPc2HeaderBytes];
    if (file_.size() < kPc2HeaderBytes) {
      return TruncatedError(path + ": " + std::to_string(file_.size()) +
                            " bytes, shorter than the 32-byte PC2 header");
    }
    MCW_RETURN_IF_ERROR(file_.ReadAt(0, h, sizeof h));
    if (std::memcmp(h, kPc2Magic, 12) != 0)
      return BadInputError(path + ": not a PC2 file (no POINTCACHE2 signature)");
    int32_t version = static_cast<int32_t>(LoadLE32(h + 12));
    int32_t points = static_cast<int32_t>(LoadLE32(h + 16));
    float start = LoadLEFloat(h + 20);
    float rate = LoadLEFloat(h + 24);
    int32_t samples = static_cast<int32_t>(LoadLE32(h + 28));
    if (version != 1)
      return BadInputError(path + ": PC2 version " + std::to_string(version) + " (only 1 exists)");
    if (points <= 0)
      return BadInputError(path + ": PC2 header says " + std::to_string(points) + " points");
    if (samples < 0)
      return BadInputError(path + ": PC2 header says " + std::to_string(samples) + " samples");
    if (samples == 0) return BadInputError(path + ": no frames (PC2 header says 0 samples)");
    // Decoded files restore these: a NaN start frame would travel on.
    if (!std::isfinite(start))
      return BadInputError(path + ": PC2 header: start frame is not a finite number");
    if (!std::isfinite(rate))
      return BadInputError(path + ": PC2 header: sample rate is not a finite number");
    const uint64_t expected = kPc2HeaderBytes + uint64_t(samples) * uint64_t(points) * 12;
    if (file_.size() != expected) {
      const std::string what =
          file_.size() < expected ? "truncated" : "longer than its header says";
      Status s(file_.size() < expected ? StatusCode::kTruncated : StatusCode::kBadInput,
               path + ": " + what + ": header says " + std::to_string(samples) + " frames of " +
                   std::to_string(points) + " points (" + std::to_string(expected) +
                   " bytes), file has " + std::to_string(file_.size()) + " bytes");
      return s;
    }
    vertex_count_ = static_cast<uint32_t>(points);
    frame_count_ = static_cast<uint32_t>(samples);
    info_.format = SourceFormat::kPc2;
    info_.pc2_start_frame = start;
    info_.pc2_sample_rate = rate;
    return AttachMesh(path, vertex_count_, options, &mesh_, &has_mesh_, &attributes_, &warnings_);
  }

  Status ReadFrames(uint32_t first, uint32_t count, float* out) override {
    MCW_RETURN_IF_ERROR(CheckRange(first, count));
    const size_t n = size_t(count) * vertex_count_ * 3;
    const uint64_t offset = kPc2HeaderBytes + uint64_t(first) * vertex_count_ * 12;
    MCW_RETURN_IF_ERROR(file_.ReadAt(offset, out, n * 4));
    if constexpr (std::endian::native == std::endian::big) {
      for (size_t i = 0; i < n; ++i) out[i] = LoadLEFloat(&out[i]);
    }
    return CheckFinite(path_, first, vertex_count_, out, count);
  }

 private:
  InputFile file_;
};

}  // namespace

StatusOr<std::unique_ptr<FrameReader>> OpenPc2(const std::string& path,
                                               const OpenOptions& options) {
  auto r = std::make_unique<Pc2Reader>();
  MCW_RETURN_IF_ERROR(r->Open(path, options));
  return std::unique_ptr<FrameReader>(std::move(r));
}

Status WritePc2Frames(FrameReader& reader, AtomicFile& out, uint32_t frames_per_read,
                      std::vector<float>* first_frame) {
  const uint32_t V = reader.vertex_count(), F = reader.frame_count();
  unsigned char h[kPc2HeaderBytes];
  std::memcpy(h, kPc2Magic, 12);
  StoreLE32(h + 12, 1);
  StoreLE32(h + 16, V);
  // A PC2 source keeps its own start and rate; otherwise frames start at 0, one per sample.
  const SourceInfo& info = reader.info();
  StoreLEFloat(h + 20, info.format == SourceFormat::kPc2 ? info.pc2_start_frame : 0.f);
  StoreLEFloat(h + 24, info.format == SourceFormat::kPc2 ? info.pc2_sample_rate : 1.f);
  StoreLE32(h + 28, F);
  MCW_RETURN_IF_ERROR(out.Write(h, sizeof h));
  const uint32_t chunk = std::min(StreamChunkFrames(reader, frames_per_read), F);
  auto page = PageBuffer::Allocate(size_t(chunk) * V * 3 * sizeof(float));
  if (!page.ok())
    return Status(page.status().code(), reader.path() + ": " + page.status().message());
  float* buf = static_cast<float*>(page->data());
  for (uint32_t f = 0; f < F; f += chunk) {
    uint32_t n = std::min(chunk, F - f);
    MCW_RETURN_IF_ERROR(reader.ReadFrames(f, n, buf));
    if (f == 0 && first_frame) first_frame->assign(buf, buf + size_t(V) * 3);
    const size_t count = size_t(n) * V * 3;
    if constexpr (std::endian::native == std::endian::big) {
      for (size_t i = 0; i < count; ++i) StoreLEFloat(&buf[i], buf[i]);
    }
    MCW_RETURN_IF_ERROR(out.Write(buf, count * 4));
  }
  return Status::Ok();
}

}  // namespace mcw
