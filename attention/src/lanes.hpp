#pragma once
// Helpers for the attention module's per-pixel loops that GCC vectorises. Private to the
// module.

#include <bit>
#include <cstdint>

namespace fovea::attention::detail {

// Branch-free select: c ? a : b. A ternary on computed floats becomes a branch, and GCC 12
// will not if-convert correlated branches in a loop; the bitwise blend is what the SIMD code
// does anyway.
inline float select(bool c, float a, float b) noexcept {
  const std::uint32_t m = 0u - static_cast<std::uint32_t>(c);
  return std::bit_cast<float>((std::bit_cast<std::uint32_t>(a) & m) |
                              (std::bit_cast<std::uint32_t>(b) & ~m));
}

}  // namespace fovea::attention::detail
