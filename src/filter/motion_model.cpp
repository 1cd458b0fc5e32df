#include "hapticloc/filter/motion_model.hpp"

#include <cmath>

namespace hapticloc {

void GaussianMotionModel::predict(StateMatrix& particles, Point2 u, Rng& rng) const {
  // Eq. 3: x_{t+1} ~ N(x_t + u_t, Q), Q = diag(q_var).
  std::normal_distribution<double> noise(0.0, std::sqrt(q_var));
  for (Eigen::Index i = 0; i < particles.rows(); ++i) {
    particles(i, 0) += u.x + noise(rng);
    particles(i, 1) += u.y + noise(rng);
  }
}

}  // namespace hapticloc
