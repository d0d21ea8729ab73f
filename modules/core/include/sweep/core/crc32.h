#pragma once
// CRC-32 (IEEE 802.3, reflected, poly 0xEDB88320), as zlib's crc32(): chunk integrity.

#include <cstddef>
#include <cstdint>

namespace sweep {

/// Continues a CRC over `size` bytes; start with crc = 0.
std::uint32_t Crc32(const void* data, std::size_t size, std::uint32_t crc = 0);

}  // namespace sweep
