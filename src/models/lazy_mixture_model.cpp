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

std::vector<double> sigma_t_weights(const HapticMap& map, const std::vector<std::size_t>& channels) {
  std::vector<double> w;
  double mean = 0.0;
  for (std::size_t c : channels) {
    const double s = map.channel_std()(static_cast<Eigen::Index>(c));
    w.push_back(s * s);
    mean += s * s;
  }
  mean /= static_cast<double>(std::max<std::size_t>(1, channels.size()));
  for (double& v : w) v = mean > 0.0 && v > 0.0 && std::isfinite(v / mean) ? v / mean : 1.0;
  return w;
}

LazyMixtureModel::LazyMixtureModel(std::shared_ptr<const HapticMap> map, std::vector<std::size_t> channels,
                                   KernelMixtureParams params, std::optional<StateLattice> lattice, std::string name,
                                   bool per_channel)
    : map_(map ? std::move(map) : throw ConfigError("model '" + name + "': no map")),
      channels_((detail::check_channels(*map_, channels, name), std::move(channels))), name_(std::move(name)) {
  sorted_channels_ = channels_;
  std::sort(sorted_channels_.begin(), sorted_channels_.end());
  weights_ = per_channel ? hapticloc::sigma_t_weights(*map_, channels_) : std::vector<double>(channels_.size(), 1.0);
  for (double w : weights_) inv_sqrt_w_.push_back(1.0 / std::sqrt(w)), log_jacobian_ -= 0.5 * std::log(w);
  const bool scaled = std::any_of(weights_.begin(), weights_.end(), [](double w) { return w != 1.0; });
  // Sigma_t = diag(sigma_t * w_c) is the isotropic kernel over the pairs' channels divided by
  // sqrt(w_c) (the query is scaled alike in prepare()); the shared map and its index serve both.
  std::vector<double> divisors;
  if (scaled)
    for (double w : weights_) divisors.push_back(std::sqrt(w));
  ExactKernelMixture exact(map_, channels_, {}, params, divisors);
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
                       map ? choose_lattice(*map, config, false, true, 8.0 * 9.0) : std::nullopt, name,
                       config.gmm_sigma_t_per_channel) {}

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
    ws.zs(static_cast<Eigen::Index>(j)) = z(static_cast<Eigen::Index>(channels_[j])) * inv_sqrt_w_[j];
  if (lattice_mix_) lattice_mix_->prepare(ws.zs.data(), ws.lattice);
}

void LazyMixtureModel::exact_log_likelihood(const double* xy, std::size_t n, double* out, ModelWorkspace& base) const {
  auto& ws = static_cast<Workspace&>(base);
  auto& scratch = lattice_mix_ ? ws.lattice.exact : ws.exact;
  for (std::size_t r = 0; r < n; ++r)
    out[r] = mixture().log_density({xy[2 * r], xy[2 * r + 1]}, ws.zs.data(), scratch) + log_jacobian_;
}

void LazyMixtureModel::node_log_likelihood(std::span<const std::uint32_t> nodes, double* out, ModelWorkspace& base) const {
  lattice_mix_->at_nodes(nodes, out, static_cast<Workspace&>(base).lattice);
  if (log_jacobian_ != 0.0)
    for (std::size_t i = 0; i < nodes.size(); ++i) out[i] += log_jacobian_;
}

void LazyMixtureModel::cell_log_likelihood_bound(std::span<const std::uint32_t> cells, double* out,
                                                 ModelWorkspace& base) const {
  lattice_mix_->bounds_at_cells(cells, out, static_cast<Workspace&>(base).lattice);
  if (log_jacobian_ != 0.0)
    for (std::size_t i = 0; i < cells.size(); ++i) out[i] += log_jacobian_;
}

}  // namespace hapticloc
