#pragma once
// Log-space arithmetic shared by the models and the filter (one definition: weights and likelihoods
// live in log space everywhere).
#include <Eigen/Core>
#include <span>

namespace hapticloc {

/// log(sum_i exp(v_i)), stable. Empty input, all -inf, or only NaN gives -inf; NaN entries count as
/// -inf; any +inf gives +inf.
double log_sum_exp(std::span<const double> v);

inline double log_sum_exp(const Eigen::Ref<const Eigen::VectorXd>& v) {
  return log_sum_exp(std::span<const double>(v.data(), static_cast<std::size_t>(v.size())));
}

}  // namespace hapticloc
