// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Decoding: an .mcw file as a FrameReader.
//
// Frame f lies in GOF g = f / T. Rebuilding GOF g needs its own chunk and the
// key frame of GOF g+1 (the right end of its lifting), which is a section of
// GOF g+1's chunk decodable alone; so any frame range costs at most the key
// frame of one GOF more than it covers. GOFs are decoded in parallel batches
// (see Frames), so reading a sequence front to back decodes every GOF once.
#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <iterator>
#include <map>

#include "base/first_error.h"
#include "io/file.h"
#include "pipeline/format/container.h"
#include "pipeline/entropy/corrections.h"
#include "pipeline/kernel_enums.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include "pipeline/gof.h"

namespace mcw {
namespace {

class McwReader final : public FrameReader {
  // A cached GOF's frames: sized without zeroing (each is decoded whole
  // into it) and, being GOF-sized, on huge pages (kernels::AlignedAllocator).
  using GofFrames = kernels::AlignedVector<float>;

 public:
  Status Open(std::unique_ptr<ByteSource> src, const DecodeOptions& options) {
    src_ = std::move(src);
    path_ = src_->name();
    MCW_RETURN_IF_ERROR(OpenContainer(*src_, &c_));
    std::string why;
    kernels_ = kernels::GetKernels(ToKernels(options.backend), &why, options.device);
    if (!kernels_) {
      return UnavailableError(std::string("backend ") + BackendName(options.backend) +
                              " is not available: " + why);
    }
    partial_reads_ = options.partial_reads;
    threads_ = options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
    batch_ = threads_ > 1 ? 2 * threads_ : 1;
    // GOFs decoded at once hold about four GOF-sized buffers each (the
    // coefficients, the quantized values, the rebuilt grid, the frames):
    // at most 1 GiB of them in flight, at least one GOF, however many
    // vertices the file has.
    const uint64_t gof_bytes =
        uint64_t(c_.header.config.gof_size) * c_.header.config.pitch() * 4 * 4;
    batch_ = int(std::clamp<uint64_t>((uint64_t(1) << 30) / std::max<uint64_t>(1, gof_bytes), 1,
                                      uint64_t(batch_)));
    arena_.initialize(threads_);
    arena_.execute([&] { topo_ = BuildTopology(c_.mesh); });
    ctx_ =
        std::make_unique<CodecContext>(CodecContext{c_.header.config, topo_, *kernels_, &buffers_});
    return Status::Ok();
  }

  const std::string& path() const override { return path_; }
  uint32_t vertex_count() const override { return c_.header.config.vertices; }
  uint32_t frame_count() const override { return c_.header.config.frames; }
  bool has_mesh() const override { return true; }
  const Mesh& mesh() const override { return c_.mesh; }
  const MeshAttributes& attributes() const override { return c_.attributes; }
  const SourceInfo& info() const override { return c_.header.source; }
  const std::vector<std::string>& warnings() const override { return warnings_; }
  // A whole batch of GOFs: decoded in parallel straight into the caller's
  // buffer (within the batch's memory bound, see Open).
  uint32_t preferred_frames_per_read() const override {
    return uint32_t(batch_) * c_.header.config.gof_size;
  }

