// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// mcw_baselines: the per-frame and PCA coders mcw is compared with, run on
// the same sequences in the same harness (bench/README.md).
//
//   mcw_baselines SEQ.pc2 [--quick] [--only draco|meshopt|pca] [--frames N] [--speed S]
// (--frames N: the first N frames only, e.g. 1 for a key frame's
// comparison; --speed S: Draco at that speed only) prints CSV:
// sequence,coder,setting,bytes,bpvf,kg,encode_s,decode_s,peak_rss_mib (peak RSS of the process
// while the row ran, the whole input sequence and its decoded copy in memory included; PCA's rows
// include the one SVD).
//
// Each baseline's distortion is measured on its real decoded output:
//  - draco: every frame as a Draco mesh (libdraco), positions quantized to
//    8..14 bits, at speed 0 (= draco_encoder -cl 10), 5 (Draco's default) and
//    10 (fastest). Draco renumbers points; to map them back exactly each
//    frame is also encoded with its vertex ids as an extra attribute; Draco
//    quantizes each point on its own and predicts losslessly, so both files
//    decode to the same positions (checked, as sorted lists) and the ids of
//    the second tell where each decoded point came from (its size is not
//    counted).
//  - meshopt: positions quantized to 10..16 bits over the sequence's box,
//    meshoptimizer's vertex codec per frame, or on frame-to-frame deltas of
//    the quantized values, each followed by zstd -19.
//  - pca: Alexa & Mueller, the mean shape plus k principal components of
//    the frames (SVD), basis and coefficients quantized to 12 bits, zstd -19.
#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>
#include <meshoptimizer.h>
#include <zstd.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "bench/peak_rss.h"
#include "io/file.h"
#include "io/io.h"

