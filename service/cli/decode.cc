// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// mcw decode IN.mcw -o OUT.pc2|OUT.mdd|OUTDIR/ [--frames A:B]
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <new>
#include <stdexcept>

#include "io/endian.h"
#include "io/file.h"
#include "pipeline/mcw.h"
#include "service/cli/commands.h"
#include "service/cli/json.h"
#include "service/cli/progress.h"

namespace mcw::cli {
namespace {

struct DecodeArgs {
  std::string input, output, frames, format, backend = "highway";
  int threads = 0;
  int device = -1;  // --device N (OpenCL), -1: not given
  bool json = false, force = false, quiet = false;
  bool meshopt = false;
};

// Frames [first, first + count) of another reader, with the source metadata
// cut to match (PC2 start frame, MDD and Alembic times, OBJ names). Every read moves the
// progress line (frames read of the range), whichever writer asks.
class RangeReader final : public FrameReader {
 public:
  RangeReader(FrameReader& in, uint32_t first, uint32_t count, ProgressLine* progress)
      : in_(in), first_(first), count_(count), progress_(progress) {
    info_ = in.info();
    info_.pc2_start_frame = in.info().pc2_start_frame + float(first) * in.info().pc2_sample_rate;
    if (info_.mdd_times.size() == in.frame_count())
      info_.mdd_times.assign(in.info().mdd_times.begin() + first,
                             in.info().mdd_times.begin() + first + count);
    if (info_.frame_times.size() == in.frame_count())
      info_.frame_times.assign(in.info().frame_times.begin() + first,
                               in.info().frame_times.begin() + first + count);
    if (info_.time_step > 0)
      info_.time_start = in.info().time_start + double(first) * in.info().time_step;
    if (info_.frame_names.size() == in.frame_count())
      info_.frame_names.assign(in.info().frame_names.begin() + first,
                               in.info().frame_names.begin() + first + count);
  }
  const std::string& path() const override { return in_.path(); }
  uint32_t vertex_count() const override { return in_.vertex_count(); }
  uint32_t frame_count() const override { return count_; }
  bool has_mesh() const override { return in_.has_mesh(); }
  const Mesh& mesh() const override { return in_.mesh(); }
  const MeshAttributes& attributes() const override { return in_.attributes(); }
  const SourceInfo& info() const override { return info_; }
  const std::vector<std::string>& warnings() const override { return in_.warnings(); }
  uint32_t preferred_frames_per_read() const override { return in_.preferred_frames_per_read(); }
  Status ReadFrames(uint32_t first, uint32_t count, float* out) override {
    if (first > count_ || count > count_ - first)
      return InvalidArgumentError("frame range out of bounds");
    MCW_RETURN_IF_ERROR(in_.ReadFrames(first_ + first, count, out));
    frames_read_ += count;
    if (progress_) {
      progress_->Show("frame", std::min<uint64_t>(frames_read_, count_), count_,
                      double(frames_read_) * in_.vertex_count(), "M vertex-frames/s", 1e6);
    }
    return Status::Ok();
  }