  Status ReadFrames(uint32_t first, uint32_t count, float* out) override {
    const CodecConfig& cfg = c_.header.config;
    if (first > cfg.frames || count > cfg.frames - first) {
      return InvalidArgumentError(path_ + ": frames " + std::to_string(first) + ".." +
                                  std::to_string(uint64_t(first) + count) +
                                  " asked, the file has " + std::to_string(cfg.frames));
    }
    const size_t lanes = cfg.lanes();
    const uint32_t end = first + count, G = uint32_t(c_.index.size());
    for (uint32_t f = first; f < end;) {
      const uint32_t g = f / cfg.gof_size;
      // Whole GOFs from here on, not cached: decoded straight into `out` (no
      // cache, no copy), in parallel, when there are several of them, one
      // thread, or nothing after them to read ahead (a single GOF asked with
      // threads to spare goes through the cache, whose read-ahead keeps the
      // threads busy for a sequential reader).
      uint32_t h = g;
      while (f == cfg.gof_first(g) && h < G && cfg.gof_first(h) + cfg.gof_frames(h) <= end &&
             !Cached(h))
        ++h;
      if (h > g && (h - g >= 2 || batch_ == 1 || h == G)) {
        MCW_RETURN_IF_ERROR(DecodeInto(g, h, out + size_t(f - first) * lanes));
        f = cfg.gof_first(h - 1) + cfg.gof_frames(h - 1);
        continue;
      }
      const uint32_t stop = std::min(end, cfg.gof_first(g) + cfg.gof_frames(g));
      if (f == first && ReadsPartOfOneGof(g, f, stop, end)) {
        MCW_RETURN_IF_ERROR(DecodePart(g, f, stop, out + size_t(f - first) * lanes));
        f = stop;
        continue;
      }
      MCW_ASSIGN_OR_RETURN(const GofFrames* frames, Frames(g, (end - 1) / cfg.gof_size, f == 0));
      std::memcpy(out + size_t(f - first) * lanes,
                  frames->data() + size_t(f - cfg.gof_first(g)) * lanes,
                  size_t(stop - f) * lanes * sizeof(float));
      f = stop;
    }
    return Status::Ok();
  }

  // Decodes GOF g's chunk, given its decoded key frame, into *parsed (the
  // dequantized coefficients, not yet rebuilt into frames; with a part
  // [a, b) of its frames, only what those need: DecodeGof), without the
  // caches: safe to run for several GOFs at once.
  Status DecodeGofChunk(uint32_t g, const std::vector<int32_t>& key, ParsedGof* parsed,
                        uint32_t a = 0, uint32_t b = UINT32_MAX) const {
    const IndexEntry& e = c_.index[g];
    // Reused between GOFs, from a pool (see pool.h: thread_local buffers are
    // not safe under TBB's nested loops).
    std::vector<uint8_t> payload = payloads_.Get();
    Status s = ReadChunk(*src_, e.offset, kChunkGof, &payload);
    if (s.ok()) {
      s = DecodeGof(*ctx_, e.frames, g + 1 < c_.index.size(), payload.data(), payload.size(),
                    key.data(), parsed, a, b);
    }
    payloads_.Put(std::move(payload));
    return s.ok() ? s : GofError(g, s);
  }

  // Rebuilds GOF g, decoded into `parsed`, with the next GOF's key frame
  // (empty for the last GOF) into `frames` (its n x lanes floats; with a
  // part [a, b) of its frames, within what `parsed` rebuilds, those alone).
  Status RebuildGof(uint32_t g, const ParsedGof& parsed, const std::vector<int32_t>& next_key,
                    float* frames, uint32_t a = 0, uint32_t b = UINT32_MAX) const {
    Status s = Finish(parsed, next_key, a, std::min(b, parsed.data.n), frames);
    return s.ok() ? s : GofError(g, s);
  }

 private:
  // "FILE: GOF g (frames a..b, chunk at byte o): what went wrong", whatever the layer that found
  // it.
  Status GofError(uint32_t g, const Status& s) const {
    const IndexEntry& e = c_.index[g];
    std::string msg = s.message();
    if (msg.rfind(path_ + ": ", 0) == 0) msg = msg.substr(path_.size() + 2);
    return Status(s.code(), path_ + ": GOF " + std::to_string(g) + " (frames " +
                                std::to_string(e.first_frame) + ".." +
                                std::to_string(e.first_frame + e.frames - 1) + ", chunk at byte " +
                                std::to_string(e.offset) + "): " + msg);
  }

