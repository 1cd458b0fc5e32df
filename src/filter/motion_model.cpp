#include "hapticloc/filter/motion_model.hpp"

#include <algorithm>
#include <cmath>

namespace hapticloc {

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
    double* p = xy + 2 * lo;
    for (std::size_t i = 0; i < 2 * len; i += 2) {
      p[i] += u.x + s * noise[i];
      p[i + 1] += u.y + s * noise[i + 1];
    }
  }
}

}  // namespace hapticloc