 private:
  FrameReader& in_;
  uint32_t first_, count_;
  ProgressLine* progress_;
  uint64_t frames_read_ = 0;
  SourceInfo info_;
};

// "A:B" (half-open, either side may be omitted) or "A" (one frame).
Status ParseRange(const std::string& s, uint32_t frames, uint32_t* first, uint32_t* end) {
  *first = 0;
  *end = frames;
  if (s.empty()) return Status::Ok();
  auto num = [](const std::string& t, uint32_t* v) {
    if (t.empty() || t.size() > 10 || t.find_first_not_of("0123456789") != std::string::npos)
      return false;
    const unsigned long long x = std::stoull(t);
    if (x > 0xffffffffull) return false;
    *v = static_cast<uint32_t>(x);
    return true;
  };
  const size_t colon = s.find(':');
  if (colon == std::string::npos) {
    if (!num(s, first)) return InvalidArgumentError("--frames: expected A:B, got '" + s + "'");
    *end = *first + 1;
  } else {
    const std::string a = s.substr(0, colon), b = s.substr(colon + 1);
    if (!a.empty() && !num(a, first))
      return InvalidArgumentError("--frames: bad start '" + a + "'");
    if (!b.empty() && !num(b, end)) return InvalidArgumentError("--frames: bad end '" + b + "'");
  }
  if (*first >= *end) {
    return InvalidArgumentError("--frames " + s +
                                ": the range is empty or reversed (A:B is frames A to B-1)");
  }
  if (*end > frames) {
    return InvalidArgumentError("--frames " + s +
                                ": the file has frames 0:" + std::to_string(frames));
  }
  return Status::Ok();
}

// OBJ frames into a folder that exists, with --force: only the files this
// decode writes are replaced, whatever else the folder holds stays. The
// frames are written whole into a hidden temporary folder beside it (as any
// output), then moved in one by one (each rename replaces one file
// atomically), and the temporary folder goes.
Status WriteFramesIntoFolder(FrameReader& reader, const std::string& dir_in) {
  namespace fs = std::filesystem;
  std::string dir = dir_in;
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  const std::string staging = TemporaryPathFor(dir);
  MCW_RETURN_IF_ERROR(WriteSequence(reader, staging + "/", WriteOptions{}));
  std::error_code ec;
  std::vector<std::string> names;
  for (fs::directory_iterator it(staging, ec), end; !ec && it != end; it.increment(ec)) {
    names.push_back(it->path().filename().string());
  }
  Status s = ec ? IoError(staging + ": cannot list: " + ec.message()) : Status::Ok();
  for (const std::string& name : names) {
    if (!s.ok()) break;
    const std::string to = JoinPath(dir, name);
    if (IsDirectory(to)) {
      s = InvalidArgumentError(to + ": is a folder, not replaced by a frame file");
    } else if (::rename(JoinPath(staging, name).c_str(), to.c_str()) != 0) {
      s = IoError(to + ": rename failed: " + ErrnoMessage(errno));
    }
  }
  if (s.ok()) {
    const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0 || (::fsync(fd) != 0 && errno != EINVAL))
      s = IoError(dir + ": fsync failed: " + ErrnoMessage(errno));
    if (fd >= 0) ::close(fd);
  }
  fs::remove_all(staging, ec);  // empty when all went well
  return s;
}

// Writes all of n bytes to fd (a pipe takes them in pieces).
Status WriteAll(int fd, const void* data, size_t n) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t r = ::write(fd, p, n);
    if (r < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      return (err == ENOSPC || err == EDQUOT || err == EFBIG)
                 ? UnavailableError("stdout: write failed: " + ErrnoMessage(err))
                 : IoError("stdout: write failed: " + ErrnoMessage(err));
    }
    p += r;
    n -= size_t(r);
  }
  return Status::Ok();
}

