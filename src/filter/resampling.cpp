#include "hapticloc/filter/resampling.hpp"

#include <cmath>
#include <limits>

namespace hapticloc {

namespace {
constexpr double kNegInf = -std::numeric_limits<double>::infinity();
}

double normalize_log_weights(Eigen::Ref<Eigen::VectorXd> v) {
  const double uniform = -std::log(static_cast<double>(std::max<Eigen::Index>(1, v.size())));
  const double lse = log_sum_exp(v);
  if (!std::isfinite(lse)) {
    if (lse == std::numeric_limits<double>::infinity()) {
      // Some +inf entries: they share all the mass.
      Eigen::Index count = 0;
      for (Eigen::Index i = 0; i < v.size(); ++i) count += v[i] == lse;
      const double lw = -std::log(static_cast<double>(count));
      for (Eigen::Index i = 0; i < v.size(); ++i) v[i] = v[i] == lse ? lw : kNegInf;
      return lse;
    }
    v.setConstant(uniform);
    return kNegInf;
  }
  for (Eigen::Index i = 0; i < v.size(); ++i) v[i] = std::isnan(v[i]) ? kNegInf : v[i] - lse;
  return lse;
}

double effective_sample_size(const Eigen::Ref<const Eigen::VectorXd>& normalized_log_w) {
  const double s = (2.0 * normalized_log_w.array()).exp().sum();
  return s > 0.0 ? 1.0 / s : 0.0;
}

void systematic_resample(std::span<const double> w, double u, std::span<std::size_t> out) {
  const std::size_t n_in = w.size(), n = out.size();
  if (n == 0 || n_in == 0) return;
  const double step = 1.0 / static_cast<double>(n);
  std::size_t j = 0;
  double cum = w[0];
  for (std::size_t i = 0; i < n; ++i) {
    const double target = (u + static_cast<double>(i)) * step;
    while (target > cum && j + 1 < n_in) cum += w[++j];
    out[i] = j;
  }
}

void systematic_resample_rows(std::span<const double> w, double total, double u, const double* src, double* dst,
                              std::size_t count) {
  const std::size_t n_in = w.size();
  if (count == 0 || n_in == 0) return;
  const double step = total / static_cast<double>(count);
  std::size_t j = 0;
  double cum = w[0];
  for (std::size_t i = 0; i < count; ++i) {
    const double target = (u + static_cast<double>(i)) * step;
    while (target > cum && j + 1 < n_in) cum += w[++j];
    dst[2 * i] = src[2 * j];
    dst[2 * i + 1] = src[2 * j + 1];
  }
}

void systematic_resample(const Eigen::Ref<const Eigen::VectorXd>& normalized_log_w, Rng& rng,
                         std::vector<std::size_t>& out) {
  const Eigen::VectorXd w = normalized_log_w.array().exp();
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  systematic_resample(std::span<const double>(w.data(), static_cast<std::size_t>(w.size())), u01(rng), out);
}

}  // namespace hapticloc