namespace {

using mcw::Sequence;

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// KG error (percent) of `dec` against the sequence.
double Kg(const Sequence& s, const std::vector<float>& dec) {
  const uint32_t V = s.vertex_count;
  double err = 0, den = 0;
  for (uint32_t f = 0; f < s.frame_count; ++f) {
    const float* a = s.frame(f);
    const float* b = dec.data() + size_t(f) * V * 3;
    double c[3] = {0, 0, 0};
    for (uint32_t v = 0; v < V; ++v)
      for (int k = 0; k < 3; ++k) c[k] += a[3 * v + k];
    for (int k = 0; k < 3; ++k) c[k] /= V;
    for (uint32_t v = 0; v < V; ++v)
      for (int k = 0; k < 3; ++k) {
        const double d = double(b[3 * v + k]) - a[3 * v + k], e = a[3 * v + k] - c[k];
        err += d * d;
        den += e * e;
      }
  }
  return 100.0 * std::sqrt(err / den);
}

void Row(const Sequence& s, const std::string& name, const char* coder, const std::string& setting,
         size_t bytes, double kg, double enc, double dec) {
  std::printf("%s,%s,%s,%zu,%.4f,%.5f,%.4f,%.4f,%.1f\n", name.c_str(), coder, setting.c_str(),
              bytes, 8.0 * bytes / (double(s.vertex_count) * s.frame_count), kg, enc, dec,
              mcw::bench::PeakRssMiB());
  std::fflush(stdout);
}

// printf-built: GCC 12 warns falsely (-Wrestrict) on chained std::string +.
template <typename... A>
std::string Setting(const char* fmt, A... args) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

std::vector<uint8_t> Zstd(const void* data, size_t n) {
  std::vector<uint8_t> out(ZSTD_compressBound(n));
  out.resize(ZSTD_compress(out.data(), out.size(), data, n, 19));
  return out;
}

// ---------------------------------------------------------------- Draco

std::unique_ptr<draco::Mesh> DracoMesh(const Sequence& s, const float* pos, bool with_ids) {
  auto m = std::make_unique<draco::Mesh>();
  const uint32_t V = s.vertex_count;
  m->set_num_points(V);
  draco::GeometryAttribute ga;
  ga.Init(draco::GeometryAttribute::POSITION, nullptr, 3, draco::DT_FLOAT32, false,
          sizeof(float) * 3, 0);
  const int pa = m->AddAttribute(ga, true, V);
  for (uint32_t v = 0; v < V; ++v)
    m->attribute(pa)->SetAttributeValue(draco::AttributeValueIndex(v), pos + 3 * v);
  if (with_ids) {
    draco::GeometryAttribute gi;
    gi.Init(draco::GeometryAttribute::GENERIC, nullptr, 1, draco::DT_INT32, false, sizeof(int32_t),
            0);
    const int ia = m->AddAttribute(gi, true, V);
    for (uint32_t v = 0; v < V; ++v) {
      const int32_t id = int32_t(v);
      m->attribute(ia)->SetAttributeValue(draco::AttributeValueIndex(v), &id);
    }
  }
  for (size_t f = 0; f < s.mesh.face_count(); ++f) {
    const uint32_t* c = s.mesh.face(f);
    for (uint32_t k = 1; k + 1 < s.mesh.face_size(f); ++k) {  // polygons as fans
      draco::Mesh::Face face = {draco::PointIndex(c[0]), draco::PointIndex(c[k]),
                                draco::PointIndex(c[k + 1])};
      m->AddFace(face);
    }
  }
  return m;
}

void Draco(const Sequence& s, const std::string& name, bool quick, int only_speed) {
  const uint32_t V = s.vertex_count;
  const std::vector<int> bits =
      quick ? std::vector<int>{10, 12} : std::vector<int>{8, 9, 10, 11, 12, 13, 14};
  const std::vector<int> speeds = only_speed >= 0 ? std::vector<int>{only_speed}
                                  : quick         ? std::vector<int>{0}
                                                  : std::vector<int>{0, 5, 10};
  for (int speed : speeds) {
    for (int b : bits) {
      mcw::bench::ResetPeakRss();
      draco::Encoder enc;
      enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, b);
      enc.SetAttributeQuantization(draco::GeometryAttribute::GENERIC, 0);
      enc.SetSpeedOptions(speed, speed);
      std::vector<float> dec(size_t(s.frame_count) * V * 3, 0.f);
      size_t bytes = 0;
      double t_enc = 0, t_dec = 0;
      bool ok = true;
      for (uint32_t f = 0; f < s.frame_count && ok; ++f) {
        auto mesh = DracoMesh(s, s.frame(f), false);
        draco::EncoderBuffer buf;
        double t0 = Now();
        const draco::Status es = enc.EncodeMeshToBuffer(*mesh, &buf);
        ok = es.ok();
        if (!ok) std::fprintf(stderr, "draco encode: %s\n", es.error_msg());
        t_enc += Now() - t0;
        bytes += buf.size();
        draco::DecoderBuffer in;
        in.Init(buf.data(), buf.size());
        draco::Decoder decoder;
        t0 = Now();
        auto out = decoder.DecodeMeshFromBuffer(&in);
        t_dec += Now() - t0;
        if (!out.ok()) {
          ok = false;
          break;
        }
        // The same frame with vertex ids: where every decoded point came from.
        auto tagged = DracoMesh(s, s.frame(f), true);
        draco::EncoderBuffer tbuf;
        draco::Encoder tenc = enc;
        if (!tenc.EncodeMeshToBuffer(*tagged, &tbuf).ok()) {
          ok = false;
          break;
        }
        draco::DecoderBuffer tin;
        tin.Init(tbuf.data(), tbuf.size());
        auto tout = decoder.DecodeMeshFromBuffer(&tin);
        if (!tout.ok()) {
          ok = false;
          break;
        }
        const draco::Mesh& dm = *out.value();
        const draco::Mesh& tm = *tout.value();
        const draco::PointAttribute* pos = dm.GetNamedAttribute(draco::GeometryAttribute::POSITION);
        const draco::PointAttribute* tpos =
            tm.GetNamedAttribute(draco::GeometryAttribute::POSITION);
        const draco::PointAttribute* ids = tm.GetNamedAttribute(draco::GeometryAttribute::GENERIC);
        if (dm.num_points() != V || tm.num_points() != V) {
          std::fprintf(stderr, "draco: %u and %u points decoded, %u encoded\n",
                       unsigned(dm.num_points()), unsigned(tm.num_points()), V);
          ok = false;
          break;
        }
        // Draco quantizes every point on its own and predicts losslessly, so
        // both files decode to the same positions, in another order: check
        // that (as sorted lists), then place the tagged file's points by id.
        std::vector<std::array<float, 3>> pa(V), pt(V);
        for (draco::PointIndex p(0); p < V; ++p) {
          int32_t id = -1;
          pos->GetMappedValue(p, pa[p.value()].data());
          tpos->GetMappedValue(p, pt[p.value()].data());
          ids->GetMappedValue(p, &id);
          if (id < 0 || uint32_t(id) >= V) {
            ok = false;
            break;
          }
          std::memcpy(&dec[(size_t(f) * V + id) * 3], pt[p.value()].data(), 12);
        }
        std::sort(pa.begin(), pa.end());
        std::sort(pt.begin(), pt.end());
        if (!ok || pa != pt) {
          std::fprintf(stderr, "draco: the tagged file decodes to other positions\n");
          ok = false;
          break;
        }
      }
      if (!ok) {
        std::fprintf(stderr, "%s: draco speed %d, %d bits failed or could not be mapped back\n",
                     name.c_str(), speed, b);
        continue;
      }
      Row(s, name, "draco", Setting("speed%d_q%d", speed, b), bytes, Kg(s, dec), t_enc, t_dec);
    }
  }
}