  // Key frame of GOF g, from its chunk's key-frame section alone.
  Status ReadKeyFrame(uint32_t g, std::vector<int32_t>* out) const {
    out->resize(c_.header.config.lanes());
    const IndexEntry& e = c_.index[g];
    std::vector<uint8_t> payload;
    Status s = ReadChunk(*src_, e.offset, kChunkGof, &payload);
    if (s.ok()) s = DecodeGofKeyFrame(*ctx_, payload.data(), payload.size(), out->data());
    return s.ok() ? s : GofError(g, s);
  }

  // Rebuilds frames [a, b) of a parsed GOF (within the range DecodeGof was given)
  // into `frames` ((b - a) x lanes floats): wavelet reconstruction, then the
  // correction layer (or the plain grid). Errors are the caller's to place
  // (GofError).
  Status Finish(const ParsedGof& cur, const std::vector<int32_t>& next_key, uint32_t a, uint32_t b,
                float* frames) const {
    const CodecConfig& cfg = c_.header.config;
    const size_t lanes = cfg.lanes(), pitch = cfg.pitch();
    const int32_t* next = next_key.empty() ? nullptr : next_key.data();
    if (cur.corrections.empty()) {
      return RebuildFloats(cur.data, next, a, b, frames);
    }
    // The correction layer is one stream over the GOF's whole packed frames of grid ints.
    const uint32_t n = cur.data.n;
    ScopedBuffer rec(&buffers_, size_t(n) * pitch);
    MCW_RETURN_IF_ERROR(ReconstructGof(*ctx_, cur.data, next, rec.data()));
    PackFrames(rec.data(), n, lanes, pitch);
    if (a == 0 && b == n) {
      return ApplyCorrections(topo_, cfg.grid, n, cur.corrections.data(), cur.corrections.size(),
                              rec.data(), frames);
    }
    std::vector<float> all(size_t(n) * lanes);
    MCW_RETURN_IF_ERROR(ApplyCorrections(topo_, cfg.grid, n, cur.corrections.data(),
                                         cur.corrections.size(), rec.data(), all.data()));
    std::memcpy(frames, all.data() + size_t(a) * lanes, size_t(b - a) * lanes * sizeof(float));
    return Status::Ok();
  }

  // The frames of a GOF without corrections, from its coefficients, as
  // ReconstructGof and GridToFloats give them, a lane range at a time (in
  // parallel): each range rebuilt into a buffer of its own size, which
  // stays in cache while it becomes floats. No GOF-sized buffer of grid
  // ints is written and read back (in a fresh process, one to fault in).
  // Frames [a, b) alone become floats (frames: b - a of them).
  Status RebuildFloats(const GofData& gof, const int32_t* next_key, uint32_t a, uint32_t b,
                       float* frames) const {
    const CodecConfig& cfg = c_.header.config;
    const size_t lanes = cfg.lanes();
    MCW_ASSIGN_OR_RETURN(const ReconstructionPlan plan, PlanReconstruction(*ctx_, gof, next_key));
    const std::vector<LaneRange> ranges = LaneRanges(cfg);
    FirstError error;
    tbb::parallel_for(size_t(0), ranges.size(), [&](size_t i) {
      if (error.failed()) return;
      const LaneRange r = ranges[i];
      const size_t rp = kernels::FramePitch(r.size());
      ScopedBuffer rec(&range_buffers_, size_t(gof.n) * rp);
      if (!error.Note(ReconstructLanes(*ctx_, gof, plan, r, rec.data(), rp))) return;
      // Ranges start on whole vertices: lane j of a range has axis j % 3.
      for (uint32_t t = a; t < b; ++t)
        GridToFloats(cfg.grid, &rec[size_t(t) * rp], frames + size_t(t - a) * lanes + r.begin,
                     r.size());
    });
    return error.status();
  }

