#include "hapticloc/filter/motion_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "hapticloc/core/simd.hpp"

namespace hapticloc {

namespace {
// p[2i] += ux + s noise[2i], p[2i + 1] += uy + s noise[2i + 1] for i < rows, on AVX2 lanes where the
// CPU has them (without FMA: each product and sum rounded as the baseline's, so the same values).
HAPTICLOC_SIMD_CLONES_NO_FMA
void add_motion(double* p, const double* noise, std::size_t rows, double ux, double uy, double s) {
  typedef double v4 __attribute__((vector_size(32)));
  const v4 u = {ux, uy, ux, uy}, sv = {s, s, s, s};
  std::size_t i = 0;
  for (; i + 4 <= 2 * rows; i += 4) {
    v4 x, w;
    std::memcpy(&x, p + i, sizeof x);
    std::memcpy(&w, noise + i, sizeof w);
    x += u + sv * w;
    std::memcpy(p + i, &x, sizeof x);
  }
  for (; i < 2 * rows; i += 2) {
    p[i] += ux + s * noise[i];
    p[i + 1] += uy + s * noise[i + 1];
  }
}
}  // namespace

void GaussianMotionModel::predict(double* xy, std::size_t n, Point2 u, FastRng& rng) const {
  // Eq. 3: x_{t+1} ~ N(x_t + u_t, Q), Q = diag(q_var). The noise in pieces of four batches (4 KB),
  // which stay in L1 (the same draws as one piece of 2n).
  if (n == 0) return;
  const double s = std::sqrt(q_var);
  NormalStream normal(rng);
  alignas(64) double noise[4 * NormalStream::kBatch];
  constexpr std::size_t kRows = 2 * NormalStream::kBatch;
  for (std::size_t lo = 0; lo < n; lo += kRows) {
    const std::size_t len = std::min(kRows, n - lo);
    normal.fill(noise, 2 * len);
    add_motion(xy + 2 * lo, noise, len, u.x, u.y, s);
  }
}

}  // namespace hapticloc
