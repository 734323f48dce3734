// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// mcw_bench: codec-level measurements for bench/README.md.
//
//   mcw_bench speed SEQ.pc2 [--threads 1,2] [--repeats 5] [--kg 0.5] [--backend highway]
//       encode and decode throughput (vertex-frames/s, median of the
//       repeats), from and to memory so that disks do not count, and the
//       peak RSS of the process during each (the input sequence and the
//       output buffer in memory included)
//   mcw_bench memory SEQ.pc2 [--lengths 1,4,8]
//       peak RSS of an encode of the sequence played forward and back to
//       k times its length (each in a fresh child process)
//       and the peak RSS of `mcw decode` of that archive to a .pc2 (a fresh
//       process; --mcw build/mcw, --dir /dev/shm)
//   mcw_bench decode SEQ.pc2 [--threads 1,2] [--repeats 5] [--kg 0.5] [--backend highway,opencl]
//       decode throughput alone: one encode (highway), then per thread
//       count the in-memory decode of its bytes by each backend, the
//       backends alternating within each repeat (their ratio then comes
//       from one stretch of a noisy machine); medians, and each backend's
//       decode time over the first's
//   mcw_bench files SEQ.pc2 [--threads 2] [--repeats 5] [--kg 0.5] [--mcw build/mcw] [--dir
//   /dev/shm]
//       file to file through the CLI: `mcw encode SEQ -o DIR/x.mcw` and
//       `mcw decode DIR/x.mcw -o DIR/x.pc2` timed as child processes (the
//       input read once before, so it is in the page cache), beside the
//       in-memory encode and decode of the same run, interleaved; medians
//       of wall and of CPU (user + system) seconds, and their ratios
//   mcw_bench seek SEQ.pc2 [--threads 1] [--repeats 100] [--kg 0.5] [--gof T] [--mcw build/mcw]
//   [--dir /dev/shm]
//       random access through an open reader (OpenMcw): single frames from
//       a GOF not in the reader's cache (cold), from the GOF just decoded
//       (warm), on a reader opened with partial_reads (partial), every
//       frame played in order one at a time (sequential),
//       against the whole-file decode; and the one-shot CLI
//       `mcw decode --frames A:A+1` as a child process; medians
//   mcw_bench attributes ASSET [--repeats 5]
//       the static attributes (UVs, normals, corner indices) of ASSET (a
//       glTF, OBJ, ...: its first clip) coded into an attributes chunk's
//       payload and parsed back in memory, per coding (0: ATTR, 1: ATR2):
//       payload bytes, medians of the encode and decode CPU milliseconds
//       (the thread's CPU time: on a shared machine its wall time is mostly
//       waiting)
//   mcw_bench subdivide SEQ.pc2 OUT.pc2
//       a denser sequence made of a real one: every triangle split in four
//       at its edge midpoints (other polygons fanned into triangles first),
//       each midpoint moving as the mean of its edge's two ends; writes
//       OUT.pc2 and OUT.obj
// Output: CSV on stdout, one header line then one line per measurement.
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <map>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "bench/peak_rss.h"
#include "io/io.h"
#include "pipeline/entropy/attributes.h"
#include "pipeline/heap.h"
#include "pipeline/mcw.h"

extern char** environ;

namespace {

using namespace mcw;

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::vector<int> ParseList(const std::string& s) {
  std::vector<int> out;
  size_t a = 0;
  while (a < s.size()) {
    size_t b = s.find(',', a);
    if (b == std::string::npos) b = s.size();
    out.push_back(std::atoi(s.substr(a, b - a).c_str()));
    a = b + 1;
  }
  return out;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty()
             ? 0
             : (v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]));
}

