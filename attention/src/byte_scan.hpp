#pragma once
// Scanning byte planes eight bytes at a time (labels, masks), shared by the labeller and the
// background model. Private to the attention module.

#include <bit>
#include <cstdint>
#include <cstring>

namespace fovea::attention::detail {

inline constexpr bool kLittleEndian = std::endian::native == std::endian::little;
inline constexpr std::uint64_t kOnes = 0x0101010101010101ull;
inline constexpr std::uint64_t kHighs = 0x8080808080808080ull;

inline std::uint64_t load8(const std::uint8_t* p) noexcept {
  std::uint64_t w;
  std::memcpy(&w, p, sizeof w);
  return w;
}

// (w - 0x01..) & ~w & 0x80.. flags the zero bytes of w; its lowest flag is exactly the first
// zero byte (a borrow only runs upwards from a zero byte), higher flags may be false.
inline std::uint64_t zero_byte_flags(std::uint64_t w) noexcept { return (w - kOnes) & ~w & kHighs; }

// First x' >= x with p[x'] == a or p[x'] == b, or n. On a little-endian machine the lowest flag
// of the two words' flags lies in the first byte that matches either.
inline int next_either(const std::uint8_t* p, int x, int n, std::uint8_t a,
                       std::uint8_t b) noexcept {
  if constexpr (kLittleEndian) {
    const std::uint64_t wa = kOnes * a, wb = kOnes * b;
    for (; x + 8 <= n; x += 8) {
      const std::uint64_t w = load8(p + x);
      const std::uint64_t flags = zero_byte_flags(w ^ wa) | zero_byte_flags(w ^ wb);
      if (flags != 0) return x + std::countr_zero(flags) / 8;
    }
  }
  while (x < n && p[x] != a && p[x] != b) ++x;
  return x;
}

}  // namespace fovea::attention::detail
