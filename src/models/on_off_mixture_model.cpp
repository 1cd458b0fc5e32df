#include "hapticloc/models/on_off_mixture_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "hapticloc/core/error.hpp"
#include "hapticloc/models/gaussian.hpp"
#include "hapticloc/models/lazy_mixture_model.hpp"
#include "model_common.hpp"

namespace hapticloc {

OnOffMixtureModel::OnOffMixtureModel(std::shared_ptr<const HapticMap> map, std::vector<ChannelGroup> groups,
                                     const ModelConfig& config, std::string name)
    : map_(std::move(map)), name_(std::move(name)) {
  if (!map_) throw ConfigError("model '" + name_ + "': no map");
  if (groups.empty()) throw ConfigError("model '" + name_ + "': no tactile sensors selected");
  const std::string src = map_->source().empty() ? std::string("the map") : "map '" + map_->source() + "'";

  if (config.on_feature) {
    if (config.on_feature->empty())
      throw ConfigError("model '" + name_ + "': the on-feature region given in the model configuration is empty; "
                        "give at least one disc or box");
    region_ = *config.on_feature;
  } else if (!map_->meta().on_feature.empty()) {
    region_ = map_->meta().on_feature;
  } else {
    throw ConfigError("model '" + name_ + "' needs an on-feature region (Section IV-A), but " + src +
                      " has none: add the sidecar key 'on_feature' (discs and/or boxes) to the training corpus's "
                      "sidecar JSON and retrain");
  }

  const HandGeometry* hand = config.hand ? &*config.hand : (map_->meta().hand ? &*map_->meta().hand : nullptr);
  if (!hand)
    throw ConfigError("model '" + name_ + "' needs the hand geometry (tactile sensor offsets from the thumb, Eq. 11), "
                      "but " + src + " has none: add the sidecar key 'hand' to the training corpus's sidecar JSON and "
                      "retrain");
  std::string missing;
  for (const auto& g : groups)
    if (!hand->has(g.sensor)) missing += (missing.empty() ? "'" : ", '") + g.sensor + "'";
  if (!missing.empty())
    throw ConfigError("model '" + name_ + "': the hand geometry has no offset for tactile sensor(s) " + missing +
                      "; add them to 'hand' in the sidecar or to ModelConfig::hand");

  const StateMatrix& X = map_->states();
  for (auto& g : groups) {
    detail::check_channels(*map_, g.channels, name_);
    Sensor s;
    s.offset = hand->sensor_offsets.at(g.sensor);
    std::vector<std::uint32_t> on_rows, off_rows;
    for (Eigen::Index i = 0; i < X.rows(); ++i) {
      const Point2 a = Point2{X(i, 0), X(i, 1)} + s.offset;  // the training pair's own sensor position
      (region_.contains(a) ? on_rows : off_rows).push_back(static_cast<std::uint32_t>(i));
    }
    s.on_count = on_rows.size();
    s.off_count = off_rows.size();
    if (on_rows.empty() || off_rows.empty())
      throw ConfigError("model '" + name_ + "': no training state puts sensor '" + g.sensor + "' " +
                        (on_rows.empty() ? "on" : "off") + " the feature (offset " + std::to_string(s.offset.x) +
                        ", " + std::to_string(s.offset.y) + " in); check the on-feature region and the hand offsets");
    StateMatrix on_states(static_cast<Eigen::Index>(on_rows.size()), 2);
    for (std::size_t j = 0; j < on_rows.size(); ++j) on_states.row(static_cast<Eigen::Index>(j)) = X.row(on_rows[j]);
    const KernelMixtureParams p{config.gmm_sigma_x, resolve_sigma_t(*map_, g.channels, config.gmm_sigma_t),
                                config.gmm_cutoff_sigmas, std::min(std::max<std::size_t>(config.k, 1), on_rows.size()), config.state_grid};
    s.on.emplace(std::move(on_states), detail::gather_columns(map_->measurements(), g.channels, on_rows), p);
    // Eq. 12: one Gaussian over every off-feature training pair, floored like the local Gaussians.
    sample_moments(map_->measurements(), off_rows, g.channels, s.off_mean, s.off_cov);
    s.off_cov.diagonal() += variance_floor(map_->channel_std(), g.channels, config.floor_fraction);
    s.group = std::move(g);
    sensors_.push_back(std::move(s));
  }
}

std::vector<std::size_t> OnOffMixtureModel::channels() const {
  std::vector<std::size_t> out;
  for (const auto& s : sensors_) out.insert(out.end(), s.group.channels.begin(), s.group.channels.end());
  std::sort(out.begin(), out.end());
  return out;
}

void OnOffMixtureModel::log_likelihood(const StateMatrix& states, const Measurement& z,
                                       Eigen::Ref<Eigen::VectorXd> out) const {
  const auto chans = channels();
  detail::check_call(*map_, chans, states, z, out.size(), name_);
  out.setZero();
  KernelMixture::Scratch scratch;
  CholeskyGaussian gauss;
  for (const auto& s : sensors_) {
    const Eigen::VectorXd zs = detail::gather(z, s.group.channels);
    gauss.compute(s.off_cov);
    const double log_off = gauss.log_density(zs - s.off_mean);  // Eq. 12: the same for every off-feature particle
    s.on->prepare(zs.data(), scratch);
    for (Eigen::Index i = 0; i < states.rows(); ++i) {
      const Point2 x{states(i, 0), states(i, 1)};
      if (!std::isfinite(x.x) || !std::isfinite(x.y)) {
        out(i) = -std::numeric_limits<double>::infinity();
        continue;
      }
      // Eq. 11 with the delta approximation: the sensor sits at A(x) = x + o_s.
      out(i) += region_.contains(x + s.offset) ? s.on->log_density(x, zs.data(), scratch) : log_off;
    }
  }
}

}  // namespace hapticloc
