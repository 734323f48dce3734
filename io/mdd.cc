// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// MDD (Motion Designer / LightWave point cache) vertex caches.
//
// Layout, big-endian:
//   int32 frames | int32 points | float times[frames] (seconds) |
//   frames * points * float32 xyz
// Blender 2.4x's exporter wrote one extra frame, the rest pose, in front of the
// animated frames without counting it in the header ("rest frame needed to
// keep frames in sync"). Such a file is accepted with a warning and its leading
// rest frame skipped, so the frames line up with the header's times.
#include <algorithm>
#include <cmath>
#include <vector>

#include "io/endian.h"
#include "io/file.h"
#include "io/reader_base.h"

namespace mcw {
namespace {

class MddReader final : public BasicReader {
 public:
  Status Open(const std::string& path, const OpenOptions& options) {
    path_ = path;
    MCW_ASSIGN_OR_RETURN(file_, InputFile::Open(path));
    if (file_.size() < 8) {
      return TruncatedError(path + ": " + std::to_string(file_.size()) +
                            " bytes, shorter than the 8-byte MDD header");
    }
    unsigned char h[8];
    MCW_RETURN_IF_ERROR(file_.ReadAt(0, h, 8));
    int32_t frames = static_cast<int32_t>(LoadBE32(h));
    int32_t points = static_cast<int32_t>(LoadBE32(h + 4));
    if (frames < 0 || points <= 0) {
      return BadInputError(path + ": MDD header says " + std::to_string(frames) + " frames of " +
                           std::to_string(points) + " points");
    }
    if (frames == 0) return BadInputError(path + ": no frames (MDD header says 0)");
    const uint64_t frame_bytes = uint64_t(points) * 12;
    const uint64_t times_end = 8 + uint64_t(frames) * 4;
    const uint64_t expected = times_end + uint64_t(frames) * frame_bytes;
    data_offset_ = times_end;
    if (file_.size() == expected + frame_bytes) {
      data_offset_ = times_end + frame_bytes;
      warnings_.push_back(path +
                          ": holds one frame more than its header says (old Blender export): "
                          "the leading rest-pose frame is skipped");
    } else if (file_.size() != expected) {
      Status s(file_.size() < expected ? StatusCode::kTruncated : StatusCode::kBadInput,
               path + ": " +
                   (file_.size() < expected ? "truncated" : "longer than its header says") +
                   ": header says " + std::to_string(frames) + " frames of " +
                   std::to_string(points) + " points (" + std::to_string(expected) +
                   " bytes), file has " + std::to_string(file_.size()) + " bytes");
      return s;
    }
    vertex_count_ = static_cast<uint32_t>(points);
    frame_count_ = static_cast<uint32_t>(frames);
    std::vector<unsigned char> t(size_t(frames) * 4);
    MCW_RETURN_IF_ERROR(file_.ReadAt(8, t.data(), t.size()));
    info_.format = SourceFormat::kMdd;
    info_.mdd_times.resize(frames);
    for (int32_t i = 0; i < frames; ++i) {
      info_.mdd_times[i] = LoadBEFloat(&t[size_t(i) * 4]);
      if (!std::isfinite(info_.mdd_times[i])) {
        return BadInputError(path + ": frame time " + std::to_string(i) +
                             " is not a finite number");
      }
    }
    if (frames >= 2) {
      double dt = double(info_.mdd_times[1]) - double(info_.mdd_times[0]);
      if (dt > 0) info_.frame_rate = 1.0 / dt;
    }
    return AttachMesh(path, vertex_count_, options, &mesh_, &has_mesh_, &attributes_, &warnings_);
  }

  Status ReadFrames(uint32_t first, uint32_t count, float* out) override {
    MCW_RETURN_IF_ERROR(CheckRange(first, count));
    const size_t n = size_t(count) * vertex_count_ * 3;
    MCW_RETURN_IF_ERROR(
        file_.ReadAt(data_offset_ + uint64_t(first) * vertex_count_ * 12, out, n * 4));
    for (size_t i = 0; i < n; ++i) out[i] = LoadBEFloat(&out[i]);
    return CheckFinite(path_, first, vertex_count_, out, count);
  }

 private:
  InputFile file_;
  uint64_t data_offset_ = 0;
};

}  // namespace

StatusOr<std::unique_ptr<FrameReader>> OpenMdd(const std::string& path,
                                               const OpenOptions& options) {
  auto r = std::make_unique<MddReader>();
  MCW_RETURN_IF_ERROR(r->Open(path, options));
  return std::unique_ptr<FrameReader>(std::move(r));
}

Status WriteMddFrames(FrameReader& reader, AtomicFile& out, uint32_t frames_per_read,
                      std::vector<float>* first_frame) {
  const uint32_t V = reader.vertex_count(), F = reader.frame_count();
  std::vector<unsigned char> head(8 + size_t(F) * 4);
  StoreBE32(head.data(), F);
  StoreBE32(head.data() + 4, V);
  // Frame times: the source's own when it had them, else from its frame rate (30 fps if unknown).
  const SourceInfo& info = reader.info();
  const double fps = info.frame_rate > 0 ? info.frame_rate : 30.0;
  for (uint32_t f = 0; f < F; ++f) {
    float t = info.mdd_times.size() == F ? info.mdd_times[f] : static_cast<float>(f / fps);
    StoreBEFloat(&head[8 + size_t(f) * 4], t);
  }
  MCW_RETURN_IF_ERROR(out.Write(head.data(), head.size()));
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
    for (size_t i = 0; i < count; ++i) StoreBEFloat(&buf[i], buf[i]);
    MCW_RETURN_IF_ERROR(out.Write(buf, count * 4));
  }
  return Status::Ok();
}

}  // namespace mcw
