// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Byte order helpers for file formats (PC2 is little-endian, MDD big-endian).
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>

namespace mcw {

inline uint32_t ByteSwap32(uint32_t v) {
  return (v >> 24) | ((v >> 8) & 0xff00u) | ((v << 8) & 0xff0000u) | (v << 24);
}

inline uint32_t LoadLE32(const void* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  if constexpr (std::endian::native == std::endian::big) v = ByteSwap32(v);
  return v;
}
inline uint32_t LoadBE32(const void* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  if constexpr (std::endian::native == std::endian::little) v = ByteSwap32(v);
  return v;
}
inline void StoreLE32(void* p, uint32_t v) {
  if constexpr (std::endian::native == std::endian::big) v = ByteSwap32(v);
  std::memcpy(p, &v, 4);
}
inline void StoreBE32(void* p, uint32_t v) {
  if constexpr (std::endian::native == std::endian::little) v = ByteSwap32(v);
  std::memcpy(p, &v, 4);
}
inline float LoadLEFloat(const void* p) { return std::bit_cast<float>(LoadLE32(p)); }
inline float LoadBEFloat(const void* p) { return std::bit_cast<float>(LoadBE32(p)); }
inline void StoreLEFloat(void* p, float f) { StoreLE32(p, std::bit_cast<uint32_t>(f)); }
inline void StoreBEFloat(void* p, float f) { StoreBE32(p, std::bit_cast<uint32_t>(f)); }

}  // namespace mcw
