#pragma once
// Private helpers of the models layer (not installed): argument checks shared by every model.
#include <string>
#include <vector>

#include "hapticloc/core/types.hpp"
#include "hapticloc/map/haptic_map.hpp"

namespace hapticloc::detail {

/// Throws ConfigError unless `channels` is non-empty, distinct and within the map's layout.
void check_channels(const HapticMap& map, const std::vector<std::size_t>& channels, const std::string& model);

/// Throws ConfigError unless z has one value per map channel and the model's channels are finite.
void check_measurement(const HapticMap& map, const std::vector<std::size_t>& channels, const Measurement& z,
                       const std::string& model);

/// Training measurements of `channels` (rows `rows`, or all if empty), contiguous row-major.
MeasurementMatrix gather_columns(const MeasurementMatrix& z, const std::vector<std::size_t>& channels,
                                 const std::vector<std::uint32_t>& rows = {});

}  // namespace hapticloc::detail
