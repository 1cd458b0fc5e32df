#include "hapticloc/models/lazy_mixture_model.hpp"

#include <cmath>

#include "hapticloc/core/error.hpp"
#include "model_common.hpp"

namespace hapticloc {

double resolve_sigma_t(const HapticMap& map, const std::vector<std::size_t>& channels, double configured) {
  if (configured > 0.0) return configured;
  double var = 0.0;
  for (std::size_t c : channels) {
    const double s = map.channel_std()(static_cast<Eigen::Index>(c));
    var += s * s;
  }
  var /= static_cast<double>(std::max<std::size_t>(1, channels.size()));
  // Auto rule: kernel std = 10 % of the typical channel spread. For unit-norm 8-vectors (channel
  // variance ~ 1/8) this gives ~0.0012, close to the paper's 0.001.
  const double st = 0.01 * var;
  if (!(st > 0.0) || !std::isfinite(st))
    throw ConfigError("gmm_sigma_t = auto needs channels that vary over the corpus, but every selected channel is "
                      "constant; set gmm_sigma_t > 0 explicitly");
  return st;
}

LazyMixtureModel::LazyMixtureModel(std::shared_ptr<const HapticMap> map, std::vector<std::size_t> channels,
                                   const ModelConfig& config, std::string name)
    : map_(map ? std::move(map) : throw ConfigError("model '" + name + "': no map")),
      channels_((detail::check_channels(*map_, channels, name), std::move(channels))),
      name_(std::move(name)),
      mixture_(map_->states(), detail::gather_columns(map_->measurements(), channels_),
               KernelMixtureParams{config.gmm_sigma_x, resolve_sigma_t(*map_, channels_, config.gmm_sigma_t),
                                   config.gmm_cutoff_sigmas, std::min(std::max<std::size_t>(config.k, 1), map_->size()),
                                   config.state_grid}) {}

void LazyMixtureModel::log_likelihood(const StateMatrix& states, const Measurement& z,
                                      Eigen::Ref<Eigen::VectorXd> out) const {
  detail::check_call(*map_, channels_, states, z, out.size(), name_);
  const Eigen::VectorXd zs = detail::gather(z, channels_);
  KernelMixture::Scratch scratch;
  mixture_.prepare(zs.data(), scratch);  // always, so results do not depend on the batch size
  for (Eigen::Index i = 0; i < states.rows(); ++i)
    out(i) = mixture_.log_density({states(i, 0), states(i, 1)}, zs.data(), scratch);
}

}  // namespace hapticloc
