// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The three backends make byte-identical .mcw files and byte-identical
// decoded frames, on every sequence of the real data set.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>

#include "kernels/kernels.h"
#include "pipeline/mcw.h"
#include "tests/test_util.h"

namespace mcw {
namespace {

std::vector<Backend> Backends() {
  std::vector<Backend> out = {Backend::kScalar, Backend::kHighway};
  std::string why;
  if (kernels::GetKernels(kernels::Backend::kOpenCL, &why)) {
    out.push_back(Backend::kOpenCL);
  } else if (std::getenv("CI")) {
    ADD_FAILURE() << "OpenCL unavailable in CI: " << why;
  } else {
    std::fprintf(stderr, "OpenCL unavailable here (%s): compared scalar and highway only\n",
                 why.c_str());
  }
  return out;
}

void ExpectIdenticalAcrossBackends(FrameReader& in, const std::string& name,
                                   const EncodeOptions& base) {
  std::vector<uint8_t> reference;
  std::vector<float> decoded;
  for (Backend b : Backends()) {
    EncodeOptions o = base;
    o.backend = b;
    auto bytes = EncodeToMemory(in, o);
    ASSERT_TRUE(bytes.ok()) << name << " " << BackendName(b) << ": " << bytes.status().ToString();
    DecodeOptions d;
    d.backend = b;
    auto dec = OpenMcwBytes(reference.empty() ? *bytes : reference, d);
    ASSERT_TRUE(dec.ok()) << dec.status().ToString();
    auto seq = ReadAll(**dec);
    ASSERT_TRUE(seq.ok()) << seq.status().ToString();
    if (reference.empty()) {
      reference = *bytes;
      decoded = seq->positions;
      continue;
    }
    EXPECT_EQ(*bytes, reference) << name << ": " << BackendName(b)
                                 << " encodes other bytes than scalar";
    ASSERT_EQ(seq->positions.size(), decoded.size());
    EXPECT_EQ(0, std::memcmp(seq->positions.data(), decoded.data(), decoded.size() * 4))
        << name << ": " << BackendName(b) << " decodes other frames than scalar";
  }
}

TEST(BackendsCodec, SampleIsIdenticalForEveryTarget) {
  auto in = OpenSequence(test::SamplePath("fox.pc2"));
  ASSERT_TRUE(in.ok());
  for (TargetKind t : {TargetKind::kKg, TargetKind::kLossless}) {
    EncodeOptions o;
    o.target = t;
    o.gof = 16;
    o.compensation = Compensation::kOn;  // exercise the clustering kernels too
    ExpectIdenticalAcrossBackends(**in, "fox", o);
  }
}

TEST(BackendsCodec, EveryRealSequenceIsIdentical) {
  MCW_REQUIRE_DATA();
  for (const char* name : {"cow", "horse-gallop", "samba", "soldier-walk", "robot-dance", "fox"}) {
    auto in = OpenSequence(test::DataPath(std::string(name) + ".pc2"));
    ASSERT_TRUE(in.ok());
    EncodeOptions o;
    o.compensation = Compensation::kOn;
    ExpectIdenticalAcrossBackends(**in, name, o);
  }
}

}  // namespace
}  // namespace mcw
