#pragma once
// The lazy Gaussian mixture of Section IV (Eq. 9) over a channel subset:
//   p(z | x) = eta * sum_i phi(x_i) N(z; z(x_i), Sigma_t),  phi(x_i) = N(x_i | x, Sigma_x),
// with eta = 1 / sum_i phi(x_i), evaluated in log space (log-sum-exp) over the training states
// within the cutoff radius (ModelConfig::gmm_cutoff_sigmas); see KernelMixture and docs/models.md.
// Immutable; const calls are thread-safe.
#include <memory>
#include <string>
#include <vector>

#include "hapticloc/map/haptic_map.hpp"
#include "hapticloc/models/kernel_mixture.hpp"
#include "hapticloc/models/measurement_model.hpp"
#include "hapticloc/models/model_config.hpp"

namespace hapticloc {

class LazyMixtureModel final : public MeasurementModel {
 public:
  /// Uses config.gmm_sigma_x, gmm_sigma_t (<= 0: auto, see ModelConfig), gmm_cutoff_sigmas and k
  /// (fallback neighbours). Throws ConfigError on empty/invalid channels or parameters.
  LazyMixtureModel(std::shared_ptr<const HapticMap> map, std::vector<std::size_t> channels,
                   const ModelConfig& config = {}, std::string name = "lazy-mixture");

  std::string name() const override { return name_; }
  std::vector<std::size_t> channels() const override { return channels_; }
  void log_likelihood(const StateMatrix& states, const Measurement& z,
                      Eigen::Ref<Eigen::VectorXd> out) const override;

  const KernelMixture& mixture() const { return mixture_; }
  double sigma_t() const { return mixture_.params().sigma_t; }  ///< after the auto rule

 private:
  std::shared_ptr<const HapticMap> map_;
  std::vector<std::size_t> channels_;
  std::string name_;
  KernelMixture mixture_;
};

/// Sigma_t for a channel group: config value if > 0, else the auto rule 0.01 * mean corpus variance
/// of the group's channels. Throws ConfigError if the auto value is 0 (all channels constant).
double resolve_sigma_t(const HapticMap& map, const std::vector<std::size_t>& channels, double configured);

}  // namespace hapticloc
