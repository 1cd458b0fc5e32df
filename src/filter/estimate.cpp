#include "hapticloc/filter/estimate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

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
}  // namespace

Estimate estimate_from_weights(const StateMatrix& particles, const Eigen::Ref<const Eigen::VectorXd>& wv) {
  Estimate e;
  const Eigen::Index n = particles.rows();
  if (n == 0 || wv.size() != n) return e;
  // Weights renormalized here, so slightly unnormalized input is fine.
  const double* xy = particles.data();
  const auto count = static_cast<std::size_t>(n);
  const Sums m = first_moments(xy, wv.data(), count);
  if (!(m.sw > 0.0)) return e;
  const double mx = m.mx / m.sw, my = m.my / m.sw;
  double sxx = 0.0, sxy = 0.0, syy = 0.0;
  second_moments(xy, wv.data(), count, mx, my, sxx, sxy, syy);
  Eigen::Index arg = 0;  // the first particle of the largest weight
  while (arg + 1 < n && !(wv[arg] == m.best)) ++arg;
  e.mean = {mx, my};
  e.cov_xx = sxx / m.sw;
  e.cov_xy = sxy / m.sw;
  e.cov_yy = syy / m.sw;
  e.max_weight = {particles(arg, 0), particles(arg, 1)};
  e.ess = m.s2 > 0.0 ? (m.sw * m.sw) / m.s2 : 0.0;
  return e;
}

}  // namespace hapticloc
