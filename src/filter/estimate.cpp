#include "hapticloc/filter/estimate.hpp"

#include <cmath>

namespace hapticloc {

Estimate estimate_from_particles(const StateMatrix& particles, const Eigen::Ref<const Eigen::VectorXd>& log_w) {
  Estimate e;
  double sw = 0.0, mx = 0.0, my = 0.0, best = -std::numeric_limits<double>::infinity();
  Eigen::Index arg = 0;
  for (Eigen::Index i = 0; i < particles.rows(); ++i) {
    const double w = std::exp(log_w[i]);
    sw += w;
    mx += w * particles(i, 0);
    my += w * particles(i, 1);
    if (log_w[i] > best) best = log_w[i], arg = i;
  }
  if (!(sw > 0.0)) return e;
  mx /= sw;
  my /= sw;
  double cxx = 0.0, cxy = 0.0, cyy = 0.0, s2 = 0.0;
  for (Eigen::Index i = 0; i < particles.rows(); ++i) {
    const double w = std::exp(log_w[i]) / sw;
    const double dx = particles(i, 0) - mx, dy = particles(i, 1) - my;
    cxx += w * dx * dx;
    cxy += w * dx * dy;
    cyy += w * dy * dy;
    s2 += w * w;
  }
  e.mean = {mx, my};
  e.cov_xx = cxx;
  e.cov_xy = cxy;
  e.cov_yy = cyy;
  e.max_weight = {particles(arg, 0), particles(arg, 1)};
  e.ess = s2 > 0.0 ? 1.0 / s2 : 0.0;
  return e;
}

}  // namespace hapticloc
