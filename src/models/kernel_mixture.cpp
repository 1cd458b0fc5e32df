#include "hapticloc/models/kernel_mixture.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "hapticloc/core/error.hpp"

namespace hapticloc {

namespace {
constexpr double kNegInf = -std::numeric_limits<double>::infinity();
// Terms more than this far below the largest contribute < 2.3e-16 each relative to it: skipping
// them (and their exp) changes the sum below double precision for any realistic corpus size.
constexpr double kNegligible = -36.0;

StateMatrix checked(StateMatrix states, const MeasurementMatrix& z) {
  if (states.rows() != z.rows() || z.rows() == 0 || z.cols() == 0)
    throw ConfigError("lazy mixture: need matching, non-empty states and measurements (" +
                      std::to_string(states.rows()) + " states, " + std::to_string(z.rows()) + " x " +
                      std::to_string(z.cols()) + " measurements)");
  return states;
}
}  // namespace

KernelMixture::KernelMixture(StateMatrix states, MeasurementMatrix z, KernelMixtureParams params)
    : index_(checked(std::move(states), z)),
      z_(std::move(z)),
      params_(params) {
  if (!(params_.sigma_x > 0.0) || !std::isfinite(params_.sigma_x))
    throw ConfigError("lazy mixture: gmm_sigma_x must be > 0 (inches^2), got " + std::to_string(params_.sigma_x));
  if (!(params_.sigma_t > 0.0) || !std::isfinite(params_.sigma_t))
    throw ConfigError("lazy mixture: gmm_sigma_t must be > 0, got " + std::to_string(params_.sigma_t));
  if (!(params_.cutoff_sigmas > 0.0) || !std::isfinite(params_.cutoff_sigmas))
    throw ConfigError("lazy mixture: gmm_cutoff_sigmas must be > 0, got " + std::to_string(params_.cutoff_sigmas));
  if (params_.fallback_k == 0) params_.fallback_k = 1;
  radius_ = params_.cutoff_sigmas * std::sqrt(params_.sigma_x);
  log_norm_t_ = -0.5 * static_cast<double>(z_.cols()) * std::log(2.0 * std::numbers::pi * params_.sigma_t);
}

double KernelMixture::log_density(Point2 x, const double* z, Scratch& s) const {
  if (!std::isfinite(x.x) || !std::isfinite(x.y)) return kNegInf;
  index_.radius(x, radius_, s.idx);
  if (s.idx.empty()) index_.knn(x, params_.fallback_k, s.idx, s.dist);  // off the map: nearest samples
  return evaluate(x, z, s.idx, s);
}

double KernelMixture::evaluate(Point2 x, const double* z, const std::vector<std::uint32_t>& idx, Scratch& s) const {
  // Eq. 9 with eta = 1 / sum phi: log p = LSE(log phi_i + log N_i) - LSE(log phi_i). The constant of
  // phi cancels; that of N is added once.
  const std::size_t n = idx.size();
  const Eigen::Index d = z_.cols();
  const StateMatrix& X = index_.points();
  const double inv2sx = 0.5 / params_.sigma_x, inv2st = 0.5 / params_.sigma_t;
  s.log_phi.resize(n);
  s.log_term.resize(n);
  double max_phi = kNegInf, max_term = kNegInf;
  for (std::size_t j = 0; j < n; ++j) {
    const Eigen::Index i = idx[j];
    const double dx = X(i, 0) - x.x, dy = X(i, 1) - x.y;
    const double lp = -(dx * dx + dy * dy) * inv2sx;
    const double* zi = z_.data() + i * d;  // row-major, contiguous
    double dz2 = 0.0;
    for (Eigen::Index c = 0; c < d; ++c) {
      const double e = z[c] - zi[c];
      dz2 += e * e;
    }
    const double lt = lp - dz2 * inv2st;
    s.log_phi[j] = lp;
    s.log_term[j] = lt;
    max_phi = std::max(max_phi, lp);
    max_term = std::max(max_term, lt);
  }
  if (!(max_term > kNegInf) || !(max_phi > kNegInf)) return kNegInf;
  double sum_phi = 0.0, sum_term = 0.0;
  for (std::size_t j = 0; j < n; ++j) {
    const double a = s.log_phi[j] - max_phi;
    if (a > kNegligible) sum_phi += std::exp(a);
    const double b = s.log_term[j] - max_term;
    if (b > kNegligible) sum_term += std::exp(b);
  }
  const double v = log_norm_t_ + (max_term + std::log(sum_term)) - (max_phi + std::log(sum_phi));
  return std::isfinite(v) ? v : kNegInf;
}

}  // namespace hapticloc
