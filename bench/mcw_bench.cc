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
// Output: CSV on stdout, one header line then one line per measurement.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "bench/peak_rss.h"
#include "io/io.h"
#include "pipeline/mcw.h"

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
  return v.empty() ? 0 : (v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]));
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

int Speed(const std::string& path, const std::vector<int>& threads, int repeats, double kg, kernels::Backend backend) {
  auto in = OpenSequence(path);
  if (!in.ok()) {
    std::fprintf(stderr, "%s\n", in.status().ToString().c_str());
    return 65;
  }
  auto seq = ReadAll(**in);
  if (!seq.ok()) return 65;
  auto mem = MakeMemoryReader(*seq, path);
  const double vf = double(seq->vertex_count) * seq->frame_count;
  std::printf(
      "sequence,backend,threads,encode_mvfps,decode_mvfps,encode_mbps,decode_mbps,encode_s,decode_s,bytes,bpvf,kg,"
      "encode_peak_rss_mib,decode_peak_rss_mib\n");
  for (int t : threads) {
    std::vector<double> enc_s, dec_s;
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
      const double t0 = Now();
      auto b = EncodeToMemory(*mem, o, &st);
      enc_s.push_back(Now() - t0);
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
      const double t1 = Now();
      {
        auto dec = OpenMcwBytes(bytes, d);
        if (!dec.ok() || !(*dec)->ReadFrames(0, seq->frame_count, out.data()).ok()) return 70;
        dec_s.push_back(Now() - t1);
      }
      dec_rss = std::max(dec_rss, bench::PeakRssMiB());
    }
    const double e = Median(enc_s), d = Median(dec_s);
    // MB/s of raw float32 frames.
    const double mb = vf * 12 / 1e6;
    std::printf("%s,%s,%d,%.3f,%.3f,%.2f,%.2f,%.4f,%.4f,%zu,%.4f,%.4f,%.1f,%.1f\n", path.c_str(),
                kernels::BackendName(backend), t, vf / e / 1e6, vf / d / 1e6, mb / e, mb / d, e, d, bytes.size(),
                st.bpvf_total, st.kg_percent, enc_rss, dec_rss);
    std::fflush(stdout);
  }
  return 0;
}

int Memory(const std::string& path, const std::vector<int>& lengths) {
  std::printf("sequence,length_x,frames,peak_rss_mib,bytes\n");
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
      auto st = EncodeToCallback(pp, o, [&](const uint8_t*, size_t n) {
        bytes += n;
        return Status::Ok();
      });
      if (!st.ok()) _exit(70);
      struct rusage ru;
      getrusage(RUSAGE_SELF, &ru);
      char line[256];
      const int n = std::snprintf(line, sizeof line, "%s,%d,%u,%.1f,%llu\n", path.c_str(), k, pp.frame_count(),
                                  ru.ru_maxrss / 1024.0, static_cast<unsigned long long>(bytes));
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
    std::fputs(buf, stdout);
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  mcw::KeepBuffersAllocated();  // as mcw does
  if (argc < 3) {
    std::fprintf(stderr, "usage: mcw_bench speed|memory SEQ.pc2 [--threads 1,2] [--repeats N] [--kg P] [--lengths 1,4,8]\n");
    return 2;
  }
  const std::string mode = argv[1], path = argv[2];
  std::vector<int> threads = {1, 2}, lengths = {1, 4, 8};
  int repeats = 5;
  double kg = 0.5;
  kernels::Backend backend = kernels::Backend::kHighway;
  for (int i = 3; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--threads") threads = ParseList(v);
    else if (k == "--lengths") lengths = ParseList(v);
    else if (k == "--repeats") repeats = std::max(1, std::atoi(v.c_str()));
    else if (k == "--kg") kg = std::atof(v.c_str());
    else if (k == "--backend") {
      if (v == "scalar") backend = kernels::Backend::kScalar;
      else if (v == "opencl") backend = kernels::Backend::kOpenCL;
      else backend = kernels::Backend::kHighway;
    }
    else {
      std::fprintf(stderr, "unknown option %s\n", k.c_str());
      return 2;
    }
  }
  if (mode == "speed") return Speed(path, threads, repeats, kg, backend);
  if (mode == "memory") return Memory(path, lengths);
  std::fprintf(stderr, "unknown mode %s\n", mode.c_str());
  return 2;
}