// The sequence played forward, then backward, ... to `times` its length.
class PingPongReader final : public FrameReader {
 public:
  PingPongReader(FrameReader& in, uint32_t times) : in_(in), times_(times) {}
  const std::string& path() const override { return in_.path(); }
  uint32_t vertex_count() const override { return in_.vertex_count(); }
  uint32_t frame_count() const override { return in_.frame_count() * times_; }
  bool has_mesh() const override { return in_.has_mesh(); }
  const Mesh& mesh() const override { return in_.mesh(); }
  const MeshAttributes& attributes() const override { return in_.attributes(); }
  const SourceInfo& info() const override { return info_; }
  const std::vector<std::string>& warnings() const override { return in_.warnings(); }
  Status ReadFrames(uint32_t first, uint32_t count, float* out) override {
    const uint32_t F = in_.frame_count();
    const size_t lanes = size_t(in_.vertex_count()) * 3;
    for (uint32_t i = 0; i < count; ++i) {
      const uint32_t f = first + i, lap = f / F, k = f % F;
      MCW_RETURN_IF_ERROR(in_.ReadFrames(lap % 2 ? F - 1 - k : k, 1, out + size_t(i) * lanes));
    }
    return Status::Ok();
  }

 private:
  FrameReader& in_;
  uint32_t times_;
  SourceInfo info_;
};

struct Loaded {
  Sequence seq;
  std::unique_ptr<FrameReader> mem;
};

// The whole sequence in memory (which also leaves its file in the page cache).
bool Load(const std::string& path, Loaded* out) {
  auto in = OpenSequence(path);
  if (!in.ok()) {
    std::fprintf(stderr, "%s\n", in.status().ToString().c_str());
    return false;
  }
  auto seq = ReadAll(**in);
  if (!seq.ok()) {
    std::fprintf(stderr, "%s\n", seq.status().ToString().c_str());
    return false;
  }
  out->seq = std::move(*seq);
  out->mem = MakeMemoryReader(out->seq, path);
  return true;
}

double SelfCpuSeconds();

// Wall-clock rates, and the CPU seconds (user + system, every thread of the
// process, OpenCL runtime threads included) of each encode and decode: the
// steadier figure on a shared machine.
int Speed(const std::string& path, const std::vector<int>& threads, int repeats, double kg,
          Backend backend) {
  Loaded loaded;
  if (!Load(path, &loaded)) return 65;
  const Sequence* seq = &loaded.seq;
  std::unique_ptr<FrameReader>& mem = loaded.mem;
  const double vf = double(seq->vertex_count) * seq->frame_count;
  std::printf(
      "sequence,backend,threads,encode_mvfps,decode_mvfps,encode_mbps,decode_mbps,encode_s,decode_"
      "s,bytes,bpvf,kg,"
      "encode_peak_rss_mib,decode_peak_rss_mib,encode_cpu_s,decode_cpu_s\n");
  for (int t : threads) {
    std::vector<double> enc_s, dec_s, enc_cpu, dec_cpu;
    double enc_rss = 0, dec_rss = 0;
    std::vector<uint8_t> bytes;
    EncodeStats st;
    for (int r = 0; r < repeats; ++r) {
      EncodeOptions o;
      o.target_value = kg;
      o.threads = t;
      o.backend = backend;
      bytes.clear();
      bytes.shrink_to_fit();
      bench::ResetPeakRss();
      const double t0 = Now(), c0 = SelfCpuSeconds();
      auto b = EncodeToMemory(*mem, o, &st);
      enc_s.push_back(Now() - t0);
      enc_cpu.push_back(SelfCpuSeconds() - c0);
      enc_rss = std::max(enc_rss, bench::PeakRssMiB());
      if (!b.ok()) {
        std::fprintf(stderr, "%s\n", b.status().ToString().c_str());
        return 70;
      }
      bytes = std::move(*b);
      DecodeOptions d;
      d.threads = t;
      d.backend = backend;
      bench::ResetPeakRss();
      std::vector<float> out(size_t(seq->vertex_count) * 3 * seq->frame_count);
      const double t1 = Now(), c1 = SelfCpuSeconds();
      {
        auto dec = OpenMcwBytes(bytes, d);
        if (!dec.ok() || !(*dec)->ReadFrames(0, seq->frame_count, out.data()).ok()) return 70;
        dec_s.push_back(Now() - t1);
        dec_cpu.push_back(SelfCpuSeconds() - c1);
      }
      dec_rss = std::max(dec_rss, bench::PeakRssMiB());
    }
    const double e = Median(enc_s), d = Median(dec_s);
    // MB/s of raw float32 frames.
    const double mb = vf * 12 / 1e6;
    std::printf("%s,%s,%d,%.3f,%.3f,%.2f,%.2f,%.4f,%.4f,%zu,%.4f,%.4f,%.1f,%.1f,%.4f,%.4f\n",
                path.c_str(), BackendName(backend), t, vf / e / 1e6, vf / d / 1e6, mb / e, mb / d,
                e, d, bytes.size(), st.bpvf_total, st.kg_percent, enc_rss, dec_rss, Median(enc_cpu),
                Median(dec_cpu));
    std::fflush(stdout);
  }
  return 0;
}

