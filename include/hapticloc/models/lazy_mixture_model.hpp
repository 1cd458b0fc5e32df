#pragma once
// The lazy Gaussian mixture of Section IV (Eq. 9) over a channel subset (one tactile sensor):
//   p(z | x) = eta * sum_i phi(x_i) N(z; z(x_i), Sigma_t),  phi(x_i) = N(x_i | x, Sigma_x),
// with eta = 1 / sum_i phi(x_i). Exact (ExactKernelMixture) without a lattice; on a lattice, the
// separable lattice evaluation (LatticeKernelMixture). Immutable; const calls are thread-safe.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hapticloc/map/haptic_map.hpp"
#include "hapticloc/models/exact_kernel_mixture.hpp"
#include "hapticloc/models/lattice_kernel_mixture.hpp"
#include "hapticloc/models/measurement_model.hpp"
#include "hapticloc/models/model_config.hpp"

namespace hapticloc {

class LazyMixtureModel final : public MeasurementModel {
 public:
  /// `params.sigma_t` must be resolved (> 0; see resolve_sigma_t). Throws ConfigError on empty or
  /// invalid channels or parameters. `per_channel`: Sigma_t = diag(sigma_t * w_c) with
  /// w_c = sigma_t_weights() (ModelConfig::gmm_sigma_t_per_channel), evaluated as the isotropic
  /// mixture over channels scaled by 1 / sqrt(w_c) plus the Jacobian -0.5 sum log w_c.
  LazyMixtureModel(std::shared_ptr<const HapticMap> map, std::vector<std::size_t> channels, KernelMixtureParams params,
                   std::optional<StateLattice> lattice = std::nullopt, std::string name = "lazy-mixture",
                   bool per_channel = false);

  /// From a ModelConfig: Sigma_x, Sigma_t (auto rule if <= 0), cutoff, k (fallback) and the lattice
  /// rule of ModelConfig::state_grid.
  LazyMixtureModel(std::shared_ptr<const HapticMap> map, std::vector<std::size_t> channels, const ModelConfig& config = {},
                   std::string name = "lazy-mixture");

  std::string name() const override { return name_; }
  const std::vector<std::size_t>& channels() const override { return sorted_channels_; }
  std::unique_ptr<ModelWorkspace> make_workspace() const override;
  const StateLattice* lattice() const override { return lattice_mix_ ? &lattice_mix_->lattice() : nullptr; }
  void prepare(const Measurement& z, ModelWorkspace& ws) const override;
  void exact_log_likelihood(const double* xy, std::size_t n, double* out, ModelWorkspace& ws) const override;
  void node_log_likelihood(std::span<const std::uint32_t> nodes, double* out, ModelWorkspace& ws) const override;
  bool has_cell_bound() const override { return lattice_mix_.has_value(); }
  void cell_log_likelihood_bound(std::span<const std::uint32_t> cells, double* out, ModelWorkspace& ws) const override;

  const ExactKernelMixture& mixture() const { return lattice_mix_ ? lattice_mix_->exact() : *exact_mix_; }
  const LatticeKernelMixture* lattice_mixture() const { return lattice_mix_ ? &*lattice_mix_ : nullptr; }
  double sigma_t() const { return mixture().params().sigma_t; }
  /// Per channel factors of Sigma_t (channels() order as given; all 1 unless per_channel).
  const std::vector<double>& sigma_t_weights() const { return weights_; }

 private:
  std::shared_ptr<const HapticMap> map_;
  std::vector<std::size_t> channels_, sorted_channels_;
  std::string name_;
  std::optional<ExactKernelMixture> exact_mix_;
  std::optional<LatticeKernelMixture> lattice_mix_;
  std::vector<double> weights_, inv_sqrt_w_;
  double log_jacobian_ = 0.0;  // -0.5 sum log w_c
};

/// Sigma_t's per channel factors w_c = v_c / mean v over `channels` (v_c: the corpus variance of
/// channel c; a constant channel, or a group of constant channels, gets 1).
std::vector<double> sigma_t_weights(const HapticMap& map, const std::vector<std::size_t>& channels);

/// Sigma_t for a channel group: `configured` if > 0, else the auto rule 0.01 * mean corpus variance
/// of the group's channels. Throws ConfigError if the auto value is 0 (all channels constant).
double resolve_sigma_t(const HapticMap& map, const std::vector<std::size_t>& channels, double configured);

}  // namespace hapticloc