// ---------------------------------------------------------------- meshoptimizer

void Meshopt(const Sequence& s, const std::string& name, bool quick) {
  const uint32_t V = s.vertex_count, F = s.frame_count;
  float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t i = 0; i < s.positions.size(); ++i) {
    lo[i % 3] = std::min(lo[i % 3], s.positions[i]);
    hi[i % 3] = std::max(hi[i % 3], s.positions[i]);
  }
  const std::vector<int> bits = quick ? std::vector<int>{12, 16} : std::vector<int>{10, 12, 14, 16};
  for (bool delta : {false, true}) {
    for (int b : bits) {
      mcw::bench::ResetPeakRss();
      const double levels = double((1 << b) - 1);
      // 4 x uint16 per vertex: the vertex codec wants a multiple of 4 bytes.
      std::vector<uint16_t> q(size_t(F) * V * 4, 0), prev(size_t(V) * 4, 0), cur(size_t(V) * 4);
      const double t0 = Now();
      std::vector<uint8_t> stream;
      std::vector<uint8_t> buf(meshopt_encodeVertexBufferBound(V, 8));
      for (uint32_t f = 0; f < F; ++f) {
        for (uint32_t v = 0; v < V; ++v)
          for (int c = 0; c < 3; ++c) {
            const double ext = hi[c] > lo[c] ? hi[c] - lo[c] : 1.0;
            cur[4 * v + c] = uint16_t(std::lround((s.frame(f)[3 * v + c] - lo[c]) / ext * levels));
          }
        std::vector<uint16_t> in = cur;
        if (delta)
          for (size_t i = 0; i < in.size(); ++i) in[i] = uint16_t(cur[i] - prev[i]);
        const size_t n = meshopt_encodeVertexBuffer(buf.data(), buf.size(), in.data(), V, 8);
        const uint32_t len = uint32_t(n);
        stream.insert(stream.end(), reinterpret_cast<const uint8_t*>(&len),
                      reinterpret_cast<const uint8_t*>(&len) + 4);
        stream.insert(stream.end(), buf.begin(), buf.begin() + n);
        prev = cur;
      }
      const std::vector<uint8_t> packed = Zstd(stream.data(), stream.size());
      const double t_enc = Now() - t0;
      // Decode back: zstd, then the vertex codec frame by frame.
      const double t1 = Now();
      std::vector<uint8_t> raw(stream.size());
      ZSTD_decompress(raw.data(), raw.size(), packed.data(), packed.size());
      std::vector<float> dec(size_t(F) * V * 3);
      std::fill(prev.begin(), prev.end(), 0);
      size_t at = 0;
      for (uint32_t f = 0; f < F; ++f) {
        uint32_t len;
        std::memcpy(&len, &raw[at], 4);
        at += 4;
        if (meshopt_decodeVertexBuffer(cur.data(), V, 8, &raw[at], len) != 0)
          std::fprintf(stderr, "meshopt decode failed\n");
        at += len;
        if (delta)
          for (size_t i = 0; i < cur.size(); ++i) cur[i] = uint16_t(cur[i] + prev[i]);
        for (uint32_t v = 0; v < V; ++v)
          for (int c = 0; c < 3; ++c) {
            const double ext = hi[c] > lo[c] ? hi[c] - lo[c] : 1.0;
            dec[(size_t(f) * V + v) * 3 + c] = float(lo[c] + cur[4 * v + c] / levels * ext);
          }
        prev = cur;
      }
      const double t_dec = Now() - t1;
      Row(s, name, delta ? "meshopt-delta" : "meshopt", Setting("q%d", b), packed.size(),
          Kg(s, dec), t_enc, t_dec);
    }
  }
}

// ---------------------------------------------------------------- PCA

