#include "hapticloc/filter/resampling.hpp"

#include <cmath>
#include <limits>

namespace hapticloc {

namespace {
constexpr double kNegInf = -std::numeric_limits<double>::infinity();
}

double log_sum_exp(const Eigen::Ref<const Eigen::VectorXd>& v) {
  double m = kNegInf;
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (v[i] > m) m = v[i];  // NaN compares false: ignored
  if (m == kNegInf) return kNegInf;
  if (std::isinf(m)) return m;  // +inf dominates
  double s = 0.0;
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (v[i] > kNegInf) s += std::exp(v[i] - m);
  return m + std::log(s);
}

double normalize_log_weights(Eigen::Ref<Eigen::VectorXd> v) {
  const double lse = log_sum_exp(v);
  const double uniform = -std::log(static_cast<double>(std::max<Eigen::Index>(1, v.size())));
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
  double s = 0.0;
  for (Eigen::Index i = 0; i < normalized_log_w.size(); ++i) {
    const double w = std::exp(normalized_log_w[i]);
    s += w * w;
  }
  return s > 0.0 ? 1.0 / s : 0.0;
}

void systematic_resample(const Eigen::Ref<const Eigen::VectorXd>& normalized_log_w, Rng& rng,
                         std::vector<std::size_t>& out) {
  const std::size_t n_in = static_cast<std::size_t>(normalized_log_w.size());
  const std::size_t n = out.size();
  if (n == 0 || n_in == 0) return;
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double step = 1.0 / static_cast<double>(n);
  const double start = u01(rng) * step;
  // Cumulative sum in one pass; the last bin takes every pointer beyond the round-off of the total.
  std::size_t j = 0;
  double cum = std::exp(normalized_log_w[0]);
  for (std::size_t i = 0; i < n; ++i) {
    const double target = start + static_cast<double>(i) * step;
    while (target > cum && j + 1 < n_in) cum += std::exp(normalized_log_w[static_cast<Eigen::Index>(++j)]);
    out[i] = j;
  }
}

}  // namespace hapticloc