Backend ParseBackend(const std::string& v) {
  if (v == "scalar") return Backend::kScalar;
  if (v == "opencl") return Backend::kOpenCL;
  return Backend::kHighway;
}

int DecodeOnly(const std::string& path, const std::vector<int>& threads, int repeats, double kg,
               const std::vector<Backend>& backends) {
  Loaded loaded;
  if (!Load(path, &loaded)) return 65;
  const Sequence* seq = &loaded.seq;
  std::unique_ptr<FrameReader>& mem = loaded.mem;
  const double vf = double(seq->vertex_count) * seq->frame_count;
  EncodeOptions o;
  o.target_value = kg;
  auto bytes = EncodeToMemory(*mem, o, nullptr);
  if (!bytes.ok()) {
    std::fprintf(stderr, "%s\n", bytes.status().ToString().c_str());
    return 70;
  }
  std::printf("sequence,backend,threads,decode_mvfps,decode_s,vs_first\n");
  std::vector<float> out(size_t(seq->vertex_count) * 3 * seq->frame_count);
  for (int t : threads) {
    std::vector<std::vector<double>> dec_s(backends.size());
    for (int r = 0; r < repeats; ++r) {
      for (size_t b = 0; b < backends.size(); ++b) {
        DecodeOptions d;
        d.threads = t;
        d.backend = backends[b];
        const double t0 = Now();
        auto dec = OpenMcwBytes(*bytes, d);
        if (!dec.ok() || !(*dec)->ReadFrames(0, seq->frame_count, out.data()).ok()) return 70;
        dec_s[b].push_back(Now() - t0);
      }
    }
    const double first = Median(dec_s[0]);
    for (size_t b = 0; b < backends.size(); ++b) {
      const double d = Median(dec_s[b]);
      std::printf("%s,%s,%d,%.3f,%.4f,%.3f\n", path.c_str(), BackendName(backends[b]), t,
                  vf / d / 1e6, d, d / first);
    }
    std::fflush(stdout);
  }
  return 0;
}

double CpuSeconds(const struct rusage& ru) {
  return double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         1e-6 * double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

// User + system seconds of this process so far (all its threads).
double SelfCpuSeconds() {
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  return CpuSeconds(ru);
}

// Runs `args` (args[0] a path) as a child process, waits for it; its wall
// seconds, peak RSS (MiB; spawned from a large process, it counts that
// one's memory too) and CPU seconds. False when it could not run or failed.
bool RunChild(const std::vector<std::string>& args, double* seconds, double* peak_rss_mib,
              double* cpu_seconds = nullptr) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  const double t0 = Now();
  pid_t pid = 0;
  const int e = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (e != 0) {
    std::fprintf(stderr, "%s: cannot run: %s\n", argv[0], std::strerror(e));
    return false;
  }
  int status = 0;
  struct rusage ru;
  if (wait4(pid, &status, 0, &ru) != pid) return false;
  *seconds = Now() - t0;
  if (peak_rss_mib) *peak_rss_mib = ru.ru_maxrss / 1024.0;
  if (cpu_seconds) *cpu_seconds = CpuSeconds(ru);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::fprintf(stderr, "%s failed (status %d)\n", args[0].c_str(), status);
    return false;
  }
  return true;
}

