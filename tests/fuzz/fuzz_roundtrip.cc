// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Fuzz target: encode -> decode of a small sequence built from the bytes.
// Asserts the target is met and that encoding is deterministic (twice, same
// bytes) — for every target kind the bytes pick.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "pipeline/mcw.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 8) return 0;
  // Header: grid side (2..9), frames (1..40), target kind and value, scheme, GOF.
  const uint32_t side = 2 + data[0] % 8, frames = 1 + data[1] % 40;
  const uint8_t target = data[2] % 3;  // kg, max-error, lossless
  const double value = target == 0 ? 0.05 + (data[3] % 100) / 25.0 : 1e-4 + (data[3] % 100) * 1e-3;
  mcw::Sequence s;
  s.vertex_count = side * side;
  s.frame_count = frames;
  s.has_mesh = true;
  s.mesh.vertex_count = s.vertex_count;
  for (uint32_t y = 0; y + 1 < side; ++y)
    for (uint32_t x = 0; x + 1 < side; ++x) {
      const uint32_t a = y * side + x, t1[3] = {a, a + 1, a + side + 1},
                     t2[3] = {a, a + side + 1, a + side};
      s.mesh.AddFace(t1, 3);
      s.mesh.AddFace(t2, 3);
    }
  // Positions: a grid moved by the remaining bytes (any float32 value).
  s.positions.resize(size_t(frames) * s.vertex_count * 3);
  for (size_t i = 0; i < s.positions.size(); ++i) {
    const size_t k = 8 + (i * 4) % (size - 8 >= 4 ? size - 8 - 3 : 1);
    float f = float(i % 3 == 0 ? (i / 3) % side : (i / 3) / side);
    if (k + 4 <= size) {
      int32_t bits;
      std::memcpy(&bits, data + k, 4);
      const float delta = float(bits % 1000) / 997.0f;
      f += delta * (data[4] % 4 == 0 ? 1e-3f : 1.0f);
    }
    s.positions[i] = f;
  }
  auto in = mcw::MakeMemoryReader(s);
  mcw::EncodeOptions o;
  o.target = target == 0 ? mcw::TargetKind::kKg
                         : (target == 1 ? mcw::TargetKind::kMaxError : mcw::TargetKind::kLossless);
  o.target_value = value;
  o.scheme = static_cast<mcw::Scheme>(data[5] % 3);
  o.gof = 4 + data[6] % 30;
  o.threads = 1;
  o.compensation = static_cast<mcw::Compensation>(data[7] % 3);
  mcw::EncodeStats st;
  auto a = mcw::EncodeToMemory(*in, o, &st);
  if (!a.ok()) {  // a valid sequence must encode
    std::fprintf(stderr, "encode failed: %s\n", a.status().ToString().c_str());
    std::abort();
  }
  auto b = mcw::EncodeToMemory(*in, o);
  if (!b.ok() || *a != *b) std::abort();  // deterministic
  auto dec = mcw::OpenMcwBytes(*a);
  if (!dec.ok()) std::abort();
  auto out = mcw::ReadAll(**dec);
  if (!out.ok()) std::abort();
  double worst = 0;
  for (size_t i = 0; i < s.positions.size(); i += 3) {
    double d2 = 0;
    for (int c = 0; c < 3; ++c) {
      const double d = double(out->positions[i + c]) - double(s.positions[i + c]);
      d2 += d * d;
    }
    worst = std::max(worst, std::sqrt(d2));
  }
  if (o.target == mcw::TargetKind::kLossless &&
      std::memcmp(out->positions.data(), s.positions.data(), s.positions.size() * 4) != 0)
    std::abort();
  if (o.target == mcw::TargetKind::kMaxError && worst > value) std::abort();
  if (o.target == mcw::TargetKind::kKg) {
    auto m = mcw::Evaluate(*in, **dec);
    if (!m.ok() || (std::isfinite(m->kg_percent) && m->kg_percent > value)) std::abort();
  }
  return 0;
}