  // GOFs [b, e) decoded in parallel, GOF x into dest(x) (room for its
  // frames). Their key frames [b, e + 1) are each decoded once (GOF x needs
  // its own and x + 1's): those kept from earlier calls are taken, and the
  // new ones are kept for later calls (see KeepKeys). With a part [a, z) of
  // the GOFs' frames, only those (see DecodeGofChunk, RebuildGof).
  //
  // One task per GOF decodes its key frame (when not kept), then its chunk;
  // one more decodes the key frame after the batch, if needed. A GOF is
  // rebuilt as soon as it has both its chunk and the next key frame, by the
  // task that supplied the last of them: no stage waits for all GOFs of
  // another, so the rebuilds' lane ranges and the subbands of the GOFs still
  // decoding share the threads (with 2 threads and 3 GOFs, a stage of key
  // frames alone left a thread idle for one key frame's decode).
  template <class Dest>
  Status DecodeBatch(uint32_t b, uint32_t e, Dest dest, uint32_t a = 0, uint32_t z = UINT32_MAX) {
    const uint32_t key_end = std::min<uint32_t>(e + 1, uint32_t(c_.index.size()));
    std::map<uint32_t, std::vector<int32_t>> keys;
    // Taken out of keys_ (not left there empty: an empty key frame reads
    // as "no next GOF"); KeepKeys puts back every one that is whole.
    for (auto it = keys_.lower_bound(b); it != keys_.end() && it->first < key_end;) {
      keys[it->first] = std::move(it->second);
      it = keys_.erase(it);
    }
    std::vector<uint8_t> missing(key_end - b, 0);  // key frame b + i is decoded here
    for (uint32_t k = b; k < key_end; ++k)
      if (!keys.count(k)) missing[k - b] = 1, keys[k];
    std::vector<Status> key_status(key_end - b), status(e - b);
    std::vector<ParsedGof> parsed(e - b);
    // Inputs GOF b + i's rebuild still waits for: its chunk, and the next
    // key frame unless it was kept.
    std::vector<std::atomic<int>> pending(e - b);
    for (uint32_t i = 0; i < e - b; ++i) pending[i] = 1 + (b + i + 1 < key_end && missing[i + 1]);
    static const std::vector<int32_t> kNone;
    // One input of GOF x's rebuild is there; the last one rebuilds it (the
    // acquire-release count makes the other input's writes visible), unless
    // an input failed (its status is reported instead).
    auto input_ready = [&](uint32_t x) {
      const uint32_t i = x - b;
      if (pending[i].fetch_sub(1, std::memory_order_acq_rel) != 1) return;
      const bool next = x + 1 < key_end;
      if (status[i].ok() && key_status[i].ok() && (!next || key_status[i + 1].ok()))
        status[i] = RebuildGof(x, parsed[i], next ? keys.at(x + 1) : kNone, dest(x), a, z);
      parsed_.Put(std::move(parsed[i]));
    };
    // In the arena even for one GOF: its subbands and lane ranges run in
    // parallel too, and --threads bounds them.
    arena_.execute([&] {
      tbb::parallel_for(uint32_t(0), key_end - b, [&](uint32_t i) {
        const uint32_t x = b + i;
        if (missing[i]) {
          key_status[i] = ReadKeyFrame(x, &keys.at(x));
          if (i > 0) input_ready(x - 1);
        }
        if (x >= e) return;  // the key frame after the batch, alone
        parsed[i] = parsed_.Get();
        if (key_status[i].ok()) status[i] = DecodeGofChunk(x, keys.at(x), &parsed[i], a, z);
        input_ready(x);
      });
    });
    // A key frame that failed is not kept (it may be half written); the
    // others are, whatever the GOFs' status.
    for (uint32_t i = 0; i < key_end - b; ++i)
      if (!key_status[i].ok()) keys.erase(b + i);
    KeepKeys(b, std::move(keys));
    for (const Status& s : key_status) MCW_RETURN_IF_ERROR(s);
    for (const Status& s : status) MCW_RETURN_IF_ERROR(s);
    return Status::Ok();
  }

