#include "hapticloc/models/lattice_kernel_mixture.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>

#include "hapticloc/core/error.hpp"
#include "hapticloc/core/simd.hpp"
#include "hapticloc/core/vector_math.hpp"

namespace hapticloc {

namespace {
constexpr double kNegInf = -std::numeric_limits<double>::infinity();
constexpr double kInf = std::numeric_limits<double>::infinity();
// Relative psi below exp(-kPsiFloor) is clamped there (compute_block): a pair adds at most
// exp(-kPsiFloor) of its block's best pair too much (the bound in the header).
constexpr double kPsiFloor = 450.0;
// Blocks whose best pair's scaled |z - z_i|^2 is at most kCommonRange store psi relative to the
// shared reference kCommonRef (compute_block), so sums across them need no rescaling: values span
// exp(200) down to exp(200 - 400 - kPsiFloor) times a window's weights (>= exp(-36) up to 6 cutoff
// sigmas), normal doubles.
constexpr float kCommonRange = 400.0f;
constexpr double kCommonRef = 200.0;
// exp(-x) past this is subnormal (slow) or zero: a block rescaled by it adds < 1e-260 of the node's
// best block, nothing at double precision.
constexpr double kMaxExponent = 600.0;
// Sums below this (relative to den) lost their precision to underflow: log_space_value.
constexpr double kUnderflow = 1e-280;
// |z~| beyond this overflows float squares: the measurement takes the exact path.
constexpr double kMaxScaled = 1e15;
// log_space_value's terms are clamped at exp(-kLogSpaceFloor) of the best: a normal double.
constexpr double kLogSpaceFloor = 700.0;
// Spans of at least this many nodes take the x-blur with lanes over x (the engine's dense box); shorter
// ones, as the sparse path's runs, the per-node dot.
constexpr long kMinCorrelateSpan = 32;

// dz2 of the pairs of `tiles` consecutive tiles (LatticeKernelMixture::kTile pairs each, channel by
// channel: zt[(t d + c) kTile + i], padded with +inf): dz2[t kTile + i] = sum_c (zq[c] - zt[..])^2.
// Returns the smallest (the block's best pair; padding's +inf never is). The tiles are read in order,
// one stream, and the lanes run over pairs: P tiles' accumulators stay in registers across the
// channels (GCC vector types; P chains of multiply-adds in flight). Each pair's terms are added in
// channel order (bit for bit the same values for any P and lane width; FMA where the target has it).
template <class V, int P>
[[gnu::always_inline]] inline std::size_t squared_distance_tiles(const float* zt, const float* zq, std::size_t d,
                                                                 std::size_t tiles, float* dz2, V& lo) {
  constexpr std::size_t kTile = LatticeKernelMixture::kTile, kLanes = sizeof(V) / sizeof(float);
  constexpr int kPerTile = static_cast<int>(kTile / kLanes), kN = P * kPerTile;  // vectors per tile, in flight
  std::size_t t = 0;
  for (; t + P <= tiles; t += P) {
    V a[kN] = {};
    const float* col = zt + t * d * kTile;
    for (std::size_t c = 0; c < d; ++c, col += kTile) {
      const float q = zq[c];
#pragma GCC unroll 16
      for (int k = 0; k < kN; ++k) {
        V v;
        std::memcpy(&v, col + static_cast<std::size_t>(k / kPerTile) * d * kTile + static_cast<std::size_t>(k % kPerTile) * kLanes,
                    sizeof v);
        v = q - v;  // the scalar broadcast to every lane
        a[k] += v * v;
      }
    }
#pragma GCC unroll 16
    for (int k = 0; k < kN; ++k) {
      std::memcpy(dz2 + t * kTile + static_cast<std::size_t>(k) * kLanes, &a[k], sizeof a[k]);
      lo = lo < a[k] ? lo : a[k];
    }
  }
  return t;
}

template <class V, int P>
[[gnu::always_inline]] inline float squared_distances_lanes(const float* zt, const float* zq, std::size_t d,
                                                            std::size_t tiles, float* dz2) {
  constexpr std::size_t kLanes = sizeof(V) / sizeof(float);
  constexpr float kBig = std::numeric_limits<float>::infinity();
  V lo;  // the smallest so far, per lane
  for (std::size_t k = 0; k < kLanes; ++k) lo[k] = kBig;
  const std::size_t done = squared_distance_tiles<V, P>(zt, zq, d, tiles, dz2, lo);
  if (done < tiles) {
    constexpr std::size_t kTile = LatticeKernelMixture::kTile;
    squared_distance_tiles<V, 1>(zt + done * d * kTile, zq, d, tiles - done, dz2 + done * kTile, lo);
  }
  float m = kBig;
  for (std::size_t k = 0; k < kLanes; ++k) m = std::min(m, lo[k]);
  return m;
}

typedef float v8f __attribute__((vector_size(32)));
typedef float v16f __attribute__((vector_size(64)));
#if HAPTICLOC_HAS_SIMD_CLONES
// GCC function multiversioning with a body per target: AVX-512's 16 lanes where the CPU has them.
[[gnu::target("arch=x86-64-v4")]] HAPTICLOC_ALIGN_LOOPS float squared_distances(const float* zt, const float* zq,
                                                                                std::size_t d, std::size_t tiles,
                                                                                float* dz2) {
  return squared_distances_lanes<v16f, 4>(zt, zq, d, tiles, dz2);
}
[[gnu::target("arch=x86-64-v3")]] HAPTICLOC_ALIGN_LOOPS float squared_distances(const float* zt, const float* zq,
                                                                                std::size_t d, std::size_t tiles,
                                                                                float* dz2) {
  return squared_distances_lanes<v8f, 2>(zt, zq, d, tiles, dz2);
}
[[gnu::target("default")]]
#endif
HAPTICLOC_ALIGN_LOOPS float squared_distances(const float* zt, const float* zq, std::size_t d, std::size_t tiles,
                                             float* dz2) {
  return squared_distances_lanes<v8f, 2>(zt, zq, d, tiles, dz2);
}

typedef double v4d __attribute__((vector_size(32)));  // one AVX2 register (two SSE2 ones in the baseline clone)

// sum_i a[i] b[i], the x-blur of one window row, in a fixed order: lane k of four sums the terms
// i = k mod 4 of the whole quads, the rest go to lane 0, then the lanes are added 0, 1, 2, 3 (the
// order GCC's vectorized loop had). dot4's sums are this, bit for bit.
HAPTICLOC_SIMD_CLONES
double dot(const double* a, const double* b, long n) {
  v4d acc = {};
  long i = 0;
  for (; i + 4 <= n; i += 4) {
    v4d x, y;
    std::memcpy(&x, a + i, sizeof x);
    std::memcpy(&y, b + i, sizeof y);
    acc += x * y;
  }
  double l0 = acc[0];
  for (; i < n; ++i) l0 += a[i] * b[i];
  double r = 0.0;
  r += l0;
  r += acc[1];
  r += acc[2];
  r += acc[3];
  return r;
}

// dot(a, b[k], n) into out[k] for k < 4: four rows' chains interleaved, so each waits on its own
// multiply-adds only a quarter of the time (a single dot is one latency-bound chain per lane).
HAPTICLOC_SIMD_CLONES
void dot4(const double* a, const double* const* b, long n, double* out) {
  v4d c0 = {}, c1 = {}, c2 = {}, c3 = {};  // named, not an array: GCC keeps them in registers
  long i = 0;
  for (; i + 4 <= n; i += 4) {
    v4d x, y0, y1, y2, y3;
    std::memcpy(&x, a + i, sizeof x);
    std::memcpy(&y0, b[0] + i, sizeof y0);
    std::memcpy(&y1, b[1] + i, sizeof y1);
    std::memcpy(&y2, b[2] + i, sizeof y2);
    std::memcpy(&y3, b[3] + i, sizeof y3);
    c0 += x * y0;
    c1 += x * y1;
    c2 += x * y2;
    c3 += x * y3;
  }
  const v4d* c[4] = {&c0, &c1, &c2, &c3};
  for (int k = 0; k < 4; ++k) {
    double l0 = (*c[k])[0];
    for (long t = i; t < n; ++t) l0 += a[t] * b[k][t];
    double r = 0.0;
    r += l0;
    r += (*c[k])[1];
    r += (*c[k])[2];
    r += (*c[k])[3];
    out[k] = r;
  }
}

// Chunks of N vectors V from x0 on (lanes over x, the N accumulators in registers across the rows:
// N chains of adds in flight); returns where they end. The weight is broadcast as a scalar operand.
template <class V, int N>
[[gnu::always_inline]] inline std::size_t accumulate_chunks(const double* rb, std::size_t stride, const double* w,
                                                            long rows, double* acc, std::size_t x0, std::size_t len) {
  constexpr std::size_t kLanes = sizeof(V) / sizeof(double), kChunk = N * kLanes;
  for (; x0 + kChunk <= len; x0 += kChunk) {
    V a[N];
    const double* p = rb + x0;
#pragma GCC unroll 16
    for (int k = 0; k < N; ++k) {
      V v;
      std::memcpy(&v, p + k * kLanes, sizeof v);
      a[k] = w[0] * v;
    }
    p += stride;
    for (long r = 1; r < rows; ++r, p += stride) {
      const double wr = w[r];
#pragma GCC unroll 16
      for (int k = 0; k < N; ++k) {
        V v;
        std::memcpy(&v, p + k * kLanes, sizeof v);
        a[k] += wr * v;
      }
    }
#pragma GCC unroll 16
    for (int k = 0; k < N; ++k) std::memcpy(acc + x0 + k * kLanes, &a[k], sizeof a[k]);
  }
  return x0;
}

[[gnu::always_inline]] inline void accumulate_tail(const double* rb, std::size_t stride, const double* w, long rows,
                                                   double* acc, std::size_t x0, std::size_t len) {
  for (std::size_t x = x0; x < len; ++x) acc[x] = w[0] * rb[x];
  for (long r = 1; r < rows; ++r) {
    const double wr = w[r];
    const double* p = rb + static_cast<std::size_t>(r) * stride;
    for (std::size_t x = x0; x < len; ++x) acc[x] += wr * p[x];
  }
}

typedef double v4d_acc __attribute__((vector_size(32)));  // one AVX2 register (two SSE2 ones in the baseline)
typedef double v8d_acc __attribute__((vector_size(64)));  // one AVX-512 register

// acc[x] = sum over r < rows of w[r] rb[r * stride + x], for x < len, each x's terms in order r = 0,
// 1, ...: with stride = the lattice's row length, the y-blur of a run of nodes (the same sums, bit
// for bit, as a pass per window row); with stride 1, the x-blurs of a run whose windows lie inside
// the row (rb: the cell of the first node's window start), in another order than dot's lanes
// (rounding only). A chunk of x stays in registers across the terms. The first term is assigned, not
// added to a cleared acc: the same value (0 + t = t for the terms here, products of weights and sums
// of psi, >= +0), without the clearing pass. Lanes run over x, never across rows, so every target
// gives the same values bit for bit: no FMA (contraction off on AVX-512, whose FMA comes with it),
// AVX-512's 8 lanes (2x the multiply-adds per cycle of AVX2 on this machine's Zen 5) or AVX2's 4.
template <class V, int N>
struct Chunks {
  using type = V;
  static constexpr int value = N;
};
// The whole of accumulate_rows: chunks of each vector type in turn, then the scalar tail.
template <class... V>
[[gnu::always_inline]] inline void accumulate_all(const double* rb, std::size_t stride, const double* w, long rows,
                                                  double* acc, std::size_t len) {
  if (rows < 1) {
    std::fill_n(acc, len, 0.0);
    return;
  }
  std::size_t x0 = 0;
  ((x0 = accumulate_chunks<typename V::type, V::value>(rb, stride, w, rows, acc, x0, len)), ...);
  accumulate_tail(rb, stride, w, rows, acc, x0, len);
}

#if HAPTICLOC_HAS_SIMD_CLONES
[[gnu::target("arch=x86-64-v4"), gnu::optimize("fp-contract=off")]] void accumulate_rows(
    const double* rb, std::size_t stride, const double* w, long rows, double* acc, std::size_t len) {
  accumulate_all<Chunks<v8d_acc, 8>, Chunks<v8d_acc, 2>, Chunks<v4d_acc, 1>>(rb, stride, w, rows, acc, len);
}
[[gnu::target("avx2")]] void accumulate_rows(const double* rb, std::size_t stride, const double* w, long rows,
                                             double* acc, std::size_t len) {
  accumulate_all<Chunks<v4d_acc, 4>>(rb, stride, w, rows, acc, len);
}
[[gnu::target("default")]]
#endif
void accumulate_rows(const double* rb, std::size_t stride, const double* w, long rows, double* acc, std::size_t len) {
  accumulate_all<Chunks<v4d_acc, 4>>(rb, stride, w, rows, acc, len);
}

// The y-blurs of R node rows at once over one block row's window rows: acc[j][x] = sum over r < rows
// of w[j][r] rp[r][x], each x's terms in order r = 0, 1, ... and the first assigned, as
// accumulate_rows. w[j] is zero at the rows outside output j's window (padded weights): 0 v = +0 for
// the finite v >= 0 here, and +0 + t = t, t + 0 = t, so each sum is accumulate_rows' over output j's
// own rows, bit for bit, while each window row is loaded once for the R outputs, not R times (the
// y-blur reads its rows from L2: its loads, not its multiply-adds, bound it). The rows are pointers:
// row_band leaves out the rows whose x-blurs are all +0 (the same sums, for the same reason).
template <class V, int N, int R>
[[gnu::always_inline]] inline std::size_t band_chunks(const double* const* rp, const double* const* w, long rows,
                                                      double* const* acc, std::size_t x0, std::size_t len) {
  constexpr std::size_t kLanes = sizeof(V) / sizeof(double), kChunk = N * kLanes;
  for (; x0 + kChunk <= len; x0 += kChunk) {
    V a[R][N];
    {
      const double* p = rp[0] + x0;
      V v[N];
#pragma GCC unroll 16
      for (int k = 0; k < N; ++k) std::memcpy(&v[k], p + k * kLanes, sizeof v[k]);
#pragma GCC unroll 16
      for (int j = 0; j < R; ++j)
#pragma GCC unroll 16
        for (int k = 0; k < N; ++k) a[j][k] = w[j][0] * v[k];
    }
    for (long r = 1; r < rows; ++r) {
      const double* p = rp[r] + x0;
      V v[N];
#pragma GCC unroll 16
      for (int k = 0; k < N; ++k) std::memcpy(&v[k], p + k * kLanes, sizeof v[k]);
#pragma GCC unroll 16
      for (int j = 0; j < R; ++j) {
        const double wr = w[j][r];
#pragma GCC unroll 16
        for (int k = 0; k < N; ++k) a[j][k] += wr * v[k];
      }
    }
#pragma GCC unroll 16
    for (int j = 0; j < R; ++j)
#pragma GCC unroll 16
      for (int k = 0; k < N; ++k) std::memcpy(acc[j] + x0 + k * kLanes, &a[j][k], sizeof a[j][k]);
  }
  return x0;
}

template <class V, int N, int R>
[[gnu::always_inline]] inline void band_all(const double* const* rp, const double* const* w, long rows,
                                            double* const* acc, std::size_t len) {
  std::size_t x0 = band_chunks<V, N, R>(rp, w, rows, acc, 0, len);
  x0 = band_chunks<v4d_acc, 1, R>(rp, w, rows, acc, x0, len);
  for (int j = 0; j < R; ++j) {  // the scalar tail, in the same order
    for (std::size_t x = x0; x < len; ++x) acc[j][x] = w[j][0] * rp[0][x];
    for (long r = 1; r < rows; ++r)
      for (std::size_t x = x0; x < len; ++x) acc[j][x] += w[j][r] * rp[r][x];
  }
}

template <class V, int N>
[[gnu::always_inline]] inline void band_outputs(const double* const* rp, const double* const* w, long rows,
                                                double* const* acc, int outputs, std::size_t len) {
  if (rows < 1) {  // every row left out: each sum is +0
    for (int j = 0; j < outputs; ++j) std::fill_n(acc[j], len, 0.0);
    return;
  }
  switch (outputs) {
    case 4: band_all<V, N, 4>(rp, w, rows, acc, len); break;
    case 3: band_all<V, N, 3>(rp, w, rows, acc, len); break;
    case 2: band_all<V, N, 2>(rp, w, rows, acc, len); break;
    default: band_all<V, 4 * N, 1>(rp, w, rows, acc, len); break;  // one row: more chains in flight
  }
}

#if HAPTICLOC_HAS_SIMD_CLONES
[[gnu::target("arch=x86-64-v4"), gnu::optimize("fp-contract=off")]] void accumulate_band(
    const double* const* rp, const double* const* w, long rows, double* const* acc, int outputs, std::size_t len) {
  band_outputs<v8d_acc, 2>(rp, w, rows, acc, outputs, len);
}
[[gnu::target("avx2")]] void accumulate_band(const double* const* rp, const double* const* w, long rows,
                                             double* const* acc, int outputs, std::size_t len) {
  band_outputs<v4d_acc, 2>(rp, w, rows, acc, outputs, len);
}
[[gnu::target("default")]]
#endif
void accumulate_band(const double* const* rp, const double* const* w, long rows, double* const* acc, int outputs,
                     std::size_t len) {
  band_outputs<v4d_acc, 2>(rp, w, rows, acc, outputs, len);
}

// run_values' values from its sums: out[x] = log_norm - ref[x] + out[x] - log_den[x] (out: log num;
// -inf where not finite) at each node with den > 0 and num > kUnderflow den, the others left for
// their fallbacks; returns true if there is one. On four lanes (GCC vector types), the same
// operations in the same order as the scalar tail.
HAPTICLOC_SIMD_CLONES_NO_FMA
bool finish_values(const double* den, const double* log_den, const double* num, const double* ref, double log_norm,
                   double* out, std::size_t len) {
  typedef double v4 __attribute__((vector_size(32)));
  typedef long m4 __attribute__((vector_size(32)));
  constexpr std::size_t kLanes = 4;
  const v4 ln = {log_norm, log_norm, log_norm, log_norm}, zero = {0.0, 0.0, 0.0, 0.0};
  const v4 under = {kUnderflow, kUnderflow, kUnderflow, kUnderflow}, ninf = {kNegInf, kNegInf, kNegInf, kNegInf};
  m4 other = {0, 0, 0, 0};
  std::size_t x = 0;
  for (; x + kLanes <= len; x += kLanes) {
    v4 d, ld, n, r, o;
    std::memcpy(&d, den + x, sizeof d);
    std::memcpy(&ld, log_den + x, sizeof ld);
    std::memcpy(&n, num + x, sizeof n);
    std::memcpy(&r, ref + x, sizeof r);
    std::memcpy(&o, out + x, sizeof o);
    const m4 ok = (d > zero) & (n > under * d);
    const v4 v = ln - r + o - ld;
    const v4 w = ok ? ((v - v) == zero ? v : ninf) : o;
    std::memcpy(out + x, &w, sizeof w);
    other |= ~ok;
  }
  bool any = (other[0] | other[1] | other[2] | other[3]) != 0;
  for (; x < len; ++x) {
    if (!(den[x] > 0.0) || !(num[x] > kUnderflow * den[x])) {
      any = true;
      continue;
    }
    const double v = log_norm - ref[x] + out[x] - log_den[x];
    out[x] = std::isfinite(v) ? v : kNegInf;
  }
  return any;
}

// run_values' common case: each node's <= 3 block rows (r_b: their references, a_b: their y-blurs)
// either store psi against the shared reference `ref` or are empty (+inf), and one is not. Then a
// node's sum is its shared block rows' y-blurs added in order (the general loop's rescaling by
// exp(0) = 1 is exact and an empty block row adds +0), bit for bit the general loop's. Writes the
// sums, and each sum or 1 where a fallback will replace it (as run_values' `out`); returns false if
// some node is not that case (then nothing written is used).
HAPTICLOC_SIMD_CLONES_NO_FMA
bool shared_reference_sums(const double* r0, const double* r1, const double* r2, const double* a0, const double* a1,
                           const double* a2, double ref, const double* den, double* sum, double* out,
                           std::size_t len) {
  // Four lanes as GCC vector types with selects: the short-circuit form below kept GCC's clones
  // scalar and branchy (its loop was 10 % of a 100,000-particle Eq. 9 step). The same operations
  // per node in the same order, so the same values bit for bit; the tail takes the scalar form.
  typedef double v4 __attribute__((vector_size(32)));
  typedef long m4 __attribute__((vector_size(32)));
  constexpr std::size_t kLanes = 4;
  const v4 vref = {ref, ref, ref, ref}, inf = {kInf, kInf, kInf, kInf}, zero = {0.0, 0.0, 0.0, 0.0};
  const v4 one = {1.0, 1.0, 1.0, 1.0}, under = {kUnderflow, kUnderflow, kUnderflow, kUnderflow};
  m4 bad = {0, 0, 0, 0};
  std::size_t x = 0;
  for (; x + kLanes <= len; x += kLanes) {
    v4 q0, q1, q2, b0, b1, b2, dn;
    std::memcpy(&q0, r0 + x, sizeof q0);
    std::memcpy(&q1, r1 + x, sizeof q1);
    std::memcpy(&q2, r2 + x, sizeof q2);
    std::memcpy(&b0, a0 + x, sizeof b0);
    std::memcpy(&b1, a1 + x, sizeof b1);
    std::memcpy(&b2, a2 + x, sizeof b2);
    std::memcpy(&dn, den + x, sizeof dn);
    const m4 c0 = q0 == vref, c1 = q1 == vref, c2 = q2 == vref;
    const m4 ok = (c0 | (q0 == inf)) & (c1 | (q1 == inf)) & (c2 | (q2 == inf)) & (c0 | c1 | c2);
    v4 v = zero;
    v += c0 ? b0 : zero;
    v += c1 ? b1 : zero;
    v += c2 ? b2 : zero;
    const v4 o = ((dn > zero) & (v > under * dn)) ? v : one;
    std::memcpy(sum + x, &v, sizeof v);
    std::memcpy(out + x, &o, sizeof o);
    bad |= ~ok;
  }
  long other = bad[0] | bad[1] | bad[2] | bad[3];
  for (; x < len; ++x) {
    const bool c0 = r0[x] == ref, c1 = r1[x] == ref, c2 = r2[x] == ref;
    const bool ok = (c0 || r0[x] == kInf) && (c1 || r1[x] == kInf) && (c2 || r2[x] == kInf) && (c0 || c1 || c2);
    double v = 0.0;
    v += c0 ? a0[x] : 0.0;
    v += c1 ? a1[x] : 0.0;
    v += c2 ? a2[x] : 0.0;
    sum[x] = v;
    out[x] = den[x] > 0.0 && v > kUnderflow * den[x] ? v : 1.0;
    other |= ok ? 0 : 1;
  }
  return other == 0;
}

// t[j] = max((ref - dz2[j]) / 8, -kPsiFloor / 8): relative_psi's exponents, on AVX2 lanes where the
// CPU has them (the library is built for baseline x86-64: SSE2 otherwise).
HAPTICLOC_SIMD_CLONES_NO_FMA
void psi_exponents(const float* dz2, float ref, float* t, std::size_t n) {
  typedef float v8 __attribute__((vector_size(32)));
  constexpr float kFloor = static_cast<float>(-kPsiFloor / 8.0);
  const v8 r = {ref, ref, ref, ref, ref, ref, ref, ref}, lo = {kFloor, kFloor, kFloor, kFloor, kFloor, kFloor, kFloor, kFloor};
  std::size_t j = 0;
  for (; j + 8 <= n; j += 8) {
    v8 v;
    std::memcpy(&v, dz2 + j, sizeof v);
    v = (r - v) * 0.125f;
    v = v > lo ? v : lo;
    std::memcpy(t + j, &v, sizeof v);
  }
  for (; j < n; ++j) t[j] = std::max((ref - dz2[j]) * 0.125f, kFloor);
}

// psi[j] = t[j]^8 in double (three squarings).
HAPTICLOC_SIMD_CLONES_NO_FMA
void eighth_powers(const float* t, double* psi, std::size_t n) {
  for (std::size_t j = 0; j < n; ++j) {
    double v = static_cast<double>(t[j]);
    v *= v;
    v *= v;
    psi[j] = v * v;
  }
}

// psi[j] <- exp(max(ref - dz2[j], -kPsiFloor)): psi / exp(-ref), as exp(t / 8)^8, the exp on 8 float
// lanes (normal floats down to t = -696; a float exp(t) would floor at 87 nats), the squarings in
// double. Relative error ~8 float ulps. dz2 is kept for log_space_value; `tmp` and `psi` hold len values.
void relative_psi(const float* dz2, float* tmp, double* psi, std::size_t len, float ref) {
  psi_exponents(dz2, ref, tmp, len);
  exp_inplace(tmp, len);
  eighth_powers(tmp, psi, len);
}

// The least of the references bref[bl .. bh] (the blocks that a node's window meets in one block row).
inline double least_ref(const double* bref, long bl, long bh) {
  double ref = bref[bl];
  for (long bx = bl + 1; bx <= bh; ++bx) ref = std::min(ref, bref[bx]);
  return ref;
}

// cell[nd[i]] = (psi[i] + psi[m + i] + ... + psi[(L - 1) m + i]) * scale for i < m: one group's m
// runs of L pairs, stored pair-major (pair k of run i at k m + i), so the runs sum on lanes across
// runs, each in its own pair order from its first term: the same sums as one run at a time.
HAPTICLOC_SIMD_CLONES_NO_FMA
void group_sums(const std::uint32_t* nd, std::size_t m, std::size_t L, const double* psi, double scale, double* cell) {
  typedef double v4 __attribute__((vector_size(32)));
  constexpr std::size_t kLanes = 4;
  std::size_t i = 0;
  for (; i + 2 * kLanes <= m; i += 2 * kLanes) {  // two chains in flight
    v4 a, c;
    std::memcpy(&a, psi + i, sizeof a);
    std::memcpy(&c, psi + i + kLanes, sizeof c);
    for (std::size_t k = 1; k < L; ++k) {
      v4 u, w;
      std::memcpy(&u, psi + k * m + i, sizeof u);
      std::memcpy(&w, psi + k * m + i + kLanes, sizeof w);
      a += u;
      c += w;
    }
    a *= scale;
    c *= scale;
    for (std::size_t l = 0; l < kLanes; ++l) {
      cell[nd[i + l]] = a[l];
      cell[nd[i + kLanes + l]] = c[l];
    }
  }
  for (; i < m; ++i) {
    double run = psi[i];
    for (std::size_t k = 1; k < L; ++k) run += psi[k * m + i];
    cell[nd[i]] = run * scale;
  }
}
}  // namespace

LatticeKernelMixture::LatticeKernelMixture(ExactKernelMixture exact, StateLattice lattice, long max_half_window)
    : exact_(std::move(exact)), lattice_(lattice) {
  if (!lattice_.valid()) throw ConfigError("lazy mixture: invalid lattice");
  const double h = lattice_.spacing;
  const double half = std::ceil(exact_.radius() / h);
  if (!(half <= static_cast<double>(std::min(max_half_window, kMaxRows))))
    throw ConfigError("lazy mixture: the lattice spacing " + std::to_string(h) + " is too fine for the kernel radius " +
                      std::to_string(exact_.radius()) + " (window half-width " + std::to_string(half) + " > " +
                      std::to_string(std::min(max_half_window, kMaxRows)) + " nodes)");
  half_ = std::max(1L, static_cast<long>(half));
  block_ = half_ + 1;
  nbx_ = (lattice_.nx + block_ - 1) / block_;
  nby_ = (lattice_.ny + block_ - 1) / block_;
  const double inv2sx = 0.5 / exact_.params().sigma_x;
  weights_.resize(static_cast<std::size_t>(2 * half_ + 1));
  log_weights_.resize(static_cast<std::size_t>(half_ + 1));
  for (long k = -half_; k <= half_; ++k) {
    const double d = static_cast<double>(k) * h;
    weights_[static_cast<std::size_t>(k + half_)] = std::exp(-d * d * inv2sx);
    if (k >= 0) log_weights_[static_cast<std::size_t>(k)] = -d * d * inv2sx;
  }
  // row_band's weights: zeros past both ends of the window, kBand each.
  band_weights_.assign(weights_.size() + 2 * kBand, 0.0);
  std::copy(weights_.begin(), weights_.end(), band_weights_.begin() + kBand);

  // Round every pair to its node; sort the pairs by (block, node).
  const StateMatrix& X = exact_.map().states();
  const std::size_t n = exact_.size();
  std::vector<std::uint32_t> node(n), block(n), order(n);
  std::vector<double> count(lattice_.nodes(), 0.0);
  for (std::size_t m = 0; m < n; ++m) {
    const auto r = static_cast<Eigen::Index>(exact_.row(m));
    const double gi = std::round(X(r, 0) / h) - static_cast<double>(lattice_.ix0);
    const double gj = std::round(X(r, 1) / h) - static_cast<double>(lattice_.iy0);
    if (!(gi >= 0.0 && gj >= 0.0 && gi < static_cast<double>(lattice_.nx) && gj < static_cast<double>(lattice_.ny)))
      throw ConfigError("lazy mixture: the lattice does not cover the training states");
    const auto i = static_cast<long>(gi), j = static_cast<long>(gj);
    node[m] = static_cast<std::uint32_t>(lattice_.index(i, j));
    block[m] = static_cast<std::uint32_t>((j / block_) * nbx_ + i / block_);
    count[node[m]] += 1.0;
  }
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return block[a] != block[b] ? block[a] < block[b] : (node[a] != node[b] ? node[a] < node[b] : a < b);
  });
  block_start_.assign(static_cast<std::size_t>(nbx_ * nby_) + 1, 0);
  for (std::size_t m = 0; m < n; ++m) ++block_start_[block[m] + 1];
  std::partial_sum(block_start_.begin(), block_start_.end(), block_start_.begin());
  // A node's window meets at most 3 x 3 blocks: the most pairs log_space_value can visit.
  for (long by = 0; by < nby_; ++by)
    for (long bx = 0; bx < nbx_; ++bx) {
      std::size_t pairs = 0;
      for (long y = std::max(0L, by - 1); y <= std::min(nby_ - 1, by + 1); ++y)
        for (long x = std::max(0L, bx - 1); x <= std::min(nbx_ - 1, bx + 1); ++x) {
          const auto b = static_cast<std::size_t>(y * nbx_ + x);
          pairs += block_start_[b + 1] - block_start_[b];
        }
      max_window_pairs_ = std::max(max_window_pairs_, pairs);
      const auto b = static_cast<std::size_t>(by * nbx_ + bx);
      max_block_pairs_ = std::max<std::size_t>(max_block_pairs_, block_start_[b + 1] - block_start_[b]);
    }
  pair_node_.resize(n);
  pair_member_.resize(n);
  pair_x_.resize(n);
  pair_y_.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    pair_node_[j] = node[order[j]];
    pair_member_[j] = order[j];
    pair_x_[j] = pair_node_[j] % static_cast<std::uint32_t>(lattice_.nx);
    pair_y_[j] = pair_node_[j] / static_cast<std::uint32_t>(lattice_.nx);
  }
  // Each lattice row's extent of cells holding pairs (empty: first nx, last -1). Maps scanned by
  // swipes leave most rows empty (89 % of window rows on a 6 x 6 in corpus, 35 % on the simulator's).
  row_first_.assign(static_cast<std::size_t>(lattice_.ny), lattice_.nx);
  row_last_.assign(static_cast<std::size_t>(lattice_.ny), -1);
  for (std::size_t j = 0; j < n; ++j) {
    const auto y = static_cast<std::size_t>(pair_y_[j]);
    const auto x = static_cast<long>(pair_x_[j]);
    row_first_[y] = std::min(row_first_[y], x);
    row_last_[y] = std::max(row_last_[y], x);
  }

  // Per block, its nodes' runs of pairs (pairs are sorted by node) grouped by length, the lengths in
  // increasing order and each group's nodes in node order; the measurement table holds each group's
  // pairs pair-major (pair_slot_), so that compute_block sums a group's runs on lanes.
  block_group_.assign(block_start_.size(), 0);
  pair_slot_.resize(n);
  for (std::size_t b = 0; b + 1 < block_start_.size(); ++b) {
    std::vector<std::pair<std::uint32_t, std::uint32_t>> runs;  // (length, first pair from the block's)
    for (std::uint32_t j = block_start_[b]; j < block_start_[b + 1];) {
      std::uint32_t e = j + 1;
      while (e < block_start_[b + 1] && pair_node_[e] == pair_node_[j]) ++e;
      runs.emplace_back(e - j, j - block_start_[b]);
      j = e;
    }
    std::sort(runs.begin(), runs.end());  // by length, then by first pair (node order: pairs are sorted by node)
    std::uint32_t slot = 0;  // the next group's first slot in the block
    for (std::size_t k = 0; k < runs.size();) {
      const std::uint32_t L = runs[k].first;
      std::size_t e = k;
      while (e < runs.size() && runs[e].first == L) ++e;
      const auto m = static_cast<std::uint32_t>(e - k);
      group_first_.push_back(static_cast<std::uint32_t>(run_node_.size()));
      group_len_.push_back(L);
      group_base_.push_back(slot);
      for (std::uint32_t i = 0; i < m; ++i) {  // run i's pair q at slot + q m + i
        const std::uint32_t first = block_start_[b] + runs[k + i].second;
        run_node_.push_back(pair_node_[first]);
        for (std::uint32_t q = 0; q < L; ++q) pair_slot_[first + q] = slot + q * m + i;
      }
      slot += L * m;
      k = e;
    }
    block_group_[b + 1] = static_cast<std::uint32_t>(group_len_.size());
  }
  group_first_.push_back(static_cast<std::uint32_t>(run_node_.size()));

  // Measurements, centred per channel and scaled so that psi = exp(-|zq - zt|^2), channel-major.
  const std::size_t d = exact_.dim();
  const MeasurementMatrix& Z = exact_.measurements();
  scale_ = 1.0 / std::sqrt(2.0 * exact_.params().sigma_t);
  mean_.assign(d, 0.0);
  for (std::size_t c = 0; c < d; ++c) mean_[c] = Z.col(static_cast<Eigen::Index>(c)).mean();
  auto pair_zt = [&](std::size_t j, std::size_t c) {  // pair j (block order), channel c, as a float
    return static_cast<float>((Z(pair_member_[j], static_cast<Eigen::Index>(c)) - mean_[c]) * scale_);
  };
  // Per block, its pairs in tiles of kTile, each tile channel by channel, the last one padded with
  // +inf (its dz2 never the best): compute_block reads a block as one stream.
  tile_start_.assign(block_start_.size(), 0);
  for (std::size_t b = 0; b + 1 < block_start_.size(); ++b)
    tile_start_[b + 1] = tile_start_[b] + static_cast<std::uint32_t>((block_start_[b + 1] - block_start_[b] + kTile - 1) / kTile);
  zt_.assign(static_cast<std::size_t>(tile_start_.back()) * d * kTile, std::numeric_limits<float>::infinity());
  for (std::size_t b = 0; b + 1 < block_start_.size(); ++b)
    for (std::size_t j = block_start_[b]; j < block_start_[b + 1]; ++j) {
      const std::size_t i = pair_slot_[j], t = tile_start_[b] + i / kTile;
      for (std::size_t c = 0; c < d; ++c) zt_[(t * d + c) * kTile + i % kTile] = pair_zt(j, c);
    }

  // Bounding balls (bounds_at_cells) around the mean of the pairs' zt (the float values, as dz2 sees
  // them) per bound cell: a square of ~(H + 1) / 4 nodes (a cell's windows meet ~9 x 9), small enough
  // that a feature's spread of measurements stays in the balls near it (on a 64-channel corpus, balls
  // of (H + 1) / 2 culled a third fewer states). Coarser where the lattice has more than one cell per
  // 4 pairs: the balls (d doubles each) stay below half the table's memory. The radius rounded up
  // against double rounding.
  bound_cell_ = std::max(1L, (block_ + 3) / 4);
  const long max_cells = std::max<long>(1, static_cast<long>(n / 4));
  for (;; ++bound_cell_) {
    nbcx_ = (lattice_.nx + bound_cell_ - 1) / bound_cell_;
    nbcy_ = (lattice_.ny + bound_cell_ - 1) / bound_cell_;
    if (nbcx_ * nbcy_ <= max_cells) break;
  }
  const std::size_t ncell = static_cast<std::size_t>(nbcx_ * nbcy_);
  std::vector<double> sum(ncell * d, 0.0);
  std::vector<std::uint32_t> members(ncell, 0);
  // Pair j's channel c, as the tiles hold it (summed in block order, not the tiles').
  auto zt_of = [&](std::size_t j, std::size_t c) { return static_cast<double>(pair_zt(j, c)); };
  auto cell_of = [&](std::size_t j) {
    return static_cast<std::size_t>((pair_y_[j] / bound_cell_) * nbcx_ + pair_x_[j] / bound_cell_);
  };
  const std::size_t nblocks = block_start_.size() - 1;
  for (std::size_t b = 0; b < nblocks; ++b)
    for (std::size_t j = block_start_[b]; j < block_start_[b + 1]; ++j) {
      const std::size_t k = cell_of(j);
      ++members[k];
      for (std::size_t c = 0; c < d; ++c) sum[k * d + c] += zt_of(j, c);
    }
  bound_center_.assign(ncell * d, 0.0);
  bound_radius_.assign(ncell, -1.0);  // < 0: no pair
  for (std::size_t k = 0; k < ncell; ++k)
    if (members[k] > 0)
      for (std::size_t c = 0; c < d; ++c) bound_center_[k * d + c] = sum[k * d + c] / static_cast<double>(members[k]);
  for (std::size_t b = 0; b < nblocks; ++b)
    for (std::size_t j = block_start_[b]; j < block_start_[b + 1]; ++j) {
      const std::size_t k = cell_of(j);
      double e2 = 0.0;
      for (std::size_t c = 0; c < d; ++c) {
        const double e = zt_of(j, c) - bound_center_[k * d + c];
        e2 += e * e;
      }
      bound_radius_[k] = std::max(bound_radius_[k], std::sqrt(e2) * (1.0 + 1e-12));
    }

  // den: the separable blur of the counts (x, then y), at every node.
  const long nx = lattice_.nx, ny = lattice_.ny;
  std::vector<double> rows(lattice_.nodes(), 0.0);
  for (long y = 0; y < ny; ++y)
    for (long xn = 0; xn < nx; ++xn) {
      double acc = 0.0;
      for (long x = std::max(0L, xn - half_); x <= std::min(nx - 1, xn + half_); ++x)
        acc += weights_[static_cast<std::size_t>(x - xn + half_)] * count[lattice_.index(x, y)];
      rows[lattice_.index(xn, y)] = acc;
    }
  den_.assign(lattice_.nodes(), 0.0);
  for (long yn = 0; yn < ny; ++yn)
    for (long y = std::max(0L, yn - half_); y <= std::min(ny - 1, yn + half_); ++y) {
      const double w = weights_[static_cast<std::size_t>(y - yn + half_)];
      for (long xn = 0; xn < nx; ++xn) den_[lattice_.index(xn, yn)] += w * rows[lattice_.index(xn, y)];
    }
  log_den_.resize(den_.size());
  for (std::size_t c = 0; c < den_.size(); ++c) log_den_[c] = den_[c] > 0.0 ? std::log(den_[c]) : kNegInf;

  // The den-0 nodes' fallback pairs (fallback_value), if the table stays within its budget and the
  // map's index finds them (a subset's search is a pass over its pairs per node: 0.6 s of the on-off
  // model's construction on the simulator's bump, for nodes it rarely evaluates).
  const std::size_t empty = static_cast<std::size_t>(std::count_if(den_.begin(), den_.end(), [](double v) { return !(v > 0.0); }));
  const std::size_t k = exact_.params().fallback_k;
  if (exact_.whole_map() && empty > 0 && empty <= kMaxFallbackEntries / k) {
    ExactKernelMixture::Scratch es = exact_.make_scratch();
    std::vector<std::uint32_t> members;
    fallback_start_.assign(den_.size() + 1, 0);
    fallback_members_.reserve(empty * k);
    bool same_size = true;  // every list fallback_size_ long: node u's normalizer at a / fallback_size_
    for (long yn = 0; yn < ny; ++yn)
      for (long xn = 0; xn < nx; ++xn) {
        const std::size_t u = lattice_.index(xn, yn);
        if (!(den_[u] > 0.0) && exact_.fallback_members(lattice_.node(xn, yn), members, es) && !members.empty()) {
          fallback_members_.insert(fallback_members_.end(), members.begin(), members.end());
          if (fallback_size_ == 0) fallback_size_ = members.size();
          same_size = same_size && members.size() == fallback_size_;
          fallback_log_phi_.push_back(exact_.log_phi_sum(lattice_.node(xn, yn), members, es));
        }
        fallback_start_[u + 1] = static_cast<std::uint32_t>(fallback_members_.size());
      }
    if (!same_size) fallback_log_phi_.clear();
  }
}