// Peak RSS (MiB) of `mcw decode MCW -o PC2` (a fresh process: nothing of
// this one counted); negative when it failed.
double DecodePeakRss(const std::string& mcw, const std::string& mcw_path,
                     const std::string& pc2_path) {
  double secs = 0, rss = 0;
  if (!RunChild({mcw, "decode", mcw_path, "-o", pc2_path, "--force", "--quiet"}, &secs, &rss))
    return -1;
  return rss;
}

int Memory(const std::string& path, const std::vector<int>& lengths, const std::string& mcw,
           const std::string& dir) {
  std::printf("sequence,length_x,frames,peak_rss_mib,bytes,decode_peak_rss_mib\n");
  for (int k : lengths) {
    int fds[2];
    if (pipe(fds) != 0) return 74;
    const pid_t pid = fork();
    if (pid == 0) {
      close(fds[0]);
      auto in = OpenSequence(path);
      if (!in.ok()) _exit(65);
      PingPongReader pp(**in, uint32_t(k));
      EncodeOptions o;
      uint64_t bytes = 0;
      // The archive goes to a file as it streams, for the decode below.
      std::FILE* file = std::fopen((dir + "/mcw_bench_memory.mcw").c_str(), "wb");
      if (!file) _exit(74);
      auto st = EncodeToCallback(pp, o, [&](const uint8_t* p, size_t n) {
        bytes += n;
        return std::fwrite(p, 1, n, file) == n ? Status::Ok() : IoError("write failed");
      });
      if (!st.ok() || std::fclose(file) != 0) _exit(70);
      struct rusage ru0;
      getrusage(RUSAGE_SELF, &ru0);
      char line[256];
      const int n =
          std::snprintf(line, sizeof line, "%s,%d,%u,%.1f,%llu", path.c_str(), k, pp.frame_count(),
                        ru0.ru_maxrss / 1024.0, static_cast<unsigned long long>(bytes));
      if (write(fds[1], line, size_t(n)) < 0) _exit(74);
      _exit(0);
    }
    close(fds[1]);
    char buf[256] = {};
    const ssize_t n = read(fds[0], buf, sizeof buf - 1);
    close(fds[0]);
    int status = 0;
    waitpid(pid, &status, 0);
    if (n <= 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) return 70;
    // Spawned from this small process: a child's peak RSS counts the
    // memory of the process it was spawned from.
    const double dec_rss =
        DecodePeakRss(mcw, dir + "/mcw_bench_memory.mcw", dir + "/mcw_bench_memory.pc2");
    if (dec_rss < 0) return 70;
    std::printf("%s,%.1f\n", buf, dec_rss);
    std::fflush(stdout);
  }
  ::unlink((dir + "/mcw_bench_memory.mcw").c_str());
  ::unlink((dir + "/mcw_bench_memory.pc2").c_str());
  ::unlink((dir + "/mcw_bench_memory.obj").c_str());
  return 0;
}

// Seconds of one in-memory decode of `bytes` (every frame into `out`).
double DecodeFromMemory(const std::vector<uint8_t>& bytes, const DecodeOptions& d,
                        std::vector<float>* out, uint32_t frames) {
  const double t0 = Now();
  auto dec = OpenMcwBytes(bytes, d);
  if (!dec.ok() || !(*dec)->ReadFrames(0, frames, out->data()).ok()) return -1;
  return Now() - t0;
}

