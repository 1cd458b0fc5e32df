#include "hapticloc/models/model_registry.hpp"

#include <algorithm>
#include <cmath>

#include "hapticloc/core/error.hpp"
#include "hapticloc/models/channel_groups.hpp"
#include "hapticloc/models/lazy_mixture_model.hpp"
#include "hapticloc/models/local_gaussian_model.hpp"
#include "hapticloc/models/on_off_mixture_model.hpp"
#include "hapticloc/models/product_model.hpp"

namespace hapticloc {

const std::vector<ModelRecipe>& model_recipes() {
  using P = PartKind;
  static const std::vector<ModelRecipe> table{
      {"proprio", {P::kProprioGaussian}, "local Gaussian over the proprioceptive channels (Eq. 4-5)"},
      {"proprio+tactile", {P::kProprioGaussian, P::kTactileGaussians}, "proprio x local Gaussian per tactile sensor (Eq. 6-8)"},
      {"proprio+tactile-gmm", {P::kProprioGaussian, P::kTactileMixtures}, "proprio x lazy mixture per tactile sensor (Eq. 9)"},
      {"proprio+tactile-gmm-onoff", {P::kProprioGaussian, P::kOnOffMixture}, "proprio x on-/off-feature hybrid (Eq. 10-12)"},
      {"tactile", {P::kTactileGaussians}, "local Gaussian per tactile sensor (Eq. 6-7)"},
      {"tactile-gmm", {P::kTactileMixtures}, "lazy mixture per tactile sensor (Eq. 9)"},
  };
  return table;
}

std::vector<std::string> model_names() {
  std::vector<std::string> out;
  for (const auto& r : model_recipes()) out.push_back(r.name);
  return out;
}

double neighbourhood_radius(const HapticMap& map, std::size_t k) {
  const std::size_t n = map.size();
  k = std::clamp<std::size_t>(k, 1, n);
  const std::size_t samples = std::min<std::size_t>(n, 512), stride = n / samples;
  std::vector<double> r;
  std::vector<std::uint32_t> idx;
  std::vector<double> dist;
  for (std::size_t s = 0; s < samples; ++s) {
    const auto i = static_cast<Eigen::Index>(s * stride);
    map.index().knn({map.states()(i, 0), map.states()(i, 1)}, k, idx, dist);
    if (!dist.empty()) r.push_back(dist.back());
  }
  if (r.empty()) return 0.0;
  std::nth_element(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(r.size() / 2), r.end());
  return r[r.size() / 2];
}

namespace {
bool has(const ModelRecipe& r, PartKind k) { return std::find(r.parts.begin(), r.parts.end(), k) != r.parts.end(); }
bool has_mixture(const ModelRecipe& r) { return has(r, PartKind::kTactileMixtures) || has(r, PartKind::kOnOffMixture); }

// Doubles per lattice node: the parts' tables plus one workspace (engine: value + stamp). Local
// Gaussians: mean + packed factor; mixtures 7: den and its log, the fallback index, and in the
// workspace the cell sums, the x-blurs of runs and of scattered nodes and their stamps (6.5).
double doubles_per_node(const ModelRecipe& r, const HapticMap& map, const ModelConfig& c) {
  double total = 2.0;  // engine: value + stamp
  for (PartKind k : r.parts) {
    if (k == PartKind::kProprioGaussian) {
      total += LocalGaussianModel::doubles_per_node(select_channels(map.channels(), c.proprio_channels, r.name).size());
    } else {
      for (const auto& g : tactile_groups(map.channels(), c.tactile_channels, r.name))
        total += k == PartKind::kTactileGaussians ? LocalGaussianModel::doubles_per_node(g.channels.size()) : 7.0;
    }
  }
  return total;
}
}  // namespace

std::optional<StateLattice> choose_lattice(const ModelRecipe& recipe, const HapticMap& map, const ModelConfig& c) {
  if (c.state_grid == 0.0) return std::nullopt;
  // Per group values: the lattice follows the finest part (the smallest k of a local Gaussian, the
  // smallest Sigma_x of a mixture).
  ModelConfig fine = c;
  bool first_g = true, first_m = true;
  for (const auto& g : model_groups(recipe, map.channels(), c)) {
    const ModelConfig gc = c.for_group(g.name);
    if (g.kind == PartKind::kProprioGaussian || g.kind == PartKind::kTactileGaussians) {
      fine.k = first_g ? gc.k : std::min(fine.k, gc.k);
      first_g = false;
    } else {
      fine.gmm_sigma_x = first_m ? gc.gmm_sigma_x : std::min(fine.gmm_sigma_x, gc.gmm_sigma_x);
      first_m = false;
    }
  }
  fine.groups.clear();
  return choose_lattice(map, fine, has(recipe, PartKind::kProprioGaussian) || has(recipe, PartKind::kTactileGaussians),
                        has_mixture(recipe), doubles_per_node(recipe, map, fine) * 8.0);
}

std::optional<StateLattice> choose_lattice(const HapticMap& map, const ModelConfig& c, bool gaussian, bool mixture,
                                           double bytes_per_node) {
  if (c.state_grid == 0.0) return std::nullopt;
  if (!std::isfinite(c.state_grid)) throw ConfigError("state_grid must be finite, got " + std::to_string(c.state_grid));
  const double r_k = gaussian ? neighbourhood_radius(map, c.k) : 0.0;
  const double mix_r = mixture ? c.gmm_cutoff_sigmas * std::sqrt(c.gmm_sigma_x) : 0.0;
  double h = c.state_grid;
  if (h < 0.0) {  // auto: fine enough for every part (docs/models.md)
    // A model with a mixture part: the mixture's kernel sets the posterior's smoothness, and the
    // lattice follows it (sqrt(sigma_x) / 4; measured: the local Gaussian parts then add < 0.6 nats
    // at the 95th percentile, tests/models/test_model_lattice.cpp). Local Gaussians alone: r_k / 4.
    h = std::numeric_limits<double>::infinity();
    if (mixture)
      h = 0.25 * std::sqrt(c.gmm_sigma_x);
    else if (gaussian && r_k > 0.0)
      h = 0.25 * r_k;
    if (!std::isfinite(h)) h = 0.01 * std::max(map.bounds().width(), map.bounds().height());
    if (!(h > 0.0)) return std::nullopt;  // degenerate map: exact
  }
  // Beyond the training states: particles injected over the map drift off it with the hand during a
  // swipe, and every state off the lattice costs an exact evaluation (a kNN query per part), so the
  // lattice extends a quarter of the map's extent past it, and at least the mixtures' window radius.
  const Box2 bb = map.bounds();
  const double margin = std::max({mix_r, 2.0 * r_k, 2.0 * h, 0.25 * std::max(bb.width(), bb.height())});
  const Box2 b = map.bounds();
  const double max_nodes = std::min(kMaxLatticeNodes, kMaxLatticeBytes / std::max(bytes_per_node, 8.0));
  for (int attempt = 0; attempt < 64; ++attempt) {
    if (auto lat = StateLattice::covering(b, h, margin, max_nodes)) return lat;
    if (c.state_grid > 0.0) break;  // an explicit spacing is not coarsened silently
    h *= 1.25;
  }
  if (c.state_grid > 0.0)
    throw ConfigError("state_grid = " + std::to_string(c.state_grid) + " gives a lattice over the limit of " +
                      std::to_string(static_cast<long>(max_nodes)) + " nodes on this map; use a larger spacing, or 0 for the exact path");
  return std::nullopt;
}

namespace {
using Parts = std::vector<MeasurementModelPtr>;

KernelMixtureParams mixture_params(const ModelConfig& c, std::size_t pairs) {
  return {c.gmm_sigma_x, c.gmm_sigma_t, c.gmm_cutoff_sigmas, std::min(std::max<std::size_t>(c.k, 1), pairs)};
}

// Each part with its own group's values (ModelConfig::for_group), in model_groups() order.
void add_parts(Parts& parts, PartKind kind, const std::string& name, const std::shared_ptr<const HapticMap>& map,
               const ModelConfig& c, const std::optional<StateLattice>& lat) {
  auto lg = [](const ModelConfig& g) { return LocalGaussianParams{g.k, g.floor_fraction}; };
  switch (kind) {
    case PartKind::kProprioGaussian:
      parts.push_back(std::make_shared<LocalGaussianModel>(map, select_channels(map->channels(), c.proprio_channels, name),
                                                           lg(c.for_group("prop")), lat, name + "/prop"));
      break;
    case PartKind::kTactileGaussians:
      // Eq. 6-7 per tactile sensor: the sensors are conditionally independent given state (Eq. 8
      // applied per sensor), which keeps each covariance small and well estimated from k neighbours.
      for (auto& g : tactile_groups(map->channels(), c.tactile_channels, name)) {
        const ModelConfig gc = c.for_group("tact." + g.sensor);
        parts.push_back(std::make_shared<LocalGaussianModel>(map, std::move(g.channels), lg(gc), lat, name + "/" + g.sensor));
      }
      break;
    case PartKind::kTactileMixtures:
      // Eq. 9 per tactile sensor, so the -gmm and -gmm-onoff models differ only by the off-feature lumping.
      for (auto& g : tactile_groups(map->channels(), c.tactile_channels, name)) {
        const ModelConfig gc = c.for_group("tact." + g.sensor);
        KernelMixtureParams p = mixture_params(gc, map->size());
        p.sigma_t = resolve_sigma_t(*map, g.channels, gc.gmm_sigma_t);
        parts.push_back(std::make_shared<LazyMixtureModel>(map, std::move(g.channels), p, lat, name + "/" + g.sensor,
                                                           gc.gmm_sigma_t_per_channel));
      }
      break;
    case PartKind::kOnOffMixture: {
      const ModelConfig gc = c.for_group("tact");
      OnOffParams p{mixture_params(gc, map->size()), gc.floor_fraction, c.on_feature, c.hand};
      parts.push_back(std::make_shared<OnOffMixtureModel>(
          map, tactile_groups(map->channels(), c.tactile_channels, name), p, lat, name + "/onoff"));
      break;
    }
  }
}
}  // namespace

std::vector<ModelGroup> model_groups(const ModelRecipe& recipe, const ChannelLayout& layout, const ModelConfig& c) {
  std::vector<ModelGroup> out;
  for (PartKind kind : recipe.parts) {
    if (kind == PartKind::kProprioGaussian) {
      out.push_back({"prop", kind, select_channels(layout, c.proprio_channels, recipe.name)});
    } else if (kind == PartKind::kOnOffMixture) {
      std::vector<std::size_t> all;
      for (const auto& g : tactile_groups(layout, c.tactile_channels, recipe.name))
        all.insert(all.end(), g.channels.begin(), g.channels.end());
      out.push_back({"tact", kind, std::move(all)});
    } else {
      for (auto& g : tactile_groups(layout, c.tactile_channels, recipe.name))
        out.push_back({"tact." + g.sensor, kind, std::move(g.channels)});
    }
  }
  return out;
}

MeasurementModelPtr make_model(const std::string& name, std::shared_ptr<const HapticMap> map,
                               const ModelConfig& config) {
  const auto& table = model_recipes();
  const auto it = std::find_if(table.begin(), table.end(), [&](const ModelRecipe& r) { return r.name == name; });
  if (it == table.end()) {
    std::string list;
    for (const auto& r : table) list += (list.empty() ? "" : ", ") + r.name;
    throw ConfigError("unknown model '" + name + "'; valid models: " + list);
  }
  if (!map) throw ConfigError("model '" + name + "': no map");
  if (config.k == 0 || config.k > map->size())
    throw ConfigError("model '" + name + "': k = " + std::to_string(config.k) + " must be between 1 and the map size " +
                      std::to_string(map->size()));
  for (const auto& [group, v] : config.groups)
    if (v.k && (*v.k == 0 || *v.k > map->size()))
      throw ConfigError("model '" + name + "': k = " + std::to_string(*v.k) + " of group '" + group +
                        "' must be between 1 and the map size " + std::to_string(map->size()));
  const auto lat = choose_lattice(*it, *map, config);
  Parts parts;
  for (PartKind kind : it->parts) add_parts(parts, kind, name, map, config, lat);
  return std::make_shared<ProductModel>(name, std::move(parts));
}

}  // namespace hapticloc
