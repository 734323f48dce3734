// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Binary adaptive range coder (carry-propagating, LZMA-style byte output).
//
// Probabilities are 15-bit fixed point (P(bit = 0) = p / 2^15). A BitModel
// mixes a fast-adapting and a slow-adapting estimate, which follows changing
// statistics quickly without losing precision on stationary ones.
//
// Each syntax is written once for both directions, as a template over the
// coder: Code(model, bit) codes `bit` and returns it when encoding (a
// RangeEncoder, or a CostCounter pricing it), and ignores it and returns the
// bit read when decoding (a RangeDecoder); CodeBits likewise for
// equiprobable bits. Inlined, the decoder's unused arguments cost nothing.
//
// The decoder treats its input as hostile: reading past the end yields zero
// bytes and is counted, so a truncated or corrupt stream decodes to garbage
// that the caller rejects (overrun(), then CRCs and range checks), never to
// a crash.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

namespace mcw::entropy {

constexpr int kProbBits = 15;
constexpr uint32_t kProbOne = 1u << kProbBits;
constexpr uint32_t kTopValue = 1u << 24;

// -log2(p / 2^15) in 1/256 bit, for p = index << 5 (1024 entries).
struct CostTable {
  std::array<uint16_t, 1025> cost{};
  CostTable() {
    for (int i = 0; i <= 1024; ++i) {
      double p = std::max(1, i << 5) / double(kProbOne);
      if (p > 1) p = 1;
      cost[i] = static_cast<uint16_t>(std::lround(-std::log2(p) * 256.0));
    }
  }
};
// Built before main, not on first use: a function-local static would put a
// guard check, and a call on its cold path, into every priced bit, and the
// call alone keeps a CostCounter's total out of registers.
inline const CostTable kCosts;
// Cost in 1/256 bit of coding `bit` with P(0) = p0.
inline uint32_t BitCost(uint32_t p0, int bit) {
  const uint32_t p = bit ? kProbOne - p0 : p0;
  return kCosts.cost[p >> 5];
}

struct BitModel {
  uint16_t fast = kProbOne / 2;
  uint16_t slow = kProbOne / 2;
  // Updates so far, saturating at 6: only the first six change the shifts
  // below. Not a char type: stores through one may alias anything, which
  // made the compiler reload and store the coders' state around every update.
  uint16_t count = 0;
  uint32_t p0() const { return (uint32_t(fast) + uint32_t(slow)) >> 1; }
  void Update(int bit) {
    // Shift 1 + count, up to 3 (fast) and 7 (slow): close to counting
    // frequencies while few bits were seen, then exponential forgetting.
    // A model spends all but its first six updates at the final shifts,
    // which are then constants. Both outcomes are computed and one is
    // selected (conditional moves): the bit is close to random, and a branch
    // on it would mispredict.
    if (count < 6) [[unlikely]] {
      Learn(bit);
      return;
    }
    const uint32_t f = fast, s = slow;
    fast = static_cast<uint16_t>(bit ? f - (f >> 3) : f + ((kProbOne - f) >> 3));
    slow = static_cast<uint16_t>(bit ? s - (s >> 7) : s + ((kProbOne - s) >> 7));
  }
  // The first six updates (count < 6).
  void Learn(int bit) {
    const uint32_t sf = count < 2 ? 1u + count : 3u;
    const uint32_t ss = 1u + count;
    ++count;
    const uint32_t f = fast, s = slow;
    fast = static_cast<uint16_t>(bit ? f - (f >> sf) : f + ((kProbOne - f) >> sf));
    slow = static_cast<uint16_t>(bit ? s - (s >> ss) : s + ((kProbOne - s) >> ss));
  }
  uint32_t Cost(int bit) const { return BitCost(p0(), bit); }
};

class RangeEncoder {
 public:
  void Encode(BitModel& m, int bit) {
    const uint32_t bound = (range_ >> kProbBits) * m.p0();
    if (!bit) {
      range_ = bound;
    } else {
      low_ += bound;
      range_ -= bound;
    }
    m.Update(bit);
    while (range_ < kTopValue) {
      range_ <<= 8;
      ShiftLow();
    }
  }
  // Equiprobable bits, most significant first.
  void EncodeBits(uint32_t value, int nbits) {
    for (int i = nbits - 1; i >= 0; --i) {
      range_ >>= 1;
      if ((value >> i) & 1) low_ += range_;
      while (range_ < kTopValue) {
        range_ <<= 8;
        ShiftLow();
      }
    }
  }
  int Code(BitModel& m, int bit) {
    Encode(m, bit);
    return bit;
  }
  uint32_t CodeBits(uint32_t value, int nbits) {
    EncodeBits(value, nbits);
    return value;
  }
  // Ends the stream and returns its bytes.
  std::vector<uint8_t> Finish() {
    for (int i = 0; i < 5; ++i) ShiftLow();
    return std::move(out_);
  }
  size_t bytes_so_far() const { return out_.size() + cache_size_ + 4; }