  // Keeps decoded key frames for later reads (a seek to GOF g needs the key
  // frames of g and g + 1, each a decode of its own): every one decoded, up
  // to kKeyBytes of them; beyond that, those farthest from GOF `near` go.
  void KeepKeys(uint32_t near, std::map<uint32_t, std::vector<int32_t>> keys) {
    static constexpr uint64_t kKeyBytes = uint64_t(64) << 20;
    for (auto& [k, key] : keys)
      if (!key.empty()) keys_[k] = std::move(key);
    const uint64_t key_bytes = uint64_t(c_.header.config.lanes()) * sizeof(int32_t);
    while (keys_.size() > 1 && keys_.size() * key_bytes > kKeyBytes) {
      auto first = keys_.begin(), last = std::prev(keys_.end());
      const uint32_t below = near > first->first ? near - first->first : 0;
      const uint32_t above = last->first > near ? last->first - near : 0;
      keys_.erase(below >= above ? first : last);
    }
  }

  // A read of part of GOF g alone (frames [f, stop), the whole read), not
  // cached, by a reader opened with DecodeOptions::partial_reads: decodes
  // only what those frames need (DecodePart) and caches nothing.
  bool ReadsPartOfOneGof(uint32_t g, uint32_t f, uint32_t stop, uint32_t end) const {
    const CodecConfig& cfg = c_.header.config;
    return partial_reads_ && stop == end && stop - f < cfg.gof_frames(g) && !Cached(g);
  }

  // Frames [f, stop) of GOF g into dst, from the coefficients they need.
  Status DecodePart(uint32_t g, uint32_t f, uint32_t stop, float* dst) {
    const uint32_t g0 = c_.header.config.gof_first(g);
    return DecodeBatch(
        g, g + 1, [&](uint32_t) { return dst; }, f - g0, stop - g0);
  }

  // GOFs [g, h) decoded into dst (their frames back to back), batch_ GOFs
  // at a time so that the key frames held stay bounded.
  Status DecodeInto(uint32_t g, uint32_t h, float* dst) {
    const CodecConfig& cfg = c_.header.config;
    for (uint32_t b = g; b < h; b += uint32_t(batch_)) {
      MCW_RETURN_IF_ERROR(
          DecodeBatch(b, std::min<uint32_t>(h, b + uint32_t(batch_)), [&](uint32_t x) {
            return dst + size_t(cfg.gof_first(x) - cfg.gof_first(g)) * cfg.lanes();
          }));
    }
    return Status::Ok();
  }

  // Decoded frames of GOF g. A GOF not yet decoded is decoded together with
  // the next ones the caller will want (up to `last`, or a whole batch when
  // the reads go front to back or start at frame 0, `from_start`: a read
  // elsewhere, as a one-frame `mcw decode --frames 5:6`, decodes only the
  // GOFs it asks for; at most batch_ = 2 x threads GOFs, so that
  // GOFs of unequal cost still fill the threads) in parallel, and kept
  // until the next batch: sequential readers get parallel decoding, and
  // memory stays at batch_ GOFs.
  bool Cached(uint32_t g) const {
    for (const auto& [cached, frames] : decoded_)
      if (cached == g) return true;
    return false;
  }