int Files(const std::string& path, int threads, int repeats, double kg, const std::string& mcw,
          const std::string& dir) {
  Loaded in;
  if (!Load(path, &in)) return 65;
  const Sequence& seq = in.seq;
  const double vf = double(seq.vertex_count) * seq.frame_count;
  const std::string archive = dir + "/mcw_bench_files.mcw", decoded = dir + "/mcw_bench_files.pc2";
  char kg_text[32];
  std::snprintf(kg_text, sizeof kg_text, "%g", kg);
  const std::string t = std::to_string(threads);
  const std::vector<std::string> enc_cmd = {
      mcw, "encode", path, "-o", archive, "--force", "--quiet", "--kg", kg_text, "--threads", t};
  const std::vector<std::string> dec_cmd = {mcw,       "decode",  archive,     "-o", decoded,
                                            "--force", "--quiet", "--threads", t};
  // Wall seconds, and CPU seconds (user + system, every thread: steadier
  // than wall time on a shared machine).
  std::vector<double> mem_enc, mem_dec, file_enc, file_dec, mem_enc_cpu, mem_dec_cpu, file_enc_cpu,
      file_dec_cpu;
  std::vector<float> out(size_t(seq.vertex_count) * 3 * seq.frame_count);
  for (int r = 0; r < repeats; ++r) {
    EncodeOptions o;
    o.target_value = kg;
    o.threads = threads;
    double t0 = Now(), c0 = SelfCpuSeconds();
    auto bytes = EncodeToMemory(*in.mem, o);
    if (!bytes.ok()) return 70;
    mem_enc.push_back(Now() - t0);
    mem_enc_cpu.push_back(SelfCpuSeconds() - c0);
    DecodeOptions d;
    d.threads = threads;
    c0 = SelfCpuSeconds();
    const double ds = DecodeFromMemory(*bytes, d, &out, seq.frame_count);
    if (ds < 0) return 70;
    mem_dec.push_back(ds);
    mem_dec_cpu.push_back(SelfCpuSeconds() - c0);
    double secs = 0, cpu = 0;
    if (!RunChild(enc_cmd, &secs, nullptr, &cpu)) return 70;
    file_enc.push_back(secs);
    file_enc_cpu.push_back(cpu);
    if (!RunChild(dec_cmd, &secs, nullptr, &cpu)) return 70;
    file_dec.push_back(secs);
    file_dec_cpu.push_back(cpu);
  }
  const double me = Median(mem_enc), md = Median(mem_dec), fe = Median(file_enc),
               fd = Median(file_dec);
  std::printf(
      "sequence,vertices,frames,threads,kg,memory_encode_mvfps,file_encode_mvfps,encode_ratio,"
      "memory_decode_mvfps,"
      "file_decode_mvfps,decode_ratio,memory_encode_s,file_encode_s,memory_decode_s,file_decode_s,"
      "memory_encode_cpu_s,file_encode_cpu_s,encode_cpu_ratio,memory_decode_cpu_s,file_decode_cpu_"
      "s,"
      "decode_cpu_ratio\n");
  const double mec = Median(mem_enc_cpu), fec = Median(file_enc_cpu), mdc = Median(mem_dec_cpu),
               fdc = Median(file_dec_cpu);
  std::printf(
      "%s,%u,%u,%d,%g,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.3f,%.4f,%.4f,%."
      "3f\n",
      path.c_str(), seq.vertex_count, seq.frame_count, threads, kg, vf / me / 1e6, vf / fe / 1e6,
      me / fe, vf / md / 1e6, vf / fd / 1e6, md / fd, me, fe, md, fd, mec, fec, mec / fec, mdc, fdc,
      mdc / fdc);
  ::unlink(archive.c_str());
  ::unlink(decoded.c_str());
  ::unlink((dir + "/mcw_bench_files.obj").c_str());
  return 0;
}