double LatticeKernelMixture::fallback_value(long xn, long yn, Scratch& s) const {
  const Point2 x = lattice_.node(xn, yn);
  if (!fallback_start_.empty()) {
    const std::size_t u = lattice_.index(xn, yn), a = fallback_start_[u], b = fallback_start_[u + 1];
    const std::span<const std::uint32_t> members(fallback_members_.data() + a, b - a);
    if (b > a && !fallback_log_phi_.empty())
      return exact_.log_density_over(x, s.z, members, fallback_log_phi_[a / fallback_size_], s.exact);
    if (b > a) return exact_.log_density_over(x, s.z, members, s.exact);
  }
  return exact_.log_density(x, s.z, s.exact);
}

double LatticeKernelMixture::rounding_bound() const {
  const double h = lattice_.spacing, r = exact_.radius();
  return (r * h / std::sqrt(2.0) + 0.25 * h * h) / exact_.params().sigma_x;
}

LatticeKernelMixture::Scratch LatticeKernelMixture::make_scratch() const {
  Scratch s;
  s.owner = this;
  s.exact = exact_.make_scratch();
  s.zq.resize(exact_.dim());
  s.dz2.resize(static_cast<std::size_t>(tile_start_.back()) * kTile);
  s.psi.resize(max_block_pairs_);
  s.psi_tmp.resize(max_block_pairs_);
  s.log_terms.resize(max_window_pairs_);
  s.cell_psi.assign(lattice_.nodes(), 0.0);
  s.block_ref.assign(static_cast<std::size_t>(nbx_ * nby_), kInf);
  s.block_stamp.assign(static_cast<std::size_t>(nbx_ * nby_), 0);
  s.row_blur.assign(lattice_.nodes(), 0.0);
  s.col_blur.assign(lattice_.nodes(), 0.0);
  s.col_stamp.assign(lattice_.nodes(), 0);
  s.col_ref.assign(static_cast<std::size_t>(nby_ * lattice_.nx), kInf);
  s.run_acc.assign(kBand * 3 * static_cast<std::size_t>(lattice_.nx), 0.0);
  s.run_num.assign(static_cast<std::size_t>(lattice_.nx), 0.0);
  s.run_ref.assign(static_cast<std::size_t>(lattice_.nx), 0.0);
  s.row_stamp.assign(lattice_.nodes(), 0);
  s.span_lo.assign(static_cast<std::size_t>(lattice_.ny), 0);
  s.span_hi.assign(static_cast<std::size_t>(lattice_.ny), 0);
  s.span_epoch.assign(static_cast<std::size_t>(lattice_.ny), 0);
  s.col_lo.assign(static_cast<std::size_t>(lattice_.nx), 0);
  s.col_hi.assign(static_cast<std::size_t>(lattice_.nx), -1);
  s.col_epoch.assign(static_cast<std::size_t>(lattice_.nx), 0);
  s.bound_lb.assign(static_cast<std::size_t>(nbcx_ * nbcy_), 0.0);
  s.lb_stamp.assign(static_cast<std::size_t>(nbcx_ * nbcy_), 0);
  return s;
}