  StatusOr<const GofFrames*> Frames(uint32_t g, uint32_t last, bool from_start) {
    for (auto& [cached, frames] : decoded_)
      if (cached == g) return &frames;
    const uint32_t G = uint32_t(c_.index.size());
    // What the caller asked for, then what is read ahead on top of it.
    const uint32_t asked_end = std::min<uint32_t>({last + 1, g + uint32_t(batch_), G});
    // Reading on from the last batch: read ahead a whole batch.
    const bool sequential = !decoded_.empty() && decoded_.back().first + 1 == g;
    if (sequential || from_start) last = std::max<uint32_t>(last, g + uint32_t(batch_) - 1);
    const uint32_t end = std::min<uint32_t>({last + 1, g + uint32_t(batch_), G});
    const CodecConfig& cfg = c_.header.config;
    // Reuse the previous batch's buffers (no new allocation per GOF).
    std::vector<std::pair<uint32_t, GofFrames>> batch = std::move(decoded_);
    auto decode = [&](uint32_t e) {
      batch.resize(e - g);
      return DecodeBatch(g, e, [&](uint32_t x) {
        auto& [index, frames] = batch[x - g];
        index = x;
        frames.resize(size_t(cfg.gof_frames(x)) * cfg.lanes());
        return frames.data();
      });
    };
    Status s = decode(end);
    // Damage in a GOF read ahead is not the caller's: the GOFs asked for are
    // decoded alone, and the damage is reported only if a read reaches it.
    if (!s.ok() && end > asked_end) s = decode(asked_end);
    MCW_RETURN_IF_ERROR(s);
    decoded_ = std::move(batch);
    return &decoded_.front().second;
  }

