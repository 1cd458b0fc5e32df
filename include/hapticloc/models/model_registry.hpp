#pragma once
// Measurement models selected by name (config files and the CLI). Every model is assembled from
// per-channel-group parts combined by a product (Eq. 8), so new channel sets need no new code.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hapticloc/core/region.hpp"
#include "hapticloc/map/haptic_map.hpp"
#include "hapticloc/models/measurement_model.hpp"

namespace hapticloc {

struct ModelConfig {
  std::size_t k = 30;                       ///< neighbours for the local Gaussians (Eq. 4-7)
  /// Covariance floor of the local Gaussians: (floor_fraction * corpus std of channel c)^2 is added
  /// to the diagonal of every local covariance, so a degenerate neighbourhood is never singular.
  double floor_fraction = 0.05;
  std::string proprio_channels = "prop.*";  ///< selector (ChannelLayout::select)
  std::string tactile_channels = "tact.*";  ///< selector; grouped per sensor where a model needs it
  double gmm_sigma_x = 0.0075;              ///< Sigma_x = diag(gmm_sigma_x), inches^2 (Eq. 9)
  double gmm_sigma_t = 0.001;               ///< Sigma_t = diag(gmm_sigma_t), channel units^2 (Eq. 9)
  std::optional<Region> on_feature;         ///< overrides the map sidecar's region (Eq. 10-12)
  std::optional<HandGeometry> hand;         ///< overrides the map sidecar's hand (Eq. 11)
};

/// Names accepted by make_model, in the paper's order.
std::vector<std::string> model_names();

/// Builds a model over `map`. Throws ConfigError for an unknown name (listing the valid ones), for
/// channels the model needs but the map lacks (naming them), or for a missing on-feature region or
/// hand description where "onoff" needs one.
MeasurementModelPtr make_model(const std::string& name, std::shared_ptr<const HapticMap> map,
                               const ModelConfig& config = {});

}  // namespace hapticloc