void LatticeKernelMixture::prepare(const double* z, Scratch& s) const {
  // compute_block writes only the cells that hold this mixture's pairs: another mixture's scratch
  // would keep its cells' sums.
  if (s.owner != this) throw ConfigError("lazy mixture: a scratch made by another mixture's make_scratch");
  s.z = z;
  s.exact_only = false;
  for (std::size_t c = 0; c < exact_.dim(); ++c) {
    const double q = (z[c] - mean_[c]) * scale_;
    if (!(std::abs(q) < kMaxScaled)) s.exact_only = true;
    s.zq[c] = static_cast<float>(q);
  }
  if (++s.epoch == 0) {  // wrapped: clear the stamps once every 2^32 calls
    std::fill(s.block_stamp.begin(), s.block_stamp.end(), 0u);
    std::fill(s.row_stamp.begin(), s.row_stamp.end(), 0u);
    std::fill(s.col_stamp.begin(), s.col_stamp.end(), 0u);
    std::fill(s.span_epoch.begin(), s.span_epoch.end(), 0u);
    std::fill(s.col_epoch.begin(), s.col_epoch.end(), 0u);
    std::fill(s.lb_stamp.begin(), s.lb_stamp.end(), 0u);
    s.epoch = 1;
  }
}

HAPTICLOC_ALIGN_LOOPS void LatticeKernelMixture::compute_block(std::size_t b, Scratch& s) const {
  s.block_stamp[b] = s.epoch;
  const std::uint32_t j0 = block_start_[b], j1 = block_start_[b + 1];
  // Only the cells that hold pairs are written: the others stay at make_scratch's zeros (the pairs'
  // cells are fixed by the map), so nothing is cleared per call.
  if (j0 == j1) {
    s.block_ref[b] = kInf;
    return;
  }
  const std::size_t d = exact_.dim(), len = j1 - j0;
  const std::size_t t0 = tile_start_[b];
  float* dz2 = s.dz2.data() + t0 * kTile;
  double* psi = s.psi.data();  // this block's only: the cell sums below are all that keeps them
  const float ref = squared_distances(zt_.data() + t0 * d * kTile, s.zq.data(), d, tile_start_[b + 1] - t0, dz2);
  // A block whose best pair has psi >= exp(-kCommonRange) stores psi / exp(-kCommonRef) (one
  // multiply per pair), so rows and nodes whose blocks all do sum without a rescaling exp. Others
  // keep their best pair as reference (psi spans ~1000 nats). The choice depends on the block and
  // the measurement only, never on which nodes were asked for: values do not depend on the batch.
  const bool common = ref <= kCommonRange;
  const double scale = common ? std::exp(kCommonRef - static_cast<double>(ref)) : 1.0;
  s.block_ref[b] = common ? kCommonRef : static_cast<double>(ref);
  // psi / exp(-ref), in (0, 1], floored at exp(-kPsiFloor): a pair below counts at the floor (the
  // header bounds the bias). The floor keeps exp's results out of the subnormal range, which the
  // FPU handles ~100x slower.
  relative_psi(dz2, s.psi_tmp.data(), psi, len, ref);
  // Each node's run summed in a register, in pair order, then stored once: by groups of one run
  // length, so the loops' trip counts are fixed within a group (a branch per pair on where a run ends
  // mispredicted once per node: pair counts per node vary), a group's runs side by side on lanes.
  // The same sums as 0 + psi_a + psi_b ...
  for (std::uint32_t g = block_group_[b]; g < block_group_[b + 1]; ++g) {
    const std::size_t m = group_first_[g + 1] - group_first_[g];
    group_sums(run_node_.data() + group_first_[g], m, group_len_[g], psi + group_base_[g], scale, s.cell_psi.data());
  }
}