// A PC2 or MDD cache streamed to fd front to back (no seek: a pipe works),
// byte for byte what WriteSequence writes to OUT.pc2 / OUT.mdd; the mesh is
// not written (stdout holds one stream).
Status StreamCache(FrameReader& reader, OutputKind kind, int fd) {
  const uint32_t V = reader.vertex_count(), F = reader.frame_count();
  const SourceInfo& info = reader.info();
  std::vector<unsigned char> head;
  if (kind == OutputKind::kPc2) {
    head.resize(32);
    std::memcpy(head.data(), "POINTCACHE2\0", 12);
    StoreLE32(&head[12], 1);
    StoreLE32(&head[16], V);
    StoreLEFloat(&head[20], info.format == SourceFormat::kPc2 ? info.pc2_start_frame : 0.f);
    StoreLEFloat(&head[24], info.format == SourceFormat::kPc2 ? info.pc2_sample_rate : 1.f);
    StoreLE32(&head[28], F);
  } else {
    head.resize(8 + size_t(F) * 4);
    StoreBE32(&head[0], F);
    StoreBE32(&head[4], V);
    const double fps = info.frame_rate > 0 ? info.frame_rate : 30.0;
    for (uint32_t f = 0; f < F; ++f) {
      StoreBEFloat(&head[8 + size_t(f) * 4],
                   info.mdd_times.size() == F ? info.mdd_times[f] : float(f / fps));
    }
  }
  MCW_RETURN_IF_ERROR(WriteAll(fd, head.data(), head.size()));
  // The reader's preferred read (a batch of whole GOFs, decoded straight
  // into the buffer) within 256 MiB, else 64 frames within 16 MiB.
  const uint64_t frame_bytes = uint64_t(V) * 12 + 1;
  const uint32_t preferred = reader.preferred_frames_per_read();
  const uint32_t chunk = uint32_t(std::min<uint64_t>(
      F, preferred > 0 ? std::clamp<uint64_t>((uint64_t(256) << 20) / frame_bytes, 1, preferred)
                       : std::clamp<uint64_t>((uint64_t(16) << 20) / frame_bytes, 1, 64)));
  auto page = PageBuffer::Allocate(size_t(chunk) * V * 3 * sizeof(float));
  if (!page.ok())
    return Status(page.status().code(), reader.path() + ": " + page.status().message());
  float* buf = static_cast<float*>(page->data());
  for (uint32_t f = 0; f < F; f += chunk) {
    const uint32_t n = std::min(chunk, F - f);
    MCW_RETURN_IF_ERROR(reader.ReadFrames(f, n, buf));
    const size_t count = size_t(n) * V * 3;
    for (size_t i = 0; i < count; ++i) {
      if (kind == OutputKind::kPc2)
        StoreLEFloat(&buf[i], buf[i]);
      else
        StoreBEFloat(&buf[i], buf[i]);
    }
    MCW_RETURN_IF_ERROR(WriteAll(fd, buf, count * 4));
  }
  return Status::Ok();
}

int RunDecodeOrThrow(const DecodeArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  DecodeOptions o;
  Status bs = ParseBackend(a.backend, &o.backend);
  if (!bs.ok()) return Fail(bs);
  o.threads = a.threads;
  if (a.device >= 0 && o.backend != Backend::kOpenCL)
    return Fail(
        InvalidArgumentError("--device picks an OpenCL device: give it with --backend opencl"));
  o.device = a.device;
  // --frames reads its range once: a range within one GOF decodes only what
  // it needs.
  o.partial_reads = !a.frames.empty();
  // "-o -": a PC2 (or, with --format mdd, an MDD) cache on stdout.
  const bool to_stdout = a.output == "-";
  OutputKind stream_kind = OutputKind::kPc2;
  if (!a.format.empty()) {
    if (a.format == "mdd")
      stream_kind = OutputKind::kMdd;
    else if (a.format != "pc2")
      return Fail(InvalidArgumentError("--format must be pc2 or mdd, got '" + a.format + "'"));
    if (!to_stdout) {
      auto k = OutputKindForPath(a.output);
      if (!k.ok()) return Fail(k.status());
      if (*k != stream_kind) {
        return Fail(InvalidArgumentError(
            "--format " + a.format + " with -o " + a.output +
            ": the output's name gives another format (--format is for -o -)"));
      }
    }
  }
  if (to_stdout && ::isatty(1) == 1) {
    return Fail(InvalidArgumentError(
        "-o -: standard output is a terminal, not writing a binary cache there"));
  }
  auto reader = OpenMcw(a.input, o);
  if (!reader.ok()) return Fail(reader.status());
  uint32_t first = 0, end = 0;
  Status rs = ParseRange(a.frames, (*reader)->frame_count(), &first, &end);
  if (!rs.ok()) return Fail(rs);
  ProgressLine progress(!a.quiet && !a.json && StderrIsTerminal());
  RangeReader range(**reader, first, end - first, &progress);
  WriteOptions w;
  w.overwrite = a.force;
  w.meshopt = a.meshopt;
  if (a.meshopt && (to_stdout || (Extension(a.output) != ".glb" && Extension(a.output) != ".gltf")))
    return Fail(InvalidArgumentError("--meshopt is for a .glb/.gltf output"));
  Status s;
  if (to_stdout) {
    s = StreamCache(range, stream_kind, 1);
  } else if (Extension(a.output) == ".abc") {
    s = WriteSequence(range, a.output, w);  // an Alembic file (WriteAlembic)
  } else {
    auto kind = OutputKindForPath(a.output);
    if (!kind.ok()) return Fail(kind.status());
    s = *kind == OutputKind::kObjFrames && a.force && IsDirectory(a.output)
            ? WriteFramesIntoFolder(range, a.output)
            : WriteSequence(range, a.output, w);
  }
  progress.Clear();
  if (!s.ok()) return Fail(s);
  // With the cache on stdout, the summary goes to stderr.
  FILE* report = to_stdout ? stderr : stdout;
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double vf = double(range.vertex_count()) * range.frame_count();
  if (a.json) {
    JsonObject j;
    j.Str("schema", "mcw.decode/1")
        .Str("input", a.input)
        .Str("output", a.output)
        .Int("first_frame", first);
    j.Int("frames", end - first).Int("vertices", range.vertex_count()).Num("decode_seconds", secs);
    j.Num("vertex_frames_per_second", vf / secs);
    std::fprintf(report, "%s\n", j.str().c_str());
  } else if (!a.quiet) {
    std::fprintf(
        report,
        "decoded %s -> %s: frames %u:%u of %u x %u vertices in %.3f s (%.2f M vertex-frames/s)\n",
        a.input.c_str(), a.output.c_str(), first, end, (*reader)->frame_count(),
        range.vertex_count(), secs, vf / secs / 1e6);
  }
  return 0;
}