int Seek(const std::string& path, int threads, int repeats, double kg, uint32_t gof,
         const std::string& mcw, const std::string& dir) {
  Loaded in;
  if (!Load(path, &in)) return 65;
  const uint32_t V = in.seq.vertex_count, F = in.seq.frame_count;
  const std::string archive = dir + "/mcw_bench_seek.mcw", one = dir + "/mcw_bench_seek.pc2";
  EncodeOptions o;
  o.target_value = kg;
  o.threads = threads;
  o.gof = gof;
  if (!EncodeToFile(*in.mem, archive, o, {.overwrite = true}).ok()) return 70;
  auto info = ReadInfo(archive);
  if (!info.ok()) return 70;
  const uint32_t T = info->gof_size;
  DecodeOptions d;
  d.threads = threads;
  std::mt19937 rng(20);
  std::uniform_int_distribution<uint32_t> pick(0, F - 1);
  std::vector<float> frame(size_t(V) * 3), all(size_t(V) * 3 * F);
  // Open, and the whole-file decode, on fresh readers.
  std::vector<double> open_s, whole_s;
  for (int r = 0; r < 5; ++r) {
    const double t0 = Now();
    auto dec = OpenMcw(archive, d);
    if (!dec.ok()) return 70;
    open_s.push_back(Now() - t0);
    const double t1 = Now();
    if (!(*dec)->ReadFrames(0, F, all.data()).ok()) return 70;
    whole_s.push_back(Now() - t1);
  }
  // Cold and warm on one open reader: each random frame lies outside the
  // batch of GOFs read before (the reader holds the last GOFs it decoded:
  // a batch from the one asked, one GOF at one thread), then a second
  // random frame of that same GOF is read from the cache.
  // With too few GOFs for that, each cold read gets a fresh reader (its
  // open not timed, no key frames kept): cold_reader says which.
  const uint32_t G = (F + T - 1) / T, held = threads > 1 ? 2 * uint32_t(threads) : 1;
  const bool fresh = G < held + 2;
  auto reader = OpenMcw(archive, d);
  if (!reader.ok()) return 70;
  std::vector<double> cold_s, warm_s;
  uint32_t last_gof = UINT32_MAX;
  while (int(cold_s.size()) < repeats) {
    const uint32_t f = pick(rng);
    if (fresh) {
      reader = OpenMcw(archive, d);
      if (!reader.ok()) return 70;
    } else if (last_gof != UINT32_MAX && f / T >= last_gof && f / T < last_gof + held) {
      continue;  // in the batch the reader holds
    }
    last_gof = f / T;
    double t0 = Now();
    if (!(*reader)->ReadFrames(f, 1, frame.data()).ok()) return 70;
    cold_s.push_back(Now() - t0);
    const uint32_t g0 = last_gof * T, w = g0 + pick(rng) % std::min(T, F - g0);
    t0 = Now();
    if (!(*reader)->ReadFrames(w, 1, frame.data()).ok()) return 70;
    warm_s.push_back(Now() - t0);
  }
  // Random single frames on a reader opened with partial_reads (each read
  // decodes the coefficients its frame needs and keeps nothing).
  DecodeOptions dp = d;
  dp.partial_reads = true;
  auto partial = OpenMcw(archive, dp);
  if (!partial.ok()) return 70;
  std::vector<double> partial_s;
  for (int r = 0; r < repeats; ++r) {
    const uint32_t f = pick(rng);
    const double t0 = Now();
    if (!(*partial)->ReadFrames(f, 1, frame.data()).ok()) return 70;
    partial_s.push_back(Now() - t0);
  }
  // Every frame in order, one per call, on a fresh reader.
  std::vector<double> seq_s;
  for (int r = 0; r < 3; ++r) {
    auto dec = OpenMcw(archive, d);
    if (!dec.ok()) return 70;
    const double t0 = Now();
    for (uint32_t f = 0; f < F; ++f)
      if (!(*dec)->ReadFrames(f, 1, frame.data()).ok()) return 70;
    seq_s.push_back(Now() - t0);
  }
  // The one-shot CLI, a random frame each time.
  std::vector<double> cli_s;
  for (int r = 0; r < std::min(repeats, 20); ++r) {
    const uint32_t f = pick(rng);
    double secs = 0;
    if (!RunChild(
            {mcw, "decode", archive, "-o", one, "--force", "--quiet", "--threads",
             std::to_string(threads), "--frames", std::to_string(f) + ":" + std::to_string(f + 1)},
            &secs, nullptr))
      return 70;
    cli_s.push_back(secs);
  }
  const double vf = double(V) * F;
  std::printf(
      "sequence,vertices,frames,gof,bpvf,threads,cold_reader,open_ms,cold_frame_ms,warm_frame_ms,"
      "partial_frame_ms,sequential_mvfps,"
      "whole_file_mvfps,sequential_ratio,cli_one_frame_ms\n");
  std::printf("%s,%u,%u,%u,%.4f,%d,%s,%.3f,%.3f,%.4f,%.3f,%.3f,%.3f,%.3f,%.2f\n", path.c_str(), V,
              F, T, info->bpvf_total, threads, fresh ? "fresh" : "same", 1e3 * Median(open_s),
              1e3 * Median(cold_s), 1e3 * Median(warm_s), 1e3 * Median(partial_s),
              vf / Median(seq_s) / 1e6, vf / Median(whole_s) / 1e6, Median(whole_s) / Median(seq_s),
              1e3 * Median(cli_s));
  ::unlink(archive.c_str());
  ::unlink(one.c_str());
  ::unlink((dir + "/mcw_bench_seek.obj").c_str());
  return 0;
}

