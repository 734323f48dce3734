// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Fuzz targets: the animation-cache readers (PC2, MDD, OBJ, glTF, Alembic) on
// arbitrary bytes; which one is chosen at build time (MCW_FUZZ_FORMAT).
#include "io/alembic.h"
#include "io/io.h"
#include "tests/fuzz/fuzz_util.h"

#ifndef MCW_FUZZ_FORMAT
#error "define MCW_FUZZ_FORMAT as the file suffix, e.g. \".pc2\""
#endif

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  mcw::fuzz::TempInput in(data, size, MCW_FUZZ_FORMAT);
  if (in.path().empty()) return 0;
  const std::string suffix = MCW_FUZZ_FORMAT;
  if (suffix == ".obj") {
    (void)mcw::ReadObj(in.path());
    return 0;
  }
  if (suffix == ".abc") (void)mcw::DescribeAlembic(in.path());  // the whole object/property tree
  mcw::OpenOptions o;
  o.weld = size % 2 == 1;  // both glTF paths
  // A clip's length comes from its key times: without a cap, a tiny input
  // asks for hours of (linear, not hung) baking and trips the timeout.
  o.max_bake_frames = 20000;
  auto r = mcw::OpenSequence(in.path(), o);
  if (!r.ok()) return 0;
  const uint64_t vf = uint64_t((*r)->vertex_count()) * (*r)->frame_count();
  if (vf > (uint64_t(1) << 22))
    return 0;  // a valid header for a huge cache: reading it all proves nothing more
  std::vector<float> frame(size_t((*r)->vertex_count()) * 3);
  for (uint32_t f = 0; f < (*r)->frame_count(); ++f)
    if (!(*r)->ReadFrames(f, 1, frame.data()).ok()) break;
  return 0;
}