// Out of memory is an error like any other: one line, and the stack unwound
// so that no temporary output is left behind.
int RunDecode(const DecodeArgs& a) {
  try {
    return RunDecodeOrThrow(a);
  } catch (const std::bad_alloc&) {
    return Fail(IoError(a.input + ": out of memory while decoding"));
  } catch (const std::length_error&) {
    return Fail(IoError(a.input + ": out of memory while decoding (a buffer too large)"));
  }
}

}  // namespace

Runner AddDecodeCommand(CLI::App& app) {
  auto a = std::make_shared<DecodeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "decode", "Decode an .mcw file to .pc2, .mdd, .abc, OBJ frames or glTF (.glb/.gltf)");
  cmd->add_option("INPUT", a->input, "The .mcw file")->required();
  cmd->add_option("-o,--output", a->output,
                  "OUT.pc2, OUT.mdd (both also write OUT.obj), OUT.abc, OUT.glb, OUT.gltf (+ "
                  "OUT.bin), OUTDIR/, or - "
                  "for a PC2 on stdout")
      ->required();
  cmd->add_option("--format", a->format, "With -o -: pc2 (default) or mdd");
  cmd->add_option("--frames", a->frames,
                  "Only frames A:B (0-based, B excluded; decodes only the GOFs needed)");
  cmd->add_option("--backend", a->backend, "Kernel backend: highway (default) | scalar | opencl");
  cmd->add_option("--device", a->device,
                  "OpenCL device index, as mcw info --backends lists them (default 0)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--threads", a->threads, "Worker threads (default: all cores)");
  cmd->add_flag("--meshopt", a->meshopt,
                "glTF output: compress the geometry with EXT_meshopt_compression");
  cmd->add_flag("--json", a->json, "Print the result as one JSON object");
  cmd->add_flag(
      "-f,--force", a->force,
      "Overwrite existing outputs (into an existing OUTDIR/: only the frame files written)");
  cmd->add_flag("-q,--quiet", a->quiet, "Print nothing but errors");
  return [a] { return RunDecode(*a); };
}

}  // namespace mcw::cli