double LatticeKernelMixture::window_dot(long y, long xn, long lo, long hi, const Scratch& s) const {
  if (row_empty(y, lo, hi)) return 0.0;  // the dot's value there: +0
  return dot(weights_.data() + (lo - xn + half_), s.cell_psi.data() + lattice_.index(lo, y), hi - lo + 1);
}

bool LatticeKernelMixture::span_blocks(long by, long lo, long hi, Scratch& s) const {
  // The blocks of block row `by` that the window columns lo .. hi meet, made sure of; whether all of
  // them store psi against kCommonRef or are empty.
  bool shared = true;
  for (long bx = lo / block_; bx <= hi / block_; ++bx) {
    const auto b = static_cast<std::size_t>(by * nbx_ + bx);
    if (s.block_stamp[b] != s.epoch) compute_block(b, s);
    shared = shared && (s.block_ref[b] == kCommonRef || s.block_ref[b] == kInf);
  }
  return shared;
}

void LatticeKernelMixture::span_refs(long by, long xa, long len, Scratch& s) const {
  // col_ref at the columns xa .. xa + len - 1 of block row `by` (its blocks made sure of): per
  // stretch of columns whose windows [l, h] meet the same blocks, filled at once.
  const double* bref = s.block_ref.data() + by * nbx_;
  const long nx = lattice_.nx;
  for (long xn = xa; xn < xa + len;) {
    const long bl = std::max(0L, xn - half_) / block_, bh = std::min(nx - 1, xn + half_) / block_;
    // The next column whose window starts in the next block, or ends there (h not clipped at nx - 1).
    long e = std::min(xa + len, (bl + 1) * block_ + half_);
    if (xn + half_ < nx - 1) e = std::min(e, (bh + 1) * block_ - half_);
    std::fill_n(s.col_ref.data() + col_key(xn, by), e - xn, least_ref(bref, bl, bh));
    xn = e;
  }
}

