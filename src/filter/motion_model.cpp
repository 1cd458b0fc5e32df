#include "hapticloc/filter/motion_model.hpp"

#include <cmath>

namespace hapticloc {

void GaussianMotionModel::predict(double* xy, std::size_t n, Point2 u, FastRng& rng, double* noise) const {
  predict_gathered(nullptr, nullptr, 0, xy, n, u, rng, noise);
}

void GaussianMotionModel::predict_gathered(const double* src, const std::uint32_t* pick, std::size_t gathered,
                                           double* xy, std::size_t n, Point2 u, FastRng& rng, double* noise) const {
  // Eq. 3: x_{t+1} ~ N(x_t + u_t, Q), Q = diag(q_var).
  const double s = std::sqrt(q_var);
  fill_standard_normal(rng, noise, 2 * n);
  for (std::size_t i = 0; i < gathered; ++i) {
    const std::size_t r = 2 * static_cast<std::size_t>(pick[i]);
    xy[2 * i] = src[r] + (u.x + s * noise[2 * i]);
    xy[2 * i + 1] = src[r + 1] + (u.y + s * noise[2 * i + 1]);
  }
  for (std::size_t i = gathered; i < n; ++i) {
    xy[2 * i] += u.x + s * noise[2 * i];
    xy[2 * i + 1] += u.y + s * noise[2 * i + 1];
  }
}
}  // namespace hapticloc
