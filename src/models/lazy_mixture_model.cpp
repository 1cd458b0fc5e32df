#include "hapticloc/models/lazy_mixture_model.hpp"

#include <algorithm>
#include <cmath>

#include "hapticloc/core/error.hpp"
#include "hapticloc/models/model_registry.hpp"
#include "model_common.hpp"

namespace hapticloc {

namespace {
struct Workspace final : ModelWorkspace {
  Eigen::VectorXd zs;
  ExactKernelMixture::Scratch exact;
  LatticeKernelMixture::Scratch lattice;
};
}  // namespace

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
                                   KernelMixtureParams params, std::optional<StateLattice> lattice, std::string name)
    : map_(map ? std::move(map) : throw ConfigError("model '" + name + "': no map")),
      channels_((detail::check_channels(*map_, channels, name), std::move(channels))), name_(std::move(name)) {
  sorted_channels_ = channels_;
  std::sort(sorted_channels_.begin(), sorted_channels_.end());
  ExactKernelMixture exact(map_, channels_, {}, params);
  if (lattice)
    lattice_mix_.emplace(std::move(exact), *lattice);
  else
    exact_mix_.emplace(std::move(exact));
}

namespace {
KernelMixtureParams params_from(const HapticMap& map, const std::vector<std::size_t>& ch, const ModelConfig& c) {
  return {c.gmm_sigma_x, resolve_sigma_t(map, ch, c.gmm_sigma_t), c.gmm_cutoff_sigmas,
          std::min(std::max<std::size_t>(c.k, 1), map.size())};
}
}  // namespace

LazyMixtureModel::LazyMixtureModel(std::shared_ptr<const HapticMap> map, std::vector<std::size_t> channels,
                                   const ModelConfig& config, std::string name)
    : LazyMixtureModel(map, channels,
                       (map ? params_from(*map, (detail::check_channels(*map, channels, name), channels), config)
                            : throw ConfigError("model '" + name + "': no map")),
                       map ? choose_lattice(*map, config, false, true, 8.0 * 9.0) : std::nullopt, name) {}

std::unique_ptr<ModelWorkspace> LazyMixtureModel::make_workspace() const {
  auto ws = std::make_unique<Workspace>();
  ws->zs.resize(static_cast<Eigen::Index>(channels_.size()));
  if (lattice_mix_)
    ws->lattice = lattice_mix_->make_scratch();
  else
    ws->exact = exact_mix_->make_scratch();
  return ws;
}

void LazyMixtureModel::prepare(const Measurement& z, ModelWorkspace& base) const {
  auto& ws = static_cast<Workspace&>(base);
  detail::check_measurement(*map_, channels_, z, name_);
  for (std::size_t j = 0; j < channels_.size(); ++j)
    ws.zs(static_cast<Eigen::Index>(j)) = z(static_cast<Eigen::Index>(channels_[j]));
  if (lattice_mix_) lattice_mix_->prepare(ws.zs.data(), ws.lattice);
}

void LazyMixtureModel::exact_log_likelihood(const double* xy, std::size_t n, double* out, ModelWorkspace& base) const {
  auto& ws = static_cast<Workspace&>(base);
  auto& scratch = lattice_mix_ ? ws.lattice.exact : ws.exact;
  for (std::size_t r = 0; r < n; ++r) out[r] = mixture().log_density({xy[2 * r], xy[2 * r + 1]}, ws.zs.data(), scratch);
}

void LazyMixtureModel::node_log_likelihood(std::span<const std::uint32_t> nodes, double* out, ModelWorkspace& base) const {
  lattice_mix_->at_nodes(nodes, out, static_cast<Workspace&>(base).lattice);
}

}  // namespace hapticloc
