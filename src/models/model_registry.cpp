#include "hapticloc/models/model_registry.hpp"

#include <algorithm>

#include "hapticloc/core/error.hpp"
#include "hapticloc/models/channel_groups.hpp"
#include "hapticloc/models/lazy_mixture_model.hpp"
#include "hapticloc/models/local_gaussian_model.hpp"
#include "hapticloc/models/on_off_mixture_model.hpp"
#include "hapticloc/models/product_model.hpp"

namespace hapticloc {

std::vector<std::string> model_names() {
  return {"proprio", "proprio+tactile", "proprio+tactile-gmm", "proprio+tactile-gmm-onoff", "tactile", "tactile-gmm"};
}

namespace {
using Parts = std::vector<MeasurementModelPtr>;

MeasurementModelPtr proprio_part(const std::string& name, const std::shared_ptr<const HapticMap>& map,
                                 const ModelConfig& c) {
  return std::make_shared<LocalGaussianModel>(map, select_channels(map->channels(), c.proprio_channels, name), c.k,
                                              c.floor_fraction, name + "/prop", c.state_grid);
}

// Eq. 6-7 per tactile sensor: the sensors are conditionally independent given state (Eq. 8 applied
// per sensor), which keeps each covariance small (d = channels of one sensor) and well estimated
// from k = 30 neighbours.
void add_tactile_gaussians(Parts& parts, const std::string& name, const std::shared_ptr<const HapticMap>& map,
                           const ModelConfig& c) {
  for (auto& g : tactile_groups(map->channels(), c.tactile_channels, name))
    parts.push_back(std::make_shared<LocalGaussianModel>(map, std::move(g.channels), c.k, c.floor_fraction,
                                                         name + "/" + g.sensor, c.state_grid));
}

// Eq. 9 per tactile sensor, so the -gmm and -gmm-onoff models differ only by the off-feature lumping.
void add_tactile_mixtures(Parts& parts, const std::string& name, const std::shared_ptr<const HapticMap>& map,
                          const ModelConfig& c) {
  for (auto& g : tactile_groups(map->channels(), c.tactile_channels, name))
    parts.push_back(std::make_shared<LazyMixtureModel>(map, std::move(g.channels), c, name + "/" + g.sensor));
}

MeasurementModelPtr product(const std::string& name, Parts parts) {
  return std::make_shared<ProductModel>(name, std::move(parts));
}
}  // namespace

MeasurementModelPtr make_model(const std::string& name, std::shared_ptr<const HapticMap> map,
                               const ModelConfig& config) {
  const auto names = model_names();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    throw ConfigError("unknown model '" + name + "'; valid models: " + list);
  }
  if (!map) throw ConfigError("model '" + name + "': no map");
  Parts parts;
  if (name.rfind("proprio", 0) == 0) parts.push_back(proprio_part(name, map, config));
  if (name == "proprio+tactile" || name == "tactile") add_tactile_gaussians(parts, name, map, config);
  if (name == "proprio+tactile-gmm" || name == "tactile-gmm") add_tactile_mixtures(parts, name, map, config);
  if (name == "proprio+tactile-gmm-onoff")
    parts.push_back(std::make_shared<OnOffMixtureModel>(
        map, tactile_groups(map->channels(), config.tactile_channels, name), config, name + "/onoff"));
  return product(name, std::move(parts));
}

}  // namespace hapticloc
