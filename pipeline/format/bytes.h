// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Byte-level serialisation for the container: little-endian fixed-width
// fields and LEB128 varints. ByteReader checks every read against the end and
// reports the first failure, so parsing hostile bytes cannot run past them.
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace mcw {

class ByteWriter {
 public:
  void U8(uint8_t v) { buf_.push_back(v); }
  void U16(uint16_t v) { Fixed(v, 2); }
  void U32(uint32_t v) { Fixed(v, 4); }
  void U64(uint64_t v) { Fixed(v, 8); }
  void F32(float v) { U32(std::bit_cast<uint32_t>(v)); }
  void F64(double v) { U64(std::bit_cast<uint64_t>(v)); }
  void Var(uint64_t v) {
    while (v >= 0x80) {
      buf_.push_back(static_cast<uint8_t>(v | 0x80));
      v >>= 7;
    }
    buf_.push_back(static_cast<uint8_t>(v));
  }
  void SVar(int64_t v) { Var((uint64_t(v) << 1) ^ uint64_t(v >> 63)); }
  void Bytes(const void* p, size_t n) {
    const uint8_t* b = static_cast<const uint8_t*>(p);
    buf_.insert(buf_.end(), b, b + n);
  }
  void Blob(const std::vector<uint8_t>& b) {
    Var(b.size());
    Bytes(b.data(), b.size());
  }
  void Str(const std::string& s) {
    Var(s.size());
    Bytes(s.data(), s.size());
  }
  std::vector<uint8_t>& data() { return buf_; }
  size_t size() const { return buf_.size(); }

 private:
  void Fixed(uint64_t v, int n) {
    for (int i = 0; i < n; ++i) buf_.push_back(static_cast<uint8_t>(v >> (8 * i)));
  }
  std::vector<uint8_t> buf_;
};

class ByteReader {
 public:
  ByteReader(const uint8_t* p, size_t n) : p_(p), end_(p + n) {}
  bool ok() const { return ok_; }
  size_t remaining() const { return size_t(end_ - p_); }
  size_t offset_from(const uint8_t* start) const { return size_t(p_ - start); }
  const uint8_t* position() const { return p_; }

  uint8_t U8() { return static_cast<uint8_t>(Fixed(1)); }
  uint16_t U16() { return static_cast<uint16_t>(Fixed(2)); }
  uint32_t U32() { return static_cast<uint32_t>(Fixed(4)); }
  uint64_t U64() { return Fixed(8); }
  float F32() { return std::bit_cast<float>(U32()); }
  double F64() { return std::bit_cast<double>(U64()); }
  uint64_t Var() {
    uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (p_ >= end_) return Fail();
      const uint8_t b = *p_++;
      // The 10th byte holds bit 63 only: anything above is not a u64.
      if (shift == 63 && (b & 0x7e)) return Fail();
      v |= uint64_t(b & 0x7f) << shift;
      if (!(b & 0x80)) return v;
    }
    return Fail();
  }
  int64_t SVar() {
    const uint64_t u = Var();
    return static_cast<int64_t>((u >> 1) ^ (0 - (u & 1)));
  }
  // A length-prefixed byte range inside the input (no copy).
  bool Blob(const uint8_t** data, size_t* size) {
    const uint64_t n = Var();
    if (!ok_ || n > remaining()) {
      Fail();
      return false;
    }
    *data = p_;
    *size = size_t(n);
    p_ += n;
    return true;
  }
  std::string Str(size_t max_len) {
    const uint64_t n = Var();
    if (!ok_ || n > remaining() || n > max_len) {
      Fail();
      return {};
    }
    std::string s(reinterpret_cast<const char*>(p_), size_t(n));
    p_ += n;
    return s;
  }

 private:
  uint64_t Fixed(int n) {
    if (remaining() < size_t(n)) return Fail();
    uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= uint64_t(p_[i]) << (8 * i);
    p_ += n;
    return v;
  }
  uint64_t Fail() {
    ok_ = false;
    p_ = end_;
    return 0;
  }
  const uint8_t* p_;
  const uint8_t* end_;
  bool ok_ = true;
};

}  // namespace mcw