void LatticeKernelMixture::row_span(long y, long xa, long len, bool refs_known, Scratch& s) const {
  // column_blur at (xa .. xa + len - 1, y), the blocks that the span's windows meet made sure of
  // once. Where all of them store psi against kCommonRef or are empty (the common case) each x-blur is
  // column_blur's shared dot without its per-node block lookups: the same values, bit for bit.
  // `refs_known`: the span's references in y's block row are written this call already.
  const long lo = std::max(0L, xa - half_), hi = std::min(lattice_.nx - 1, xa + len - 1 + half_);
  const long by = y / block_;
  const bool shared = span_blocks(by, lo, hi, s);
  const std::size_t key0 = lattice_.index(xa, y);
  // A long shared span: the x-blurs of its nodes whose windows lie inside the row in one pass with
  // lanes over x (accumulate_rows with stride 1); the nodes near the row's ends below, as before.
  long va = xa, vb = xa;  // [va, vb): computed that way
  if (shared && len >= kMinCorrelateSpan) {
    va = std::max(xa, half_);
    vb = std::max(va, std::min(xa + len, lattice_.nx - half_));
    // Only the nodes whose windows meet the row's cells holding pairs: the others' sums are +0
    // (each node's sum is its own lanes', so the range does not change a value).
    const long ea = std::clamp(row_first_[static_cast<std::size_t>(y)] - half_, va, vb);
    const long eb = std::clamp(row_last_[static_cast<std::size_t>(y)] + half_ + 1, ea, vb);
    double* blur = s.row_blur.data() + lattice_.index(va, y);
    std::fill(blur, blur + (ea - va), 0.0);
    std::fill(blur + (eb - va), blur + (vb - va), 0.0);
    if (eb > ea)
      accumulate_rows(s.cell_psi.data() + lattice_.index(ea - half_, y), 1, weights_.data(), 2 * half_ + 1,
                      blur + (ea - va), static_cast<std::size_t>(eb - ea));
  }
  if (!shared) {
    for (long x = 0; x < len; ++x)
      if (s.row_stamp[key0 + static_cast<std::size_t>(x)] != s.epoch) column_rows(xa + x, y, y, false, s);
    return;
  }
  const double* bref = s.block_ref.data() + by * nbx_;
  // The blurred nodes keep their lanes' sums, with their stamps and references (a node's, as
  // column_blur: the least of its window's blocks', kCommonRef if one holds pairs, else +inf and its
  // x-blur 0).
  std::fill_n(s.row_stamp.data() + key0 + static_cast<std::size_t>(va - xa), vb - va, s.epoch);
  if (!refs_known) span_refs(by, va, vb - va, s);
  // The others (all of a short span; a long one's nodes near the row's ends) one by one, their x-blurs
  // dots. Node xn's window [l, h] and its block columns [bl, bh] followed as xn steps right (no
  // division per node): l grows once xn > H, h while xn + H < nx.
  auto one_by_one = [&](long from, long to) {
    if (from >= to) return;
    long l = std::max(0L, from - half_), h = std::min(lattice_.nx - 1, from + half_);
    long bl = l / block_, lr = l % block_, bh = h / block_, hr = h % block_;
    for (long xn = from; xn < to; ++xn) {
      if (xn > from) {
        if (xn - half_ > 0) {
          ++l;
          if (++lr == block_) lr = 0, ++bl;
        }
        if (xn + half_ < lattice_.nx) {
          ++h;
          if (++hr == block_) hr = 0, ++bh;
        }
      }
      const std::size_t key = key0 + static_cast<std::size_t>(xn - xa);
      if (s.row_stamp[key] == s.epoch) continue;
      const double ref = least_ref(bref, bl, bh);
      s.row_stamp[key] = s.epoch;
      s.row_blur[key] = ref == kCommonRef ? window_dot(y, xn, l, h, s) : 0.0;
      s.col_ref[col_key(xn, by)] = ref;
    }
  };
  one_by_one(xa, va);
  one_by_one(vb, xa + len);
}