void Pca(const Sequence& s, const std::string& name, bool quick) {
  const uint32_t V = s.vertex_count, F = s.frame_count;
  mcw::bench::ResetPeakRss();
  const double t0 = Now();
  Eigen::MatrixXd A(F, 3 * V);
  for (uint32_t f = 0; f < F; ++f)
    for (uint32_t i = 0; i < 3 * V; ++i) A(f, i) = s.frame(f)[i];
  const Eigen::RowVectorXd mean = A.colwise().mean();
  A.rowwise() -= mean;
  Eigen::BDCSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const double t_svd = Now() - t0;
  const std::vector<int> ks =
      quick ? std::vector<int>{8, 32} : std::vector<int>{2, 4, 8, 16, 32, 64};
  const int bits = 12;
  for (int k : ks) {
    if (k > int(svd.singularValues().size())) continue;
    const double t1 = Now();
    Eigen::MatrixXd C =
        svd.matrixU().leftCols(k) * svd.singularValues().head(k).asDiagonal();  // F x k
    Eigen::MatrixXd B = svd.matrixV().leftCols(k);                              // 3V x k
    // Quantize each column to `bits` over its range; the mean shape to 16 bits.
    auto quantize = [&](Eigen::MatrixXd& M, int nb, std::vector<uint16_t>* out) {
      const double levels = double((1 << nb) - 1);
      for (int c = 0; c < M.cols(); ++c) {
        const double lo = M.col(c).minCoeff(), hi = M.col(c).maxCoeff(),
                     ext = hi > lo ? hi - lo : 1.0;
        for (int r = 0; r < M.rows(); ++r) {
          const uint16_t qv = uint16_t(std::lround((M(r, c) - lo) / ext * levels));
          out->push_back(qv);
          M(r, c) = lo + qv / levels * ext;
        }
      }
    };
    std::vector<uint16_t> payload;
    quantize(C, bits, &payload);
    quantize(B, bits, &payload);
    Eigen::MatrixXd Mq = mean;
    quantize(Mq, 16, &payload);
    const std::vector<uint8_t> packed = Zstd(payload.data(), payload.size() * 2);
    // Per-column ranges travel as floats too.
    const size_t bytes = packed.size() + 8 * size_t(2 * k + 3 * V);
    const double t_enc = Now() - t1 + t_svd;
    const double t2 = Now();
    Eigen::MatrixXd R = C * B.transpose();
    R.rowwise() += Mq.row(0);
    std::vector<float> dec(size_t(F) * V * 3);
    for (uint32_t f = 0; f < F; ++f)
      for (uint32_t i = 0; i < 3 * V; ++i) dec[size_t(f) * 3 * V + i] = float(R(f, i));
    const double t_dec = Now() - t2;
    Row(s, name, "pca", Setting("k%d", k), bytes, Kg(s, dec), t_enc, t_dec);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: mcw_baselines SEQ.pc2 [--quick] [--only draco|meshopt|pca] [--frames N] "
                 "[--speed S]\n");
    return 2;
  }
  bool quick = false;
  std::string only;
  uint32_t frames = UINT32_MAX;
  int speed = -1;
  for (int i = 2; i < argc; ++i) {
    if (std::string(argv[i]) == "--quick") quick = true;
    if (std::string(argv[i]) == "--only" && i + 1 < argc) only = argv[++i];
    if (std::string(argv[i]) == "--frames" && i + 1 < argc)
      frames = uint32_t(std::max(1L, std::strtol(argv[++i], nullptr, 10)));
    if (std::string(argv[i]) == "--speed" && i + 1 < argc)
      speed = int(std::clamp(std::strtol(argv[++i], nullptr, 10), 0L, 10L));
  }
  auto r = mcw::OpenSequence(argv[1]);
  if (!r.ok()) {
    std::fprintf(stderr, "%s\n", r.status().ToString().c_str());
    return 65;
  }
  auto s = mcw::ReadAll(**r);
  if (!s.ok()) return 65;
  // The first `frames` frames alone.
  s->frame_count = std::min(s->frame_count, frames);
  s->positions.resize(size_t(s->frame_count) * s->vertex_count * 3);
  const std::string name = mcw::BaseName(mcw::StripExtension(argv[1]));
  std::printf("sequence,coder,setting,bytes,bpvf,kg,encode_s,decode_s,peak_rss_mib\n");
  if (only.empty() || only == "draco") Draco(*s, name, quick, speed);
  if (only.empty() || only == "meshopt") Meshopt(*s, name, quick);
  if (only.empty() || only == "pca") Pca(*s, name, quick);
  return 0;
}
