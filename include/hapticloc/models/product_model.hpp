#pragma once
// Conditional independence given state (Eq. 8, and Eq. 11 across sensors): the log-likelihood of
// a product model is the sum of its parts' log-likelihoods. Immutable; const calls are thread-safe.
#include <string>
#include <vector>

#include "hapticloc/models/measurement_model.hpp"

namespace hapticloc {

class ProductModel final : public MeasurementModel {
 public:
  /// At least one part, none null; throws ConfigError otherwise.
  ProductModel(std::string name, std::vector<MeasurementModelPtr> parts);

  std::string name() const override { return name_; }
  /// Union of the parts' channels, sorted.
  std::vector<std::size_t> channels() const override;
  void log_likelihood(const StateMatrix& states, const Measurement& z,
                      Eigen::Ref<Eigen::VectorXd> out) const override;

  const std::vector<MeasurementModelPtr>& parts() const { return parts_; }

 private:
  std::string name_;
  std::vector<MeasurementModelPtr> parts_;
};

}  // namespace hapticloc
