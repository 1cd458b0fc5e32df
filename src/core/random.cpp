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

// Four xoshiro256++ generators stepped together, lane l of word w in s[w][l]: the same integer
// operations per lane as FastRng.
struct LaneState {
  U64x4 s[4];
};

// kLanes outputs per step, out[kLanes * i + l] = the i-th output of lane l (n a multiple of kLanes).
HAPTICLOC_SIMD_CLONES
void fill_bits(LaneState& st, std::uint64_t* out, std::size_t n) {
  U64x4 s0 = st.s[0], s1 = st.s[1], s2 = st.s[2], s3 = st.s[3];
  for (std::size_t i = 0; i < n; i += kLanes) {
    const U64x4 q = s0 + s3;  // rotl(q, 23), written out: a vector-typed helper would change the ABI
    const U64x4 r = ((q << 23) | (q >> 41)) + s0;
    std::memcpy(out + i, &r, sizeof r);
    const U64x4 t = s1 << 17;
    s2 ^= s0;
    s3 ^= s1;
    s1 ^= s2;
    s0 ^= s3;
    s2 ^= t;
    s3 = (s3 << 45) | (s3 >> 19);
  }
  st.s[0] = s0;
  st.s[1] = s1;
  st.s[2] = s2;
  st.s[3] = s3;
}

// Uniforms from bits by exponent tricks (no int-to-float conversion, which AVX2 lacks for 64 bits):
// u1 = 2 - [1, 2) in (0, 1] with 52 bits, the angle [0, 1) * 2 pi with 23 bits.
HAPTICLOC_SIMD_CLONES
void uniforms(const std::uint64_t* bits, std::size_t n, double* u1, float* angle) {
  constexpr float kTurn = static_cast<float>(2.0 * std::numbers::pi);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint64_t m = (bits[i] >> 12) | 0x3FF0000000000000ULL;
    double x;
    std::memcpy(&x, &m, sizeof x);
    u1[i] = 2.0 - x;
    const auto f = static_cast<std::uint32_t>(bits[n + i] >> 41) | 0x3F800000U;
    float y;
    std::memcpy(&y, &f, sizeof y);
    angle[i] = (y - 1.0f) * kTurn;
  }
}

// out = r cos, r sin interleaved.
HAPTICLOC_SIMD_CLONES
void polar(const double* radius, const float* s, const float* c, std::size_t pairs, double* out) {
  for (std::size_t i = 0; i < pairs; ++i) {
    const double r = radius[i];
    out[2 * i] = r * static_cast<double>(c[i]);
    out[2 * i + 1] = r * static_cast<double>(s[i]);
  }
}

}  // namespace

void fill_standard_normal(FastRng& rng, double* out, std::size_t n) {
  // Box-Muller on batches of kBatch pairs: r = sqrt(-2 log u1) in double, the angle in float (23 bits
  // of angle are far finer than any use of the draws), both outputs of a pair used. The uniforms
  // come from four xoshiro256++ lanes seeded from rng (four of its outputs through splitmix64), so
  // the generator vectorizes like the transcendental part (vector_math); rng advances by four draws
  // per call. u1 keeps 52 bits, so the largest radius is sqrt(2 * 52 ln 2) = 8.5 sigma.
  if (n == 0) return;
  constexpr std::size_t kBatch = 64;
  LaneState st;
  for (std::size_t l = 0; l < kLanes; ++l) {
    std::uint64_t z = rng();
    for (std::size_t w = 0; w < 4; ++w) st.s[w][l] = mix64(z += 0x9E3779B97F4A7C15ULL);
  }
  alignas(32) std::uint64_t bits[2 * kBatch];
  alignas(32) double r[kBatch], pair_out[2 * kBatch];
  alignas(32) float a[kBatch], sa[kBatch], ca[kBatch];
  std::size_t done = 0;
  while (done < n) {
    fill_bits(st, bits, 2 * kBatch);
    uniforms(bits, kBatch, r, a);
    log_inplace(r, kBatch);
    // Eigen's sqrt: std::sqrt would keep a scalar errno check (log u1 <= 0, so none is needed).
    Eigen::Map<Eigen::Array<double, kBatch, 1>> radius(r);
    radius = (-2.0 * radius).sqrt();
    sin_cos(a, sa, ca, kBatch);
    const std::size_t take = std::min(2 * kBatch, n - done);
    if (take == 2 * kBatch) {
      polar(r, sa, ca, kBatch, out + done);
    } else {
      polar(r, sa, ca, kBatch, pair_out);
      std::copy_n(pair_out, take, out + done);
    }
    done += take;
  }
}

}  // namespace hapticloc