int Subdivide(const std::string& path, const std::string& out_path) {
  Loaded in;
  if (!Load(path, &in)) return 65;
  const Sequence& src = in.seq;
  if (!src.has_mesh) {
    std::fprintf(stderr, "%s: no mesh to subdivide\n", path.c_str());
    return 65;
  }
  // New vertex per undirected edge, numbered after the old ones.
  const uint32_t V = src.vertex_count;
  std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
  std::vector<std::pair<uint32_t, uint32_t>> ends;
  auto midpoint = [&](uint32_t a, uint32_t b) {
    const auto key = std::minmax(a, b);
    auto [it, added] = mid.emplace(key, V + uint32_t(ends.size()));
    if (added) ends.push_back(key);
    return it->second;
  };
  Sequence dst;
  dst.has_mesh = true;
  dst.info = src.info;
  for (size_t f = 0; f < src.mesh.face_count(); ++f) {
    const uint32_t* c = src.mesh.face(f);
    for (uint32_t k = 1; k + 1 < src.mesh.face_size(f); ++k) {
      const uint32_t a = c[0], b = c[k], e = c[k + 1];
      const uint32_t ab = midpoint(a, b), be = midpoint(b, e), ea = midpoint(e, a);
      const uint32_t tris[4][3] = {{a, ab, ea}, {ab, b, be}, {ea, be, e}, {ab, be, ea}};
      for (const auto& t : tris) dst.mesh.AddFace(t, 3);
    }
  }
  dst.vertex_count = dst.mesh.vertex_count = V + uint32_t(ends.size());
  dst.frame_count = src.frame_count;
  dst.positions.resize(size_t(dst.vertex_count) * 3 * dst.frame_count);
  for (uint32_t t = 0; t < src.frame_count; ++t) {
    const float* p = src.frame(t);
    float* q = dst.frame(t);
    std::copy(p, p + size_t(V) * 3, q);
    for (size_t e = 0; e < ends.size(); ++e)
      for (int x = 0; x < 3; ++x)
        q[(V + e) * 3 + x] =
            0.5f * (p[size_t(ends[e].first) * 3 + x] + p[size_t(ends[e].second) * 3 + x]);
  }
  auto reader = MakeMemoryReader(dst, out_path);
  WriteOptions w;
  w.overwrite = true;
  Status s = WriteSequence(*reader, out_path, w);
  if (!s.ok()) {
    std::fprintf(stderr, "%s\n", s.ToString().c_str());
    return 74;
  }
  std::printf("%s: %u vertices, %zu faces, %u frames\n", out_path.c_str(), dst.vertex_count,
              dst.mesh.face_count(), dst.frame_count);
  return 0;
}

