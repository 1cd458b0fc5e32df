#pragma once
// Measurement models selected by name (config files and the CLI). Every model is assembled from
// per-channel-group parts combined by a product (Eq. 8), so new channel sets need no new code.
#include <memory>
#include <string>
#include <vector>

#include "hapticloc/map/haptic_map.hpp"
#include "hapticloc/models/measurement_model.hpp"
#include "hapticloc/models/model_config.hpp"

namespace hapticloc {

/// Names accepted by make_model, in the paper's order.
std::vector<std::string> model_names();

/// Builds a model over `map`. Throws ConfigError for an unknown name (listing the valid ones), for
/// channels the model needs but the map lacks (naming them), or for a missing on-feature region or
/// hand description where "onoff" needs one.
MeasurementModelPtr make_model(const std::string& name, std::shared_ptr<const HapticMap> map,
                               const ModelConfig& config = {});

}  // namespace hapticloc
