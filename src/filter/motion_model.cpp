#include "hapticloc/filter/motion_model.hpp"

#include <cmath>

namespace hapticloc {

void GaussianMotionModel::predict(double* xy, std::size_t n, Point2 u, FastRng& rng, double* noise) const {
  // Eq. 3: x_{t+1} ~ N(x_t + u_t, Q), Q = diag(q_var).
  const double s = std::sqrt(q_var);
  fill_standard_normal(rng, noise, 2 * n);
  for (std::size_t i = 0; i < n; ++i) {
    xy[2 * i] += u.x + s * noise[2 * i];
    xy[2 * i + 1] += u.y + s * noise[2 * i + 1];
  }
}

}  // namespace hapticloc
