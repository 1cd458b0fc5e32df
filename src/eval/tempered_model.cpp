#include "hapticloc/eval/tempered_model.hpp"

#include <cmath>

#include "hapticloc/core/error.hpp"

namespace hapticloc {

TemperedModel::TemperedModel(MeasurementModelPtr inner, double beta) : inner_(std::move(inner)), beta_(beta) {
  if (!inner_) throw ConfigError("tempered model: no model to temper");
  if (!(beta > 0.0 && beta <= 1.0)) throw ConfigError("likelihood power must lie in (0, 1]");
}

std::string TemperedModel::name() const {
  return beta_ == 1.0 ? inner_->name() : inner_->name() + "^" + std::to_string(beta_);
}

void TemperedModel::exact_log_likelihood(const double* xy, std::size_t n, double* out, ModelWorkspace& ws) const {
  inner_->exact_log_likelihood(xy, n, out, ws);
  for (std::size_t i = 0; i < n; ++i) out[i] *= beta_;  // -inf stays -inf (beta > 0)
}

void TemperedModel::node_log_likelihood(std::span<const std::uint32_t> nodes, double* out, ModelWorkspace& ws) const {
  inner_->node_log_likelihood(nodes, out, ws);
  for (std::size_t i = 0; i < nodes.size(); ++i) out[i] *= beta_;
}

}  // namespace hapticloc
