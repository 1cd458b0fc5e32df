#include "hapticloc/filter/estimate.hpp"

#include <cmath>
#include <limits>

namespace hapticloc {

Estimate estimate_from_particles(const StateMatrix& particles, const Eigen::Ref<const Eigen::VectorXd>& log_w) {
  const Eigen::VectorXd w = log_w.array().exp();
  return estimate_from_weights(particles, w);
}

Estimate estimate_from_weights(const StateMatrix& particles, const Eigen::Ref<const Eigen::VectorXd>& wv) {
  Estimate e;
  const Eigen::Index n = particles.rows();
  if (n == 0 || wv.size() != n) return e;
  // One pass for the sums (weights renormalized here, so slightly unnormalized input is fine).
  double sw = 0.0, s2 = 0.0, mx = 0.0, my = 0.0, sxx = 0.0, sxy = 0.0, syy = 0.0;
  double best = -std::numeric_limits<double>::infinity();
  Eigen::Index arg = 0;
  const double* xy = particles.data();
  for (Eigen::Index i = 0; i < n; ++i) {
    const double w = wv[i];
    const double x = xy[2 * i], y = xy[2 * i + 1];
    sw += w;
    s2 += w * w;
    mx += w * x;
    my += w * y;
    if (w > best) best = w, arg = i;
  }
  if (!(sw > 0.0)) return e;
  mx /= sw;
  my /= sw;
  for (Eigen::Index i = 0; i < n; ++i) {  // centred second pass: no cancellation
    const double w = wv[i];
    const double dx = xy[2 * i] - mx, dy = xy[2 * i + 1] - my;
    sxx += w * dx * dx;
    sxy += w * dx * dy;
    syy += w * dy * dy;
  }
  e.mean = {mx, my};
  e.cov_xx = sxx / sw;
  e.cov_xy = sxy / sw;
  e.cov_yy = syy / sw;
  e.max_weight = {particles(arg, 0), particles(arg, 1)};
  e.ess = s2 > 0.0 ? (sw * sw) / s2 : 0.0;
  return e;
}

}  // namespace hapticloc