void LatticeKernelMixture::column_blur(long xn, long ylo, long yhi, Scratch& s) const {
  // A scattered node's x-blurs (col_blur): column_rows for the rows of [ylo, yhi] outside the column's
  // known range (the windows of a column's scattered nodes overlap but for one or two rows): their
  // stamps need no checking. The known range stays one interval: the union where they overlap or
  // touch, else the longer one.
  const auto c = static_cast<std::size_t>(xn);
  long& lo = s.col_lo[c];
  long& hi = s.col_hi[c];
  if (s.col_epoch[c] == s.epoch && ylo <= hi + 1 && yhi + 1 >= lo) {
    if (ylo < lo) column_rows(xn, ylo, lo - 1, true, s);
    if (yhi > hi) column_rows(xn, hi + 1, yhi, true, s);
    lo = std::min(lo, ylo);
    hi = std::max(hi, yhi);
    return;
  }
  column_rows(xn, ylo, yhi, true, s);
  if (s.col_epoch[c] != s.epoch || yhi - ylo > hi - lo) {
    lo = ylo;
    hi = yhi;
  }
  s.col_epoch[c] = s.epoch;
}

void LatticeKernelMixture::column_rows(long xn, long ylo, long yhi, bool columns, Scratch& s) const {
  // The x-blurs at (xn, ylo .. yhi), each over the <= 3 blocks of its row that xn's window meets,
  // relative to the best of their references (row_ref), cached per (xn, y) and the reference per (xn,
  // block row) in col_ref: a value depends on nothing else. The rows of one block row share their
  // blocks: looked up once per block row. Into col_blur (`columns`, scattered nodes) or row_blur
  // (runs), whose stamps are checked.
  // Rows whose window holds no pair (row_empty) get +0, the dot's value there, without the dot.
  const long lo = std::max(0L, xn - half_), hi = std::min(lattice_.nx - 1, xn + half_);
  // Row y's entry at y stride: contiguous in col_blur, a row apart in row_blur.
  const std::size_t stride = columns ? 1 : static_cast<std::size_t>(lattice_.nx);
  double* blur = columns ? s.col_blur.data() + col_index(xn, 0) : s.row_blur.data() + xn;
  std::uint32_t* stamp = columns ? s.col_stamp.data() + col_index(xn, 0) : s.row_stamp.data() + xn;
  const long bxa = lo / block_, bxb = hi / block_;
  for (long by = ylo / block_; by <= yhi / block_; ++by) {
    double ref[3];
    double row_ref = kInf;
    for (long bx = bxa; bx <= bxb; ++bx) {
      const auto b = static_cast<std::size_t>(by * nbx_ + bx);
      if (s.block_stamp[b] != s.epoch) compute_block(b, s);
      ref[bx - bxa] = s.block_ref[b];
      row_ref = std::min(row_ref, s.block_ref[b]);
    }
    s.col_ref[col_key(xn, by)] = row_ref;
    // Every block of the window against kCommonRef or empty (its cells cleared): one dot.
    bool shared = row_ref == kCommonRef;
    for (long bx = bxa; bx <= bxb; ++bx) shared = shared && (ref[bx - bxa] == kCommonRef || ref[bx - bxa] == kInf);
    const long y0 = std::max(ylo, by * block_), y1 = std::min(yhi, by * block_ + block_ - 1);
    if (shared) {  // the rows not known yet, four dots at a time
      long pend[kMaxRows + 1];
      long np = 0;
      for (long y = y0; y <= y1; ++y) {
        const std::size_t key = static_cast<std::size_t>(y) * stride;
        if (stamp[key] == s.epoch) continue;
        if (row_empty(y, lo, hi)) {
          stamp[key] = s.epoch;
          blur[key] = 0.0;
        } else {
          pend[np++] = y;
        }
      }
      const double* w = weights_.data() + (lo - xn + half_);
      long k = 0;
      for (; k + 4 <= np; k += 4) {
        const double* rows[4];
        for (int q = 0; q < 4; ++q) rows[q] = s.cell_psi.data() + lattice_.index(lo, pend[k + q]);
        double v[4];
        dot4(w, rows, hi - lo + 1, v);
        for (int q = 0; q < 4; ++q) {
          const std::size_t key = static_cast<std::size_t>(pend[k + q]) * stride;
          stamp[key] = s.epoch;
          blur[key] = v[q];
        }
      }
      for (; k < np; ++k) {
        const std::size_t key = static_cast<std::size_t>(pend[k]) * stride;
        stamp[key] = s.epoch;
        blur[key] = window_dot(pend[k], xn, lo, hi, s);
      }
      continue;
    }
    for (long y = y0; y <= y1; ++y) {
      const std::size_t key = static_cast<std::size_t>(y) * stride;
      if (stamp[key] == s.epoch) continue;
      double acc = 0.0;  // the blocks' references differ (the shared case continued above)
      if (row_ref < kInf && !row_empty(y, lo, hi)) {
        for (long bx = bxa; bx <= bxb; ++bx) {
          const double e = ref[bx - bxa] - row_ref;
          if (!(e < kMaxExponent)) continue;  // empty block (+inf) or below double range
          const long a = std::max(lo, bx * block_), c = std::min(hi, bx * block_ + block_ - 1);
          const double part = dot(weights_.data() + (a - xn + half_), s.cell_psi.data() + lattice_.index(a, y), c - a + 1);
          acc += (e == 0.0 ? 1.0 : std::exp(-e)) * part;
        }
      }
      stamp[key] = s.epoch;
      blur[key] = acc;
    }
  }
}

bool LatticeKernelMixture::shared_window(long xn, long ylo, long yhi, bool& any, const Scratch& s) const {
  // A row's reference depends on its block row only (the blocks its window meets): col_ref, written
  // with the column's x-blurs (column_rows, row_span) whether or not its rows are empty.
  bool common = true;
  any = false;
  for (long by = ylo / block_; by <= yhi / block_; ++by) {
    const double r = s.col_ref[col_key(xn, by)];
    common = common && (r == kCommonRef || r == kInf);
    any = any || r == kCommonRef;
  }
  return common;
}

double LatticeKernelMixture::window_sum(long xn, long yn, double& R, const Scratch& s) const {
  const long ylo = std::max(0L, yn - half_), yhi = std::min(lattice_.ny - 1, yn + half_);
  const double* rb = s.col_blur.data() + col_index(xn, ylo);  // column_blur's, contiguous
  double num = 0.0;
  R = kInf;
  // Every window row against kCommonRef or empty (+inf, its x-blur 0), the common case: their
  // rescaling factors are 1 and 0, so the sum is the weighted x-blurs in row order, the general
  // loop's sum bit for bit (w 1 v = w v, and an empty row adds w 0 = +0), without its min chain.
  bool any = false;
  if (shared_window(xn, ylo, yhi, any, s)) {
    if (any) {
      R = kCommonRef;
      const double* w = weights_.data() + (ylo - yn + half_);
      for (std::size_t i = 0; i <= static_cast<std::size_t>(yhi - ylo); ++i)
        num += w[i] * rb[i];
    }
    return num;
  }
  // Rows of one block row share their reference: rescale once per block row (<= 3), not per row.
  double brefs[3];
  const long bya = ylo / block_;
  for (long by = bya; by <= yhi / block_; ++by) {
    brefs[by - bya] = s.col_ref[col_key(xn, by)];
    R = std::min(R, brefs[by - bya]);
  }
  if (R < kInf) {
    double g = 0.0, gref = kNegInf;
    for (long y = ylo; y <= yhi; ++y) {
      const double r = brefs[y / block_ - bya];
      if (r != gref) {
        const double e = r - R;
        g = e < kMaxExponent ? (e == 0.0 ? 1.0 : std::exp(-e)) : 0.0;
        gref = r;
      }
      num += weights_[static_cast<std::size_t>(y - yn + half_)] * g * rb[y - ylo];
    }
  }
  return num;
}

