#pragma once
// Private to the scanner: the counter-seeded random streams behind its noise, vibration and
// odometry. splitmix64 (Steele, Lea, Flood 2014) is tiny, fast to seed and good enough for
// simulation noise; seeding a fresh stream from (seed, stream, index) is what makes every
// frame reproducible on its own.

#include <cstdint>
#include <limits>

namespace fovea::sensor::detail {

/// splitmix64 finaliser: a bijective 64-bit mix.
constexpr std::uint64_t mix64(std::uint64_t z) noexcept {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// Random streams of one seed, kept apart by purpose.
enum class Stream : std::uint64_t { frame_noise = 1, vibration = 2, odometry = 3 };

/// Seed of stream `stream`, item `index` (frame number, increment number) of `seed`.
constexpr std::uint64_t derive_seed(std::uint64_t seed, Stream stream,
                                    std::uint64_t index) noexcept {
  constexpr std::uint64_t kGolden = 0x9e3779b97f4a7c15ULL;
  const std::uint64_t s = mix64(seed + kGolden * static_cast<std::uint64_t>(stream));
  return mix64(s ^ mix64(index + kGolden));
}

/// splitmix64 as a UniformRandomBitGenerator, for the <random> distributions.
class SplitMix64 {
 public:
  using result_type = std::uint64_t;
  explicit constexpr SplitMix64(std::uint64_t seed) noexcept : state_(seed) {}
  static constexpr result_type min() noexcept { return 0; }
  static constexpr result_type max() noexcept { return std::numeric_limits<result_type>::max(); }
  constexpr result_type operator()() noexcept {
    state_ += 0x9e3779b97f4a7c15ULL;
    return mix64(state_);
  }

 private:
  std::uint64_t state_;
};

/// Uniform in [0, 1) from the top 53 bits (exactly representable, never 1).
inline double unit_uniform(SplitMix64& rng) noexcept {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

}  // namespace fovea::sensor::detail
