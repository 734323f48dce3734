// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// A program outside the project, built against an installed mcw (CMake's
// find_package or pkg-config): decodes an .mcw through the public API and
// compares every frame with a PC2 decoded by the mcw tool.
//   mcw_consumer FILE.mcw DECODED.pc2   prints "mcw VERSION: V vertices, F frames, identical"
#include <mcw/mcw.h>

#include <cstdio>
#include <cstring>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: mcw_consumer FILE.mcw DECODED.pc2\n");
    return 2;
  }
  auto mcw_file = mcw::OpenMcw(argv[1]);
  if (!mcw_file.ok()) {
    std::fprintf(stderr, "%s\n", mcw_file.status().ToString().c_str());
    return 1;
  }
  auto pc2 = mcw::OpenSequence(argv[2]);
  if (!pc2.ok()) {
    std::fprintf(stderr, "%s\n", pc2.status().ToString().c_str());
    return 1;
  }
  mcw::FrameReader& a = **mcw_file;
  mcw::FrameReader& b = **pc2;
  if (a.vertex_count() != b.vertex_count() || a.frame_count() != b.frame_count() ||
      a.frame_count() == 0) {
    std::fprintf(stderr, "shape differs: %u x %u against %u x %u\n", a.vertex_count(),
                 a.frame_count(), b.vertex_count(), b.frame_count());
    return 1;
  }
  std::vector<float> fa(size_t(a.vertex_count()) * 3), fb(fa.size());
  for (uint32_t f = 0; f < a.frame_count(); ++f) {
    mcw::Status sa = a.ReadFrames(f, 1, fa.data()), sb = b.ReadFrames(f, 1, fb.data());
    if (!sa.ok() || !sb.ok()) {
      std::fprintf(stderr, "frame %u: %s %s\n", f, sa.ToString().c_str(), sb.ToString().c_str());
      return 1;
    }
    if (std::memcmp(fa.data(), fb.data(), fa.size() * sizeof(float)) != 0) {
      std::fprintf(stderr, "frame %u differs\n", f);
      return 1;
    }
  }
  std::printf("mcw %s: %u vertices, %u frames, identical\n", mcw::Version(), a.vertex_count(),
              a.frame_count());
  return 0;
}