double LatticeKernelMixture::node_finish(long xn, long yn, double num, double R, Scratch& s) const {
  const double den = den_[lattice_.index(xn, yn)];
  if (!(den > 0.0)) return fallback_value(xn, yn, s);
  if (!(num > kUnderflow * den)) return log_space_value(xn, yn, s);
  const double v = exact_.log_norm() - R + std::log(num) - log_den_[lattice_.index(xn, yn)];
  return std::isfinite(v) ? v : kNegInf;
}

void LatticeKernelMixture::scattered_values(const std::uint32_t* nodes, std::size_t count, double* out,
                                            Scratch& s) const {
  // Scattered nodes' values, four at a time: their x-blurs first (column_blur), then, where all four
  // windows are whole and shared (the common case), their y-sums as four interleaved chains (one
  // node's sum is a chain of 2H + 1 dependent adds), else one by one (window_sum). Each sum in its
  // own row order: a node's value is the same whichever way, bit for bit. Only x-blurs are shared
  // between the four, and those depend on nothing else.
  const auto nx = static_cast<std::size_t>(lattice_.nx);
  constexpr std::size_t kPrefetch = 4;
  for (std::size_t q0 = 0; q0 < count; q0 += 4) {
    const std::size_t m = std::min<std::size_t>(4, count - q0);
    long xs[4], ys[4];
    bool whole = m == 4;
    for (std::size_t j = 0; j < m; ++j) {
      const std::size_t q = q0 + j;
      if (q + kPrefetch < count) {
        __builtin_prefetch(den_.data() + nodes[q + kPrefetch]);
        __builtin_prefetch(log_den_.data() + nodes[q + kPrefetch]);
      }
      xs[j] = static_cast<long>(nodes[q] % nx);
      ys[j] = static_cast<long>(nodes[q] / nx);
      const long ylo = std::max(0L, ys[j] - half_), yhi = std::min(lattice_.ny - 1, ys[j] + half_);
      bool any = false;
      if (den_[nodes[q]] > 0.0) {
        column_blur(xs[j], ylo, yhi, s);
        whole = whole && ylo == ys[j] - half_ && yhi == ys[j] + half_ && shared_window(xs[j], ylo, yhi, any, s) && any;
      } else {
        whole = false;
      }
    }
    if (whole) {
      const double* r0 = s.col_blur.data() + col_index(xs[0], ys[0] - half_);
      const double* r1 = s.col_blur.data() + col_index(xs[1], ys[1] - half_);
      const double* r2 = s.col_blur.data() + col_index(xs[2], ys[2] - half_);
      const double* r3 = s.col_blur.data() + col_index(xs[3], ys[3] - half_);
      const double* w = weights_.data();
      double n0 = 0.0, n1 = 0.0, n2 = 0.0, n3 = 0.0;
      for (std::size_t i = 0; i <= static_cast<std::size_t>(2 * half_); ++i) {
        n0 += w[i] * r0[i];
        n1 += w[i] * r1[i];
        n2 += w[i] * r2[i];
        n3 += w[i] * r3[i];
      }
      const double nums[4] = {n0, n1, n2, n3};
      for (std::size_t j = 0; j < 4; ++j) out[q0 + j] = node_finish(xs[j], ys[j], nums[j], kCommonRef, s);
      continue;
    }
    for (std::size_t j = 0; j < m; ++j) {
      double num = 0.0, R = kInf;
      if (den_[nodes[q0 + j]] > 0.0) num = window_sum(xs[j], ys[j], R, s);
      out[q0 + j] = node_finish(xs[j], ys[j], num, R, s);
    }
  }
}

double LatticeKernelMixture::log_space_value(long xn, long yn, Scratch& s) const {
  // The same sum over the window's pairs (states rounded to nodes) in log space, from each pair's
  // dz2: for a node whose scaled sum underflows (its blocks' references hundreds of nats apart, the
  // best pairs outside its window). No floor on psi here.
  const long xlo = std::max(0L, xn - half_), xhi = std::min(lattice_.nx - 1, xn + half_);
  const long ylo = std::max(0L, yn - half_), yhi = std::min(lattice_.ny - 1, yn + half_);
  double* t = s.log_terms.data();
  std::size_t m = 0;
  double best = kNegInf;
  for (long by = ylo / block_; by <= yhi / block_; ++by)
    for (long bx = xlo / block_; bx <= xhi / block_; ++bx) {
      const auto b = static_cast<std::size_t>(by * nbx_ + bx);
      if (s.block_stamp[b] != s.epoch) compute_block(b, s);
      const float* dz2 = s.dz2.data() + static_cast<std::size_t>(tile_start_[b]) * kTile;
      for (std::uint32_t j = block_start_[b]; j < block_start_[b + 1]; ++j) {  // in block order
        const long dx = std::abs(static_cast<long>(pair_x_[j]) - xn), dy = std::abs(static_cast<long>(pair_y_[j]) - yn);
        if (dx > half_ || dy > half_) continue;
        t[m] = log_weights_[static_cast<std::size_t>(dx)] + log_weights_[static_cast<std::size_t>(dy)] -
               static_cast<double>(dz2[pair_slot_[j]]);
        best = std::max(best, t[m]);
        ++m;
      }
    }
  if (m == 0 || !std::isfinite(best)) return exact_.log_density(lattice_.node(xn, yn), s.z, s.exact);
  // Terms below best - kLogSpaceFloor add < n exp(-700) relative: clamped there, which keeps exp's
  // lanes out of the subnormal range (its slow path).
  Eigen::Map<Eigen::ArrayXd> tm(t, static_cast<Eigen::Index>(m));
  tm = (tm - best).max(-kLogSpaceFloor);
  exp_inplace(t, m);
  double sum = 0.0;
  for (std::size_t j = 0; j < m; ++j) sum += t[j];
  const double v = exact_.log_norm() + best + std::log(sum) - log_den_[lattice_.index(xn, yn)];
  return std::isfinite(v) ? v : kNegInf;
}

void LatticeKernelMixture::ensure_spans(long xa, long len, long ylo, long yhi, Scratch& s) const {
  const long lo = std::max(0L, xa - half_), hi = std::min(lattice_.nx - 1, xa + len - 1 + half_);
  // Once a row of a block row is done here, the span's references in that block row (col_ref, which
  // run_values reads) are written: by row_span, by the call that made the row's span known, or below.
  long refs_by = -1;
  for (long y = ylo; y <= yhi; ++y) {
    const bool refs = y / block_ == refs_by;
    refs_by = y / block_;
    if (span_empty(y, xa, len)) {
      // Its x-blurs over the span are +0 and row_band leaves the row out (the same test): neither
      // written nor known.
      if (!refs) {
        span_blocks(refs_by, lo, hi, s);
        span_refs(refs_by, xa, len, s);
      }
      continue;
    }
    // Row y's x-blurs over [span_lo, span_hi) are known this call: the dense box asks for the same
    // columns at every node row, so each window row is checked once, not once per node row.
    const auto yy = static_cast<std::size_t>(y);
    if (!(s.span_epoch[yy] == s.epoch && s.span_lo[yy] <= xa && xa + len <= s.span_hi[yy])) {
      row_span(y, xa, len, refs, s);
      if (s.span_epoch[yy] != s.epoch || xa + len < s.span_lo[yy] || s.span_hi[yy] < xa) {
        if (s.span_epoch[yy] != s.epoch || len > s.span_hi[yy] - s.span_lo[yy]) {  // keep the longer span
          s.span_lo[yy] = xa;
          s.span_hi[yy] = xa + len;
        }
      } else {  // overlapping or adjacent: their union is known
        s.span_lo[yy] = std::min(s.span_lo[yy], xa);
        s.span_hi[yy] = std::max(s.span_hi[yy], xa + len);
      }
      s.span_epoch[yy] = s.epoch;
    }
  }
}

void LatticeKernelMixture::row_band(long xa, long y0, long len, long rows, double* out, Scratch& s) const {
  // The values at the nodes (xa .. xa + len - 1, y) of the lattice rows y0 .. y0 + rows - 1 (rows <=
  // kBand) at once. The x-blurs of the union of their windows' rows are made sure of in one pass (in
  // the same order as row by row), then the y-blurs run across the rows' nodes (contiguous, so they
  // vectorize), summed per block row (<= 3 per node row: a window of 2H + 1 rows meets at most three
  // blocks of H + 1), one pass of accumulate_band per block row for the node rows whose windows meet
  // it, then each row's values, each block row rescaled once per node. The same sums as window_sum, in
  // another order; the same values for any rows, bit for bit.
  const auto L = static_cast<std::size_t>(len);
  const long ny = lattice_.ny;
  auto ylo = [&](long j) { return std::max(0L, y0 + j - half_); };
  auto yhi = [&](long j) { return std::min(ny - 1, y0 + j + half_); };
  ensure_spans(xa, len, ylo(0), yhi(rows - 1), s);
  double* acc = s.run_acc.data();  // output j's block rows at acc + j 3 L
  const double* rp[kMaxRows + 1];    // one block row's window rows (<= block_ = H + 1)
  double wc[kBand][kMaxRows + 1];    // and their weights, where rows are left out
  for (long by = ylo(0) / block_; by <= yhi(rows - 1) / block_; ++by) {
    long jlo = rows, jhi = -1;
    for (long j = 0; j < rows; ++j)
      if (ylo(j) / block_ <= by && by <= yhi(j) / block_) jlo = std::min(jlo, j), jhi = std::max(jhi, j);
    if (jhi < jlo) continue;
    const long u0 = std::max(by * block_, ylo(jlo)), u1 = std::min(by * block_ + block_ - 1, yhi(jhi));
    const double* w[kBand];
    double* a[kBand];
    for (long j = jlo; j <= jhi; ++j) {
      w[j - jlo] = band_weights_.data() + kBand + (u0 - (y0 + j) + half_);
      a[j - jlo] = acc + static_cast<std::size_t>(j) * 3 * L + static_cast<std::size_t>(by - ylo(j) / block_) * L;
    }
    // The rows whose x-blurs over the run are all +0 (no pair under the run's windows) add +0 to
    // every sum: left out, with their weights (ensure_spans did not write them).
    long m = 0;
    for (long u = u0; u <= u1; ++u) {
      if (span_empty(u, xa, len)) continue;
      rp[m] = s.row_blur.data() + lattice_.index(xa, u);
      for (long j = 0; j <= jhi - jlo; ++j) wc[j][m] = w[j][u - u0];
      ++m;
    }
    const double* wp[kBand];
    for (long j = 0; j <= jhi - jlo; ++j) wp[j] = m == u1 - u0 + 1 ? w[j] : wc[j];
    accumulate_band(rp, wp, m, a, static_cast<int>(jhi - jlo + 1), L);
  }
  for (long j = 0; j < rows; ++j)
    run_values(xa, y0 + j, len, acc + static_cast<std::size_t>(j) * 3 * L, out + static_cast<std::size_t>(j) * L, s);
}

