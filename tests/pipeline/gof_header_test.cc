// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// The GOF payload's one definition (pipeline/format/gof_header.h): what the writer
// writes the reader reads back, and a fixed byte array reads as the format
// says, so that neither direction can drift.
#include "pipeline/format/gof_header.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

namespace mcw {
namespace {

// The sections of `h` as vectors, to compare.
std::vector<std::vector<uint8_t>> Sections(const GofHeader& h) {
  auto bytes = [](const uint8_t* p, size_t n) { return std::vector<uint8_t>(p, p + n); };
  return {bytes(h.key, h.key_size), bytes(h.labels, h.labels_size), bytes(h.disp, h.disp_size),
          bytes(h.coef, h.coef_size), bytes(h.corr, h.corr_size)};
}

TEST(GofHeader, WhatIsWrittenIsReadBack) {
  const std::vector<uint8_t> key = {1, 2, 3}, labels = {4}, disp = {}, coef = {5, 6, 7, 8},
                             corr = {9, 10};
  for (uint8_t flags : {0, 1, 2, 3, 4, 5, 6, 7}) {
    GofHeader h;
    h.flags = flags;
    h.n = 33;
    h.levels = 5;
    h.clusters = 300;  // two bytes as a varint
    h.disp_step = 2;
    h.key_step = 1u << 30;
    if (flags & GofHeader::kAffine) {
      h.blend_radius = 3;
      h.affine_shift = 20;
    }
    h.steps = {1, 127, 128, 1 << 30, 7, 9};
    h.key = key.data();
    h.key_size = key.size();
    h.labels = labels.data();
    h.labels_size = labels.size();
    h.disp = disp.data();
    h.disp_size = disp.size();
    h.coef = coef.data();
    h.coef_size = coef.size();
    if (flags & GofHeader::kCorrections) {
      h.corr = corr.data();
      h.corr_size = corr.size();
    }
    const std::vector<uint8_t> payload = SerializeGofHeader(h);
    GofHeader back;
    ASSERT_TRUE(ParseGofHeader(payload.data(), payload.size(), &back).ok()) << int(flags);
    EXPECT_EQ(back.flags, h.flags);
    EXPECT_EQ(back.n, h.n);
    EXPECT_EQ(back.levels, h.levels);
    EXPECT_EQ(back.clusters, h.clusters);
    EXPECT_EQ(back.disp_step, h.disp_step);
    EXPECT_EQ(back.key_step, h.key_step);
    EXPECT_EQ(back.blend_radius, h.blend_radius);
    EXPECT_EQ(back.affine_shift, h.affine_shift);
    EXPECT_EQ(back.steps, h.steps);
    EXPECT_EQ(Sections(back), Sections(h)) << int(flags);
    // The sections are read in place, not copied.
    EXPECT_EQ(back.coef, payload.data() + payload.size() - coef.size() -
                             (flags & GofHeader::kCorrections ? corr.size() + 1 : 0));
  }
}

// An affine GOF with corrections, byte by byte as docs/format.md 6.1 gives it.
const std::vector<uint8_t> kFixed = {
    0x07,              // flags: boundary, corrections, affine
    0x10,              // n = 16
    0x04,              // levels = 4
    0xAC, 0x02,        // clusters = 300
    0x03,              // disp_step = 3
    0x80, 0x01,        // key_step = 128
    0x02,              // blend_radius = 2 (affine)
    0x10,              // affine_shift = 16 (affine)
    0x02, 0x05, 0x09,  // 2 steps: 5, 9
    0x02, 0xAA, 0xBB,  // key
    0x00,              // labels (empty)
    0x01, 0xCC,        // displacements
    0x01, 0xDD,        // coefficients
    0x01, 0xEE,        // corrections
};

TEST(GofHeader, AFixedPayloadReadsAsTheFormatSays) {
  GofHeader h;
  ASSERT_TRUE(ParseGofHeader(kFixed.data(), kFixed.size(), &h).ok());
  EXPECT_EQ(h.flags, 7);
  EXPECT_EQ(h.n, 16u);
  EXPECT_EQ(h.levels, 4u);
  EXPECT_EQ(h.clusters, 300u);
  EXPECT_EQ(h.disp_step, 3u);
  EXPECT_EQ(h.key_step, 128u);
  EXPECT_EQ(h.blend_radius, 2u);
  EXPECT_EQ(h.affine_shift, 16u);
  EXPECT_EQ(h.steps, (std::vector<int32_t>{5, 9}));
  const std::vector<std::vector<uint8_t>> sections = {{0xAA, 0xBB}, {}, {0xCC}, {0xDD}, {0xEE}};
  EXPECT_EQ(Sections(h), sections);
  // And the writer gives these bytes again.
  EXPECT_EQ(SerializeGofHeader(h), kFixed);
}

TEST(GofHeader, DamagedPayloadsAreCorrupt) {
  auto parse = [](std::vector<uint8_t> bytes) {
    GofHeader h;
    return ParseGofHeader(bytes.data(), bytes.size(), &h);
  };
  // Every truncation, and one byte too many.
  for (size_t cut = 0; cut < kFixed.size(); ++cut) {
    const Status s = parse(std::vector<uint8_t>(kFixed.begin(), kFixed.begin() + cut));
    EXPECT_EQ(s.code(), StatusCode::kCorrupt) << cut;
  }
  std::vector<uint8_t> longer = kFixed;
  longer.push_back(0);
  EXPECT_EQ(parse(longer).message(), "GOF chunk has trailing bytes");
  // Fields out of range, each on its own.
  std::vector<uint8_t> bad = kFixed;
  bad[0] = 0x0F;  // an unknown flag
  EXPECT_EQ(parse(bad).message(), "GOF header fields out of range");
  bad = kFixed;
  bad[1] = 0x00;  // n = 0
  EXPECT_EQ(parse(bad).message(), "GOF header fields out of range");
  bad = kFixed;
  bad[8] = 0x08;  // blend radius over kMaxBlendRadius
  EXPECT_EQ(parse(bad).message(), "GOF header fields out of range");
  bad = kFixed;
  bad[10] = 0x06;  // 6 steps for 4 levels
  EXPECT_EQ(parse(bad).message(), "GOF header fields out of range");
  bad = kFixed;
  bad[11] = 0x00;  // a step of 0
  EXPECT_EQ(parse(bad).message(), "GOF quantization step out of range");
  bad = kFixed;
  bad[13] = 0x7F;  // the key section runs past the end
  EXPECT_EQ(parse(bad).message(), "GOF sections run past the chunk");
  bad = kFixed;
  bad[21] = 0x05;  // the corrections run past the end
  EXPECT_EQ(parse(bad).message(), "GOF corrections run past the chunk");
}

}  // namespace
}  // namespace mcw