 private:
  void ShiftLow() {
    if (uint32_t(low_) < 0xFF000000u || (low_ >> 32) != 0) {
      const uint8_t carry = static_cast<uint8_t>(low_ >> 32);
      uint8_t temp = cache_;
      do {
        out_.push_back(static_cast<uint8_t>(temp + carry));
        temp = 0xFF;
      } while (--cache_size_ != 0);
      cache_ = static_cast<uint8_t>(low_ >> 24);
    }
    ++cache_size_;
    low_ = (low_ & 0x00FFFFFFu) << 8;
  }

  uint64_t low_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
  uint8_t cache_ = 0;
  uint64_t cache_size_ = 1;
  std::vector<uint8_t> out_;
};

class RangeDecoder {
 public:
  RangeDecoder(const uint8_t* data, size_t size) : p_(data), end_(data + size) {
    for (int i = 0; i < 5; ++i) code_ = (code_ << 8) | Next();
  }
  int Decode(BitModel& m) {
    const uint32_t bound = (range_ >> kProbBits) * m.p0();
    // Selected rather than branched on (see BitModel::Update).
    const int bit = code_ >= bound ? 1 : 0;
    code_ = bit ? code_ - bound : code_;
    range_ = bit ? range_ - bound : bound;
    m.Update(bit);
    Normalize();
    return bit;
  }
  int Code(BitModel& m, int /*bit*/) { return Decode(m); }
  uint32_t CodeBits(uint32_t /*value*/, int nbits) { return DecodeBits(nbits); }
  uint32_t DecodeBits(int nbits) {
    uint32_t v = 0;
    for (int i = 0; i < nbits; ++i) {
      range_ >>= 1;
      int bit = 0;
      if (code_ >= range_) {
        code_ -= range_;
        bit = 1;
      }
      v = (v << 1) | uint32_t(bit);
      Normalize();
    }
    return v;
  }
  // Bytes read past the end of the input; a valid stream needs none.
  size_t overrun() const { return overrun_; }