// CPU seconds of the calling thread (a shared machine's waits do not count).
double ThreadCpuSeconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// The attributes of `path` coded and parsed `repeats` times per coding.
int Attributes(const std::string& path, int repeats) {
  auto in = OpenSequence(path);
  if (!in.ok()) {
    std::fprintf(stderr, "%s\n", in.status().ToString().c_str());
    return 66;
  }
  const Mesh& mesh = (*in)->mesh();
  const MeshAttributes& a = (*in)->attributes();
  std::printf("asset,coding,uvs,normals,corners,bytes,encode_cpu_ms,decode_cpu_ms\n");
  for (AttributeCoding coding : {AttributeCoding::kDelta, AttributeCoding::kPredicted}) {
    std::vector<double> enc_s, dec_s;
    std::vector<uint8_t> payload;
    for (int r = 0; r < repeats; ++r) {
      const double t0 = ThreadCpuSeconds();
      payload = SerializeAttributes(mesh, a, 0, nullptr, coding);
      const double t1 = ThreadCpuSeconds();
      MeshAttributes back;
      AttributesLayout layout;
      Status s = ParseAttributes(payload.data(), payload.size(), mesh, &back, &layout, coding);
      const double t2 = ThreadCpuSeconds();
      if (!s.ok() || !(back == a)) {
        std::fprintf(stderr, "%s: coding %d does not round-trip\n", path.c_str(), int(coding));
        return 70;
      }
      enc_s.push_back(t1 - t0);
      dec_s.push_back(t2 - t1);
    }
    std::printf("%s,%d,%zu,%zu,%zu,%zu,%.3f,%.3f\n", path.c_str(), int(coding), a.uvs.size() / 2,
                a.normals.size() / 3, mesh.face_vertices.size(), payload.size(),
                1e3 * Median(enc_s), 1e3 * Median(dec_s));
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  mcw::KeepBuffersAllocated();  // as mcw does
  if (argc < 3) {
    std::fprintf(
        stderr,
        "usage: mcw_bench speed|decode|memory|files|seek|attributes SEQ.pc2 [--threads 1,2] "
        "[--repeats N] [--kg P] [--lengths 1,4,8]\n"
        "          [--gof T] [--mcw build/mcw] [--dir /dev/shm]; mcw_bench subdivide "
        "SEQ.pc2 OUT.pc2\n");
    return 2;
  }
  const std::string mode = argv[1], path = argv[2];
  if (mode == "subdivide") {
    if (argc != 4) return 2;
    return Subdivide(path, argv[3]);
  }
  std::vector<int> threads = {1, 2}, lengths = {1, 4, 8};
  if (mode == "files") threads = {2};
  if (mode == "seek") threads = {1};
  int repeats = mode == "seek" ? 100 : 5;
  std::string mcw = "build/mcw", dir = "/dev/shm";
  uint32_t gof = 0;  // seek: frames per GOF of the archive (0 = the encoder's default)
  double kg = 0.5;
  Backend backend = Backend::kHighway;
  std::vector<Backend> backends = {backend};
  for (int i = 3; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--threads")
      threads = ParseList(v);
    else if (k == "--lengths")
      lengths = ParseList(v);
    else if (k == "--repeats")
      repeats = std::max(1, std::atoi(v.c_str()));
    else if (k == "--kg")
      kg = std::atof(v.c_str());
    else if (k == "--mcw")
      mcw = v;
    else if (k == "--gof")
      gof = uint32_t(std::atoi(v.c_str()));
    else if (k == "--dir")
      dir = v;
    else if (k == "--backend") {
      backends.clear();
      for (size_t b = 0; b <= v.size();) {
        const size_t e = std::min(v.find(',', b), v.size());
        backends.push_back(ParseBackend(v.substr(b, e - b)));
        b = e + 1;
      }
      backend = backends.front();
    } else {
      std::fprintf(stderr, "unknown option %s\n", k.c_str());
      return 2;
    }
  }
  if (mode == "attributes") return Attributes(path, repeats);
  if (mode == "speed") return Speed(path, threads, repeats, kg, backend);
  if (mode == "decode") return DecodeOnly(path, threads, repeats, kg, backends);
  if (mode == "memory") return Memory(path, lengths, mcw, dir);
  if (mode == "files") return Files(path, threads.front(), repeats, kg, mcw, dir);
  if (mode == "seek") return Seek(path, threads.front(), repeats, kg, gof, mcw, dir);
  std::fprintf(stderr, "unknown mode %s\n", mode.c_str());
  return 2;
}
