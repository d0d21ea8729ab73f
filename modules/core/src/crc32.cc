#include "sweep/core/crc32.h"

#include <array>

namespace sweep {
namespace {

// Eight tables for slicing-by-8: T[0] is the byte-wise table; T[k][i] is the CRC of byte i
// followed by k zero bytes, so eight bytes are folded in with eight lookups and no loop-carried
// dependency between them (about 6x the byte-wise speed).
using Tables = std::array<std::array<std::uint32_t, 256>, 8>;

constexpr Tables MakeTables() {
  Tables t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : (c >> 1);
    t[0][i] = c;
  }
  for (std::uint32_t i = 0; i < 256; ++i) {
    for (int k = 1; k < 8; ++k) t[k][i] = (t[k - 1][i] >> 8) ^ t[0][t[k - 1][i] & 0xFFu];
  }
  return t;
}
constexpr Tables kT = MakeTables();

inline std::uint32_t Load32LittleEndian(const unsigned char* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

}  // namespace

std::uint32_t Crc32(const void* data, std::size_t size, std::uint32_t crc) {
  const auto* p = static_cast<const unsigned char*>(data);
  crc = ~crc;
  while (size >= 8) {
    const std::uint32_t a = Load32LittleEndian(p) ^ crc;
    const std::uint32_t b = Load32LittleEndian(p + 4);
    crc = kT[7][a & 0xFFu] ^ kT[6][(a >> 8) & 0xFFu] ^ kT[5][(a >> 16) & 0xFFu] ^ kT[4][a >> 24] ^
          kT[3][b & 0xFFu] ^ kT[2][(b >> 8) & 0xFFu] ^ kT[1][(b >> 16) & 0xFFu] ^ kT[0][b >> 24];
    p += 8;
    size -= 8;
  }
  while (size-- > 0) crc = kT[0][(crc ^ *p++) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

}  // namespace sweep