 private:
  void Normalize() {
    while (range_ < kTopValue) {
      range_ <<= 8;
      code_ = (code_ << 8) | Next();
    }
  }
  uint32_t Next() {
    if (p_ < end_) return *p_++;
    ++overrun_;
    return 0;
  }
  const uint8_t* p_;
  const uint8_t* end_;
  uint32_t code_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
  size_t overrun_ = 0;
};

// Whether a syntax written over Coder reads a stream (RangeDecoder) rather
// than writing one or pricing it: the syntax then receives its values, and
// checks them (the decoder's input is hostile; the encoder's is valid by
// contract), where the encoder derives what it codes from its input.
template <class Coder>
inline constexpr bool kDecodes = std::is_same_v<Coder, RangeDecoder>;

// Adaptive code for unsigned integers, Elias-gamma shaped: the bit length b
// of v + 1 in unary (one model per position), then the b bits below its top
// bit: the first two adaptive (models per b), the rest equiprobable.
class UIntModel {
 public:
  static constexpr int kMaxBits = 32;
  // Encodes v (returning it) or decodes a value (v ignored).
  template <class Coder>
  uint32_t Code(Coder& rc, uint32_t v) {
    const uint64_t w_in = uint64_t(v) + 1;
    const int b_in = 63 - __builtin_clzll(w_in);  // 0 .. 32
    int b = 0;
    while (b < kMaxBits && rc.Code(prefix_[b], b < b_in)) ++b;
    uint64_t w = 1;
    for (int i = b - 1, k = 0; i >= 0; --i, ++k) {
      const int in = int((w_in >> i) & 1);
      const int bit = k < 2 ? rc.Code(suffix_[b][k == 0 ? 0 : 1 + int(w & 1)], in)
                            : int(rc.CodeBits(uint32_t(in), 1));
      w = (w << 1) | uint64_t(bit);
    }
    return static_cast<uint32_t>(w - 1);
  }
  template <class Coder>
  void Encode(Coder& rc, uint32_t v) {
    Code(rc, v);
  }
  uint32_t Decode(RangeDecoder& rd) { return Code(rd, 0); }
  // Cost in 1/256 bit, without changing the models.
  uint32_t Cost(uint32_t v) const {
    const uint64_t w = uint64_t(v) + 1;
    const int b = 63 - __builtin_clzll(w);
    uint32_t c = 0;
    for (int i = 0; i < b; ++i) c += prefix_[i].Cost(1);
    if (b < kMaxBits) c += prefix_[b].Cost(0);
    uint64_t acc = 1;
    for (int i = b - 1, k = 0; i >= 0; --i, ++k) {
      const int bit = int((w >> i) & 1);
      c += k < 2 ? suffix_[b][k == 0 ? 0 : 1 + int(acc & 1)].Cost(bit) : 256;
      acc = (acc << 1) | uint64_t(bit);
    }
    return c;
  }

 private:
  BitModel prefix_[kMaxBits + 1];
  BitModel suffix_[kMaxBits + 1][3];
};

// Signed integers: zero flag, sign, magnitude - 1.
class SIntModel {
 public:
  // Encodes v (returning it) or decodes a value (v ignored).
  template <class Coder>
  int32_t Code(Coder& rc, int32_t v) {
    if (!rc.Code(zero_, v != 0)) return 0;
    const bool neg = rc.Code(sign_, v < 0);
    const uint32_t m = mag_.Code(rc, (v < 0 ? 0u - uint32_t(v) : uint32_t(v)) - 1) + 1u;
    return static_cast<int32_t>(neg ? 0u - m : m);
  }
  template <class Coder>
  void Encode(Coder& rc, int32_t v) {
    Code(rc, v);
  }
  int32_t Decode(RangeDecoder& rd) { return Code(rd, 0); }

 private:
  BitModel zero_, sign_;
  UIntModel mag_;
};

}  // namespace mcw::entropy

namespace mcw::entropy {

// Counts what a RangeEncoder would spend (1/256 bit), updating the same
// models: lets the encoder price a choice exactly without writing it.
class CostCounter {
 public:
  void Encode(BitModel& m, int bit) {
    cost_ += m.Cost(bit);
    m.Update(bit);
  }
  void EncodeBits(uint32_t, int nbits) { cost_ += 256u * uint32_t(nbits); }
  int Code(BitModel& m, int bit) {
    Encode(m, bit);
    return bit;
  }
  uint32_t CodeBits(uint32_t value, int nbits) {
    EncodeBits(value, nbits);
    return value;
  }
  uint64_t cost() const { return cost_; }  // 1/256 bit
  double bits() const { return cost_ / 256.0; }

 private:
  uint64_t cost_ = 0;
};

}  // namespace mcw::entropy
