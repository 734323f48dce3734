// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// A GOF chunk's payload (see gof_header.h): the fields in order once
// (GofFields), with a writer and a reader to walk them.
#include "pipeline/format/gof_header.h"

#include "pipeline/model/affine.h"
#include "pipeline/format/bytes.h"

namespace mcw {
namespace {

// The payload in order, for both directions: `io` is a PayloadWriter (`h`
// const, its fields written) or a PayloadReader (`h` filled, each group of
// fields checked before anything is sized from it).
template <typename Io, typename Header>
Status GofFields(Io& io, Header& h) {
  io.U8(h.flags);
  io.Var(h.n);
  io.Var(h.levels);
  io.Var(h.clusters);
  io.Var(h.disp_step);
  io.Var(h.key_step);
  if (h.flags & GofHeader::kAffine) {
    io.Var(h.blend_radius);
    io.Var(h.affine_shift);
  }
  MCW_RETURN_IF_ERROR(io.Steps(h));
  io.Section(h.key, h.key_size);
  io.Section(h.labels, h.labels_size);
  io.Section(h.disp, h.disp_size);
  io.Section(h.coef, h.coef_size);
  MCW_RETURN_IF_ERROR(io.SectionsInside("GOF sections run past the chunk"));
  if (h.flags & GofHeader::kCorrections) io.Section(h.corr, h.corr_size);
  MCW_RETURN_IF_ERROR(io.SectionsInside("GOF corrections run past the chunk"));
  return io.End();
}

class PayloadWriter {
 public:
  void U8(uint8_t v) { w_.U8(v); }
  void Var(uint64_t v) { w_.Var(v); }
  Status Steps(const GofHeader& h) {
    w_.Var(h.steps.size());
    for (int32_t s : h.steps) w_.Var(uint32_t(s));
    return Status::Ok();
  }
  void Section(const uint8_t* data, size_t size) {
    w_.Var(size);
    w_.Bytes(data, size);
  }
  Status SectionsInside(const char*) { return Status::Ok(); }
  Status End() { return Status::Ok(); }
  std::vector<uint8_t>& data() { return w_.data(); }

 private:
  ByteWriter w_;
};

class PayloadReader {
 public:
  PayloadReader(const uint8_t* payload, size_t size) : r_(payload, size) {}
  void U8(uint8_t& v) { v = r_.U8(); }
  void Var(uint64_t& v) { v = r_.Var(); }
  // The step count, checked with every field before it (a truncated
  // payload reads as zeros, which fail too), then the steps.
  Status Steps(GofHeader& h) {
    const uint64_t S = r_.Var();
    if (!r_.ok() || h.n == 0 || h.n > 65536 || h.levels > 16 || S > h.levels + 1 ||
        h.clusters == 0 || h.disp_step == 0 || h.disp_step > (1u << 30) || h.key_step == 0 ||
        h.key_step > (1u << 30) || (h.flags & ~7u) || h.blend_radius > kMaxBlendRadius ||
        h.affine_shift > kMaxAffineShift) {
      return CorruptError("GOF header fields out of range");
    }
    for (uint64_t s = 0; s < S; ++s) {
      const uint64_t step = r_.Var();
      if (step == 0 || step > (1u << 30)) return CorruptError("GOF quantization step out of range");
      h.steps.push_back(static_cast<int32_t>(step));
    }
    return Status::Ok();
  }
  // A section inside the payload, unless one before it ran past the end.
  void Section(const uint8_t*& data, size_t& size) {
    if (inside_ && !r_.Blob(&data, &size)) inside_ = false;
  }
  Status SectionsInside(const char* what) { return inside_ ? Status::Ok() : CorruptError(what); }
  Status End() {
    if (!r_.ok() || r_.remaining() != 0) return CorruptError("GOF chunk has trailing bytes");
    return Status::Ok();
  }

 private:
  ByteReader r_;
  bool inside_ = true;
};

}  // namespace

std::vector<uint8_t> SerializeGofHeader(const GofHeader& h) {
  PayloadWriter w;
  (void)GofFields(w, h);  // the writer never fails
  return std::move(w.data());
}

Status ParseGofHeader(const uint8_t* payload, size_t size, GofHeader* h) {
  *h = GofHeader();
  PayloadReader r(payload, size);
  return GofFields(r, *h);
}

}  // namespace mcw