void LatticeKernelMixture::run_values(long xa, long yn, long len, const double* acc, double* out, Scratch& s) const {
  // A run's values from its block rows' y-blurs (acc: <= 3 x len).
  const long ylo = std::max(0L, yn - half_), yhi = std::min(lattice_.ny - 1, yn + half_);
  const long bya = ylo / block_, byb = yhi / block_;
  const auto L = static_cast<std::size_t>(len);
  // Each node's sum over its block rows (num, relative to exp(-R)), then the logs of the row's sums
  // at once: on libmvec's lanes for a long run (the dense box), else std::log per node.
  double* num = s.run_num.data();
  double* ref = s.run_ref.data();
  const long nb = byb - bya + 1;
  const double* rr[3];
  for (long b = 0; b < 3; ++b)  // a missing third block row: +inf references (in ref, filled below)
    rr[b] = b < nb ? s.col_ref.data() + col_key(xa, bya + b) : ref;
  if (nb < 3) std::fill_n(ref, L, kInf);
  const bool shared = len >= kMinCorrelateSpan &&
                      shared_reference_sums(rr[0], rr[1], rr[2], acc, acc + L, acc + 2 * L, kCommonRef,
                                            den_.data() + lattice_.index(xa, yn), num, out, L);
  if (shared) std::fill_n(ref, L, kCommonRef);
  for (std::size_t x = 0; x < L && !shared; ++x) {
    const long xn = xa + static_cast<long>(x);
    const double den = den_[lattice_.index(xn, yn)];
    double refs[3], R = kInf, sum = 0.0;
    for (long b = 0; b <= byb - bya; ++b) {
      refs[b] = s.col_ref[col_key(xn, bya + b)];
      R = std::min(R, refs[b]);
    }
    if (den > 0.0 && R < kInf)
      for (long b = 0; b <= byb - bya; ++b) {
        const double e = refs[b] - R;
        if (e < kMaxExponent) sum += (e == 0.0 ? 1.0 : std::exp(-e)) * acc[static_cast<std::size_t>(b) * L + x];
      }
    num[x] = sum;
    ref[x] = R;
    // The fallbacks' sums are not used: 1 keeps their logs finite.
    out[x] = den > 0.0 && sum > kUnderflow * den ? sum : 1.0;
  }
  if (len >= kMinCorrelateSpan) {
    log_inplace(out, L);
  } else {
    for (std::size_t x = 0; x < L; ++x) out[x] = std::log(out[x]);
  }
  const std::size_t u0 = lattice_.index(xa, yn);
  if (!finish_values(den_.data() + u0, log_den_.data() + u0, num, ref, exact_.log_norm(), out, L)) return;
  for (std::size_t x = 0; x < L; ++x) {  // the fallbacks
    const long xn = xa + static_cast<long>(x);
    const double den = den_[u0 + x];
    if (!(den > 0.0)) {
      out[x] = fallback_value(xn, yn, s);
    } else if (!(num[x] > kUnderflow * den)) {
      out[x] = log_space_value(xn, yn, s);
    }
  }
}

void LatticeKernelMixture::bounds_at_cells(std::span<const std::uint32_t> cells, double* out, Scratch& s) const {
  // A node's value is log_norm - log(den) + log(num) with num / den a weighted mean, over its window's
  // pairs, of psi_i = exp(-dz2_i) (floored pairs: exp(-450) of their block's best, no more than it),
  // so it is at most log_norm - min dz2 over the pairs of its window's blocks; a cell's four nodes,
  // over the union of their windows. dz2 >= (|zq - c| - r)^2 for the pairs of a ball of centre c and
  // radius r (triangle inequality). Float rounding makes a pair's computed dz2 smaller by at most a
  // relative (d + 8) 2^-23, and psi's exp(t / 8)^8 larger by ~1e-6: both allowed for.
  const auto nx = static_cast<std::uint32_t>(lattice_.nx);
  const std::size_t d = exact_.dim();
  const double shrink = 1.0 - static_cast<double>(d + 8) * 0x1.0p-23;
  constexpr double kSlack = 1e-5;  // nats: psi's relative error and the logs' rounding, with room
  auto ball_lb = [&](std::size_t b) {
    if (s.lb_stamp[b] != s.epoch) {
      s.lb_stamp[b] = s.epoch;
      if (bound_radius_[b] < 0.0) {
        s.bound_lb[b] = kInf;  // no pair: adds nothing to num
      } else {
        const double* centre = bound_center_.data() + b * d;
        double e2 = 0.0;
        for (std::size_t c = 0; c < d; ++c) {
          const double e = static_cast<double>(s.zq[c]) - centre[c];
          e2 += e * e;
        }
        const double gap = std::max(0.0, std::sqrt(e2) * (1.0 - 1e-12) - bound_radius_[b]);
        s.bound_lb[b] = gap * gap * shrink;
      }
    }
    return s.bound_lb[b];
  };
  for (std::size_t k = 0; k < cells.size(); ++k) {
    const std::uint32_t u = cells[k];
    const long xn = static_cast<long>(u % nx), yn = static_cast<long>(u / nx);
    // A node without pairs in its window takes the exact fallback: no bound.
    if (s.exact_only || !(den_[u] > 0.0 && den_[u + 1] > 0.0 && den_[u + nx] > 0.0 && den_[u + nx + 1] > 0.0)) {
      out[k] = kInf;
      continue;
    }
    const long bx0 = std::max(0L, xn - half_) / bound_cell_, bx1 = std::min(lattice_.nx - 1, xn + 1 + half_) / bound_cell_;
    const long by0 = std::max(0L, yn - half_) / bound_cell_, by1 = std::min(lattice_.ny - 1, yn + 1 + half_) / bound_cell_;
    double lb = kInf;
    for (long by = by0; by <= by1; ++by)
      for (long bx = bx0; bx <= bx1; ++bx) lb = std::min(lb, ball_lb(static_cast<std::size_t>(by * nbcx_ + bx)));
    out[k] = exact_.log_norm() - lb + kSlack;  // den > 0: some ball of the window has pairs, lb finite
  }
}

void LatticeKernelMixture::at_nodes(std::span<const std::uint32_t> nodes, double* out, Scratch& s) const {
  const auto nx = static_cast<std::uint32_t>(lattice_.nx);
  // Runs of consecutive nodes along a row (the engine's dense box, an on-feature rectangle) share
  // their window rows: row_band; scattered nodes between them together (scattered_values).
  constexpr std::size_t kMinRun = 4;
  // A scattered node's den and log den are two cache misses on a large lattice (each ~30 % of
  // a scattered node's time on a 418 x 417 one): requested a few nodes ahead.
  constexpr std::size_t kPrefetch = 4;
  for (std::size_t q = 0; q < std::min(kPrefetch, nodes.size()); ++q) {
    __builtin_prefetch(den_.data() + nodes[q]);
    __builtin_prefetch(log_den_.data() + nodes[q]);
  }
  if (s.exact_only) {
    for (std::size_t q = 0; q < nodes.size(); ++q)
      out[q] = exact_.log_density(lattice_.node(static_cast<long>(nodes[q] % nx), static_cast<long>(nodes[q] / nx)), s.z, s.exact);
    return;
  }
  std::size_t k = 0, scattered = 0;  // nodes [scattered, k) are scattered ones not evaluated yet
  while (k < nodes.size()) {
    const std::uint32_t first = nodes[k], x0 = first % nx;
    std::size_t len = 1;
    while (k + len < nodes.size() && nodes[k + len] == first + len && x0 + len < nx) ++len;
    if (len >= kMinRun) {
      // In node order, as before: a long run's x-blurs (row_span's lanes) round otherwise than a
      // scattered node's dot, so which comes first decides the values the later one reads.
      scattered_values(nodes.data() + scattered, k - scattered, out + scattered, s);
      // The runs right after it of the same columns in the next rows (the dense box's): together.
      std::size_t rows = 1;
      while (rows < static_cast<std::size_t>(kBand) && k + (rows + 1) * len <= nodes.size() &&
             first / nx + rows < static_cast<std::size_t>(lattice_.ny)) {
        const std::uint32_t* r = nodes.data() + k + rows * len;
        const std::uint32_t f = first + static_cast<std::uint32_t>(rows) * nx;
        std::size_t i = 0;
        while (i < len && r[i] == f + i) ++i;
        // ... and ends where the run-finding above would end it (so the runs are the same).
        const std::size_t next = k + (rows + 1) * len;
        if (i < len || (next < nodes.size() && nodes[next] == f + len && x0 + len < nx)) break;
        ++rows;
      }
      row_band(static_cast<long>(x0), static_cast<long>(first / nx), static_cast<long>(len), static_cast<long>(rows),
               out + k, s);
      scattered = k + rows * len;
      k += rows * len;
      continue;
    }
    k += len;
  }
  scattered_values(nodes.data() + scattered, nodes.size() - scattered, out + scattered, s);
}

}  // namespace hapticloc
