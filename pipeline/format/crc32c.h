// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// CRC-32C (Castagnoli), the checksum of every .mcw chunk.
#pragma once

#include <cstddef>
#include <cstdint>

namespace mcw {

// Extends `crc` (start with 0) over `n` bytes.
uint32_t Crc32c(const void* data, size_t n, uint32_t crc = 0);

}  // namespace mcw