  std::unique_ptr<ByteSource> src_;
  std::string path_;
  Container c_;
  const kernels::Kernels* kernels_ = nullptr;
  Topology topo_;
  // Reused between GOFs (and safe for GOFs decoded at once): GOF buffers,
  // chunk payloads, parsed GOFs.
  mutable BufferPool buffers_;
  mutable BufferPool range_buffers_;  // lane-range buffers of RebuildFloats (kept apart: smaller)
  mutable Pool<std::vector<uint8_t>> payloads_;
  mutable Pool<ParsedGof> parsed_;
  std::unique_ptr<CodecContext> ctx_;
  std::vector<std::string> warnings_;
  std::vector<std::pair<uint32_t, GofFrames>> decoded_;
  std::map<uint32_t, std::vector<int32_t>> keys_;  // decoded key frames kept (KeepKeys)
  int threads_ = 1, batch_ = 1;
  bool partial_reads_ = false;  // DecodeOptions::partial_reads (ReadsPartOfOneGof)
  tbb::task_arena
      arena_;  // initialized in Open to threads_: every parallel part of decoding runs in it
};

}  // namespace

bool LooksLikeMcw(const std::string& path) {
  auto f = InputFile::Open(path);
  if (!f.ok() || f->size() < 8) return false;
  uint8_t sig[8];
  if (!f->ReadAt(0, sig, 8).ok()) return false;
  return std::memcmp(sig, kMcwSignature, 8) == 0;
}

StatusOr<std::unique_ptr<FrameReader>> OpenMcw(const std::string& path,
                                               const DecodeOptions& options) {
  MCW_ASSIGN_OR_RETURN(std::unique_ptr<ByteSource> src, OpenFileSource(path));
  auto r = std::make_unique<McwReader>();
  MCW_RETURN_IF_ERROR(r->Open(std::move(src), options));
  return std::unique_ptr<FrameReader>(std::move(r));
}

StatusOr<std::unique_ptr<FrameReader>> OpenMcwBytes(std::vector<uint8_t> bytes,
                                                    const DecodeOptions& options,
                                                    std::string name) {
  auto r = std::make_unique<McwReader>();
  MCW_RETURN_IF_ERROR(r->Open(MakeMemorySource(std::move(bytes), std::move(name)), options));
  return std::unique_ptr<FrameReader>(std::move(r));
}

namespace {

// What a file's container says of it: its header's settings, its metadata
// and the sizes of the parts before and after its GOFs.
FileInfo InfoOfContainer(const Container& c, uint64_t file_size) {
  const CodecConfig& cfg = c.header.config;
  FileInfo info;
  info.format_version = c.header.version;
  info.vertices = cfg.vertices;
  info.frames = cfg.frames;
  info.faces = static_cast<uint32_t>(c.mesh.face_count());
  info.gof_size = cfg.gof_size;
  info.levels = cfg.levels;
  info.scheme = FromKernels(cfg.scheme);
  info.compensation = cfg.compensation;
  info.predictor = cfg.predictor;
  info.target = cfg.target;
  info.target_value = cfg.target_value;
  info.grid_step = cfg.grid.step;
  info.source = c.header.source;
  info.metadata = c.metadata;
  for (const auto& [key, value] : c.metadata) {
    if (key == "encoder") info.encoder = value;
    if (key == "format.minor")
      info.format_minor = uint32_t(std::strtoul(value.c_str(), nullptr, 10));
  }
  info.sizes.header = c.header_bytes;
  info.sizes.connectivity = c.connectivity_bytes;
  info.sizes.index = c.index_bytes;
  info.sizes.attributes = c.attributes_bytes;
  info.sizes.total = file_size;
  return info;
}

// The static attributes' tables and statements (FileInfo::uvs, normals,
// statements, statement_counts).
void AddAttributesInfo(const Container& c, FileInfo* info) {
  info->has_attributes = c.has_attributes;
  auto table = [](const AttributeTableInfo& t) {
    FileInfo::AttributeTable out;
    out.values = t.values;
    out.corners = t.corners;
    out.bits = t.bits;
    std::copy(t.step, t.step + 3, out.step);
    return out;
  };
  info->uvs = table(c.attributes_layout.uvs);
  info->normals = table(c.attributes_layout.normals);
  info->statements = c.attributes_layout.statements;
  for (const MeshAttributes::Statement& st : c.attributes.statements)
    ++info->statement_counts[size_t(st.kind)];
}

// GOF g of the index, its parts read from its chunk (not decoded).
StatusOr<GofInfo> ReadGofInfo(const ByteSource& src, const Container& c, size_t g) {
  std::vector<uint8_t> payload;
  uint64_t next = 0;
  MCW_RETURN_IF_ERROR(ReadChunk(src, c.index[g].offset, kChunkGof, &payload, &next));
  ParsedGof p;
  GofInfo gi;
  Status s = ParseGofSizes(payload.data(), payload.size(), &p, &gi.clusters, &gi.levels);
  if (!s.ok()) return s.WithContext(src.name() + ": GOF " + std::to_string(g));
  gi.first_frame = c.index[g].first_frame;
  gi.frames = c.index[g].frames;
  gi.offset = c.index[g].offset;
  gi.bytes = next - c.index[g].offset;
  gi.key = p.key_bytes;
  gi.labels = p.label_bytes;
  gi.displacements = p.disp_bytes;
  gi.coefficients = p.coef_bytes;
  gi.corrections = p.corrections_size;
  return gi;
}

}  // namespace

StatusOr<FileInfo> ReadInfoFrom(const ByteSource& src) {
  Container c;
  MCW_RETURN_IF_ERROR(OpenContainer(src, &c));
  FileInfo info = InfoOfContainer(c, src.size());
  AddAttributesInfo(c, &info);
  for (size_t g = 0; g < c.index.size(); ++g) {
    MCW_ASSIGN_OR_RETURN(GofInfo gi, ReadGofInfo(src, c, g));
    info.sizes.AddGof(gi);
    info.gofs.push_back(gi);
  }
  const double vf = double(info.vertices) * info.frames;
  info.bpvf_total = 8.0 * info.sizes.total / vf;
  info.bpvf_geometry = 8.0 * info.sizes.geometry() / vf;
  return info;
}

StatusOr<FileInfo> ReadInfo(const std::string& path) {
  MCW_ASSIGN_OR_RETURN(std::unique_ptr<ByteSource> src, OpenFileSource(path));
  return ReadInfoFrom(*src);
}

StatusOr<FileInfo> ReadInfoBytes(const std::vector<uint8_t>& bytes, const std::string& name) {
  auto src = MakeMemorySource(bytes, name);
  return ReadInfoFrom(*src);
}

}  // namespace mcw
