#pragma once
// The filter's random engine: xoshiro256++ (Blackman & Vigna), seeded through splitmix64. It is a
// UniformRandomBitGenerator, so std distributions accept it, and it is ~4x faster than mt19937_64
// with a 32-byte state, so one stream per block of particles is cheap. Streams are derived from
// (seed, stream id) by hashing, which is what makes threaded filter steps reproducible for any
// thread count: a block's numbers depend on its index, never on the thread that runs it.
#include <cstddef>
#include <cstdint>
#include <limits>

namespace hapticloc {

/// splitmix64 finalizer: a bijective 64-bit mix (seeding, stream derivation).
constexpr std::uint64_t mix64(std::uint64_t z) {
  z += 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

class FastRng {
 public:
  using result_type = std::uint64_t;
  explicit FastRng(std::uint64_t seed = 1) { seed_with(seed); }
  /// The stream `stream` of `seed`: independent-looking sequences for any pair.
  FastRng(std::uint64_t seed, std::uint64_t stream) { seed_with(mix64(seed) ^ mix64(stream * 0xD1B54A32D192ED03ULL + 1)); }

  void seed_with(std::uint64_t seed) {
    std::uint64_t z = seed;
    for (auto& w : s_) {
      z += 0x9E3779B97F4A7C15ULL;
      w = mix64(z);
    }
  }
  static constexpr result_type min() { return 0; }
  static constexpr result_type max() { return std::numeric_limits<result_type>::max(); }
  result_type operator()() {
    const std::uint64_t r = rotl(s_[0] + s_[3], 23) + s_[0];
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return r;
  }
  /// Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>((*this)() >> 11) * 0x1.0p-53; }
  /// Uniform in (0, 1]: safe under a log.
  double uniform_open0() { return (static_cast<double>((*this)() >> 11) + 1.0) * 0x1.0p-53; }

 private:
  static constexpr std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4]{};
};

/// Standard normal draws in batches (Box-Muller, vectorized exp/log/sin/cos) from eight xoshiro256++
/// lanes seeded by eight outputs of an rng. A stream drawn in pieces gives the same numbers as in
/// one piece when every piece but the last is a multiple of kBatch draws: a caller can draw into a
/// small buffer that stays in L1 instead of one as long as its states.
class NormalStream {
 public:
  static constexpr std::size_t kBatch = 128;  ///< draws per batch; a shorter last piece drops the rest
  explicit NormalStream(FastRng& rng);
  void fill(double* out, std::size_t n);

 private:
  alignas(32) std::uint64_t s_[2][4][4];  ///< group, word, lane
};

/// n standard normal draws into out: NormalStream(rng).fill(out, n).
void fill_standard_normal(FastRng& rng, double* out, std::size_t n);

}  // namespace hapticloc
