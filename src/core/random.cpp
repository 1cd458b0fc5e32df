#include "hapticloc/core/random.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <Eigen/Core>
#include <numbers>

#include "hapticloc/core/simd.hpp"
#include "hapticloc/core/vector_math.hpp"

namespace hapticloc {

namespace {

constexpr std::size_t kLanes = 4;
// Four 64-bit lanes (GCC/Clang vector extension): one AVX2 register, two SSE2 ones.
using U64x4 = std::uint64_t __attribute__((vector_size(32)));

// Eight xoshiro256++ generators stepped together, as two groups of four lanes (one AVX2 register
// each) whose updates interleave: one group's chain of dependent integer operations would leave the
// vector units idle. Lane l of group g, word w is s[g][w][l]: the same operations per lane as FastRng.
struct LaneState {
  U64x4 s[2][4];
};

// Inlined into fill_bits, so it is compiled for each of fill_bits' targets.
[[gnu::always_inline]] inline void advance(U64x4& s0, U64x4& s1, U64x4& s2, U64x4& s3, U64x4& r) {
  const U64x4 q = s0 + s3;  // rotl(q, 23), written out: a vector-typed helper would change the ABI
  r = ((q << 23) | (q >> 41)) + s0;
  const U64x4 t = s1 << 17;
  s2 ^= s0;
  s3 ^= s1;
  s1 ^= s2;
  s0 ^= s3;
  s2 ^= t;
  s3 = (s3 << 45) | (s3 >> 19);
}

// 2 kLanes outputs per step, out[2 kLanes i + kLanes g + l] = the i-th output of lane l of group g
// (n a multiple of 2 kLanes).
HAPTICLOC_SIMD_CLONES_WIDE
void fill_bits(LaneState& st, std::uint64_t* out, std::size_t n) {
  U64x4 a0 = st.s[0][0], a1 = st.s[0][1], a2 = st.s[0][2], a3 = st.s[0][3];
  U64x4 b0 = st.s[1][0], b1 = st.s[1][1], b2 = st.s[1][2], b3 = st.s[1][3];
  for (std::size_t i = 0; i < n; i += 2 * kLanes) {
    U64x4 ra, rb;
    advance(a0, a1, a2, a3, ra);
    advance(b0, b1, b2, b3, rb);
    std::memcpy(out + i, &ra, sizeof ra);
    std::memcpy(out + i + kLanes, &rb, sizeof rb);
  }
  st.s[0][0] = a0, st.s[0][1] = a1, st.s[0][2] = a2, st.s[0][3] = a3;
  st.s[1][0] = b0, st.s[1][1] = b1, st.s[1][2] = b2, st.s[1][3] = b3;
}

// One 64-bit draw per Box-Muller pair: the high 31 bits give u1 = (k + 1/2) 2^-31 in [2^-32, 1]
// (never 0, so the log is finite), the low word's top 24 bits the angle k 2^-24 * 2 pi. Both
// conversions are from 32-bit integers, which AVX2 has (64-bit ones it lacks).
HAPTICLOC_SIMD_CLONES_WIDE
void uniforms(const std::uint64_t* bits, std::size_t n, float* u1, float* angle) {
  constexpr float kTurn = static_cast<float>(2.0 * std::numbers::pi) * 0x1.0p-24f;
  for (std::size_t i = 0; i < n; ++i) {
    const auto hi = static_cast<std::int32_t>(bits[i] >> 33);
    const auto lo = static_cast<std::int32_t>((bits[i] & 0xFFFFFFFFULL) >> 8);
    u1[i] = (static_cast<float>(hi) + 0.5f) * 0x1.0p-31f;
    angle[i] = static_cast<float>(lo) * kTurn;
  }
}

// out = r cos, r sin interleaved, widened to double.
HAPTICLOC_SIMD_CLONES_WIDE
void polar(const float* radius, const float* s, const float* c, std::size_t pairs, double* out) {
  for (std::size_t i = 0; i < pairs; ++i) {
    out[2 * i] = static_cast<double>(radius[i] * c[i]);
    out[2 * i + 1] = static_cast<double>(radius[i] * s[i]);
  }
}

}  // namespace

NormalStream::NormalStream(FastRng& rng) {
  for (std::size_t g = 0; g < 2; ++g)
    for (std::size_t l = 0; l < kLanes; ++l) {
      std::uint64_t z = rng();
      for (std::size_t w = 0; w < 4; ++w) s_[g][w][l] = mix64(z += 0x9E3779B97F4A7C15ULL);
    }
}

void NormalStream::fill(double* out, std::size_t n) {
  // Box-Muller on batches of kPairs pairs, in float (8 lanes where the CPU has AVX2), both outputs of
  // a pair used. Float suffices: a draw is exact to ~1e-7 of itself, far below any use of it (the
  // process noise is a fraction of the map's extent), and u1 >= 2^-32 caps the radius at
  // sqrt(2 * 32 ln 2) = 6.66 sigma, beyond which a pair falls with probability exp(-22.2) = 2e-10.
  // The bits come from the eight lanes, so the generator vectorizes like the transcendental part
  // (vector_math).
  if (n == 0) return;
  // Where at least kWide draws remain they are made kWide at a time (the same draws: draw 2i and
  // 2i + 1 come from the i-th 64-bit output whatever the batch), so the six calls per batch are
  // paid a quarter as often on long pieces; a short piece (75 particles) still costs one kBatch.
  constexpr std::size_t kPairs = kBatch / 2, kWide = 4 * kBatch, kWidePairs = kWide / 2;
  static_assert(sizeof(LaneState) == sizeof s_);
  LaneState st;
  std::memcpy(&st, s_, sizeof st);
  alignas(64) std::uint64_t bits[kWidePairs];
  alignas(64) double pair_out[kBatch];
  alignas(64) float r[kWidePairs], a[kWidePairs], sa[kWidePairs], ca[kWidePairs];
  std::size_t done = 0;
  while (done < n) {
    const std::size_t pairs = n - done >= kWide ? kWidePairs : kPairs, draws = 2 * pairs;
    fill_bits(st, bits, pairs);
    uniforms(bits, pairs, r, a);
    log_inplace(r, pairs);
    Eigen::Map<Eigen::ArrayXf> radius(r, static_cast<Eigen::Index>(pairs));
    radius = (-2.0f * radius).sqrt();  // Eigen's sqrt: no scalar errno check (log u1 <= 0)
    sin_cos(a, sa, ca, pairs);
    const std::size_t take = std::min(draws, n - done);
    if (take == draws) {
      polar(r, sa, ca, pairs, out + done);
    } else {
      polar(r, sa, ca, pairs, pair_out);
      std::copy_n(pair_out, take, out + done);
    }
    done += take;
  }
  std::memcpy(s_, &st, sizeof st);
}

void fill_standard_normal(FastRng& rng, double* out, std::size_t n) {
  if (n == 0) return;  // rng untouched, as before
  NormalStream(rng).fill(out, n);
}

}  // namespace hapticloc
