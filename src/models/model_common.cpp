#include "model_common.hpp"

#include <cmath>
#include <set>

#include "hapticloc/core/error.hpp"

namespace hapticloc::detail {

void check_channels(const HapticMap& map, const std::vector<std::size_t>& channels, const std::string& model) {
  if (channels.empty()) throw ConfigError("model '" + model + "': no channels selected");
  std::set<std::size_t> seen;
  for (std::size_t c : channels) {
    if (c >= map.channels().size())
      throw ConfigError("model '" + model + "': channel index " + std::to_string(c) + " is outside the map's " +
                        std::to_string(map.channels().size()) + " channels");
    if (!seen.insert(c).second)
      throw ConfigError("model '" + model + "': channel '" + map.channels().names()[c] + "' selected twice");
  }
}

void check_measurement(const HapticMap& map, const std::vector<std::size_t>& channels, const Measurement& z,
                       const std::string& model) {
  if (z.size() != static_cast<Eigen::Index>(map.channels().size()))
    throw ConfigError("model '" + model + "': measurement has " + std::to_string(z.size()) +
                      " values, the map has " + std::to_string(map.channels().size()) + " channels");
  for (std::size_t c : channels)
    if (!std::isfinite(z(static_cast<Eigen::Index>(c))))
      throw ConfigError("model '" + model + "': measurement channel '" + map.channels().names()[c] +
                        "' is not finite (skip such rows with a prediction-only step)");
}

MeasurementMatrix gather_columns(const MeasurementMatrix& z, const std::vector<std::size_t>& channels,
                                 const std::vector<std::uint32_t>& rows) {
  const Eigen::Index n = rows.empty() ? z.rows() : static_cast<Eigen::Index>(rows.size());
  MeasurementMatrix out(n, static_cast<Eigen::Index>(channels.size()));
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index r = rows.empty() ? i : static_cast<Eigen::Index>(rows[static_cast<std::size_t>(i)]);
    for (std::size_t j = 0; j < channels.size(); ++j)
      out(i, static_cast<Eigen::Index>(j)) = z(r, static_cast<Eigen::Index>(channels[j]));
  }
  return out;
}

}  // namespace hapticloc::detail
