#include "hapticloc/filter/estimate.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "hapticloc/core/simd.hpp"

namespace hapticloc {

Estimate estimate_from_particles(const StateMatrix& particles, const Eigen::Ref<const Eigen::VectorXd>& log_w) {
  const Eigen::VectorXd w = log_w.array().exp();
  return estimate_from_weights(particles, w);
}

namespace {
struct Sums {
  double sw = 0.0, s2 = 0.0, mx = 0.0, my = 0.0, best = -std::numeric_limits<double>::infinity();
};

// The weighted sums in SIMD lanes (AVX2 where the CPU has it): a scalar loop waits on each add.
HAPTICLOC_SIMD_CLONES
Sums first_moments(const double* xy, const double* wv, std::size_t n) {
  double sw = 0.0, s2 = 0.0, mx = 0.0, my = 0.0, best = -std::numeric_limits<double>::infinity();
#pragma omp simd reduction(+ : sw, s2, mx, my) reduction(max : best)
  for (std::size_t i = 0; i < n; ++i) {
    const double w = wv[i];
    sw += w;
    s2 += w * w;
    mx += w * xy[2 * i];
    my += w * xy[2 * i + 1];
    best = std::max(best, w);
  }
  return {sw, s2, mx, my, best};
}

// Centred second moments (no cancellation), same lanes.
HAPTICLOC_SIMD_CLONES
void second_moments(const double* xy, const double* wv, std::size_t n, double mx, double my, double& sxx,
                    double& sxy, double& syy) {
  double a = 0.0, b = 0.0, c = 0.0;
#pragma omp simd reduction(+ : a, b, c)
  for (std::size_t i = 0; i < n; ++i) {
    const double w = wv[i];
    const double dx = xy[2 * i] - mx, dy = xy[2 * i + 1] - my;
    a += w * dx * dx;
    b += w * dx * dy;
    c += w * dy * dy;
  }
  sxx = a;
  sxy = b;
  syy = c;
}
// The first i with w[i] == v, n - 1 if none: chunks compared in lanes, then the chunk that holds it
// element by element (a scalar scan stopped at each element: ~3 % of a 100,000-particle step).
HAPTICLOC_SIMD_CLONES
std::size_t first_equal(const double* w, std::size_t n, double v) {
  // GCC vector types: a plain OR of comparisons stayed scalar (a ucomisd and a cmov per element).
  typedef double v4 __attribute__((vector_size(32)));
  typedef long m4 __attribute__((vector_size(32)));
  constexpr std::size_t kLanes = 4, kChunk = 4 * kLanes;
  const v4 vv = {v, v, v, v};
  std::size_t i = 0;
  for (; i + kChunk <= n; i += kChunk) {
    v4 a, b, c, d;
    std::memcpy(&a, w + i, sizeof a);
    std::memcpy(&b, w + i + kLanes, sizeof b);
    std::memcpy(&c, w + i + 2 * kLanes, sizeof c);
    std::memcpy(&d, w + i + 3 * kLanes, sizeof d);
    const m4 any = (a == vv) | (b == vv) | (c == vv) | (d == vv);
    if (any[0] | any[1] | any[2] | any[3]) break;
  }
  while (i + 1 < n && !(w[i] == v)) ++i;
  return n == 0 ? 0 : i;
}
}  // namespace

WeightedMoments weighted_moments(const double* xy, const double* w, std::size_t n, std::size_t first) {
  WeightedMoments m;
  if (n == 0) return m;
  const Sums s = first_moments(xy, w, n);
  m.sw = s.sw;
  m.s2 = s.s2;
  m.wx = s.mx;
  m.wy = s.my;
  m.best = s.best;
  m.arg = first + first_equal(w, n, s.best);
  if (!(s.sw > 0.0)) return m;
  m.mean_x = s.mx / s.sw;
  m.mean_y = s.my / s.sw;
  second_moments(xy, w, n, m.mean_x, m.mean_y, m.sxx, m.sxy, m.syy);
  return m;
}

Estimate combine_moments(const StateMatrix& particles, std::span<const WeightedMoments> blocks) {
  Estimate e;
  double sw = 0.0, s2 = 0.0, wx = 0.0, wy = 0.0, best = -std::numeric_limits<double>::infinity();
  std::size_t arg = 0;
  for (const WeightedMoments& b : blocks) {
    if (!(b.sw > 0.0)) continue;  // no weight: nothing to add (and its mean is undefined)
    sw += b.sw;
    s2 += b.s2;
    wx += b.wx;
    wy += b.wy;
    if (b.best > best) best = b.best, arg = b.arg;  // strict: the first block of the largest
  }
  if (!(sw > 0.0)) return e;
  const double mx = wx / sw, my = wy / sw;  // one block: its own mean, bit for bit
  double sxx = 0.0, sxy = 0.0, syy = 0.0;
  for (const WeightedMoments& b : blocks) {
    if (!(b.sw > 0.0)) continue;
    const double dx = b.mean_x - mx, dy = b.mean_y - my;
    sxx += b.sxx + b.sw * dx * dx;
    sxy += b.sxy + b.sw * dx * dy;
    syy += b.syy + b.sw * dy * dy;
  }
  e.mean = {mx, my};
  e.cov_xx = sxx / sw;
  e.cov_xy = sxy / sw;
  e.cov_yy = syy / sw;
  e.max_weight = {particles(static_cast<Eigen::Index>(arg), 0), particles(static_cast<Eigen::Index>(arg), 1)};
  e.ess = s2 > 0.0 ? (sw * sw) / s2 : 0.0;
  return e;
}

Estimate estimate_from_weights(const StateMatrix& particles, const Eigen::Ref<const Eigen::VectorXd>& wv) {
  const auto n = static_cast<std::size_t>(particles.rows());
  if (n == 0 || static_cast<std::size_t>(wv.size()) != n) return {};
  // Weights renormalized here, so slightly unnormalized input is fine.
  constexpr std::size_t kMaxBlocks = 64;
  WeightedMoments local[kMaxBlocks];
  std::vector<WeightedMoments> heap;  // beyond 64 blocks
  const std::size_t blocks = (n + kMomentBlock - 1) / kMomentBlock;
  if (blocks > kMaxBlocks) heap.resize(blocks);
  WeightedMoments* sums = blocks > kMaxBlocks ? heap.data() : local;
  for (std::size_t b = 0; b < blocks; ++b) {
    const std::size_t lo = b * kMomentBlock, len = std::min(kMomentBlock, n - lo);
    sums[b] = weighted_moments(particles.data() + 2 * lo, wv.data() + lo, len, lo);
  }
  return combine_moments(particles, std::span<const WeightedMoments>(sums, blocks));
}

}  // namespace hapticloc
