#pragma once
// The on-feature / off-feature model of Section IV-A (Eq. 10-12). Each tactile sensor s sits at
// A_s(x) = x + o_s (HandGeometry offset from the thumb). With the delta approximation of Eq. 11 the
// likelihood is a product over sensors of P(z_s | A_s(x)):
//   A_s(x) on-feature:  Eq. 9 over the training pairs whose own sensor position x_i + o_s is
//                       on-feature. phi depends on |(x_i + o_s) - (x + o_s)| = |x_i - x|, so this is
//                       the lazy mixture over that subset of training states;
//   A_s(x) off-feature: one Gaussian N(z_s; z_off, Sigma_off) (Eq. 12), sample mean and covariance
//                       (1/n) over every training pair with x_i + o_s off-feature, Sigma_off floored
//                       like the local Gaussians; factored once at construction.
// Both branches are densities in z_s, so on- and off-feature particles compete fairly. On a lattice
// the branch is chosen per node (the interpolation blends across the region's boundary within one
// lattice cell). Immutable; const calls are thread-safe.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hapticloc/core/region.hpp"
#include "hapticloc/map/haptic_map.hpp"
#include "hapticloc/models/channel_groups.hpp"
#include "hapticloc/models/exact_kernel_mixture.hpp"
#include "hapticloc/models/lattice_kernel_mixture.hpp"
#include "hapticloc/models/measurement_model.hpp"
#include "hapticloc/models/model_config.hpp"

namespace hapticloc {

struct OnOffParams {
  KernelMixtureParams mixture;   ///< sigma_t <= 0: the auto rule per sensor (resolve_sigma_t)
  double floor_fraction = 0.05;  ///< Sigma_off's floor, as the local Gaussians'
  std::optional<Region> on_feature;  ///< overrides the map's region
  std::optional<HandGeometry> hand;  ///< overrides the map's hand
};

class OnOffMixtureModel final : public MeasurementModel {
 public:
  /// One entry per tactile sensor in `groups` (see tactile_groups). Throws ConfigError if the region
  /// is missing or empty, the hand is missing or lacks a sensor's offset, or a sensor has no
  /// on-feature or no off-feature training pair.
  OnOffMixtureModel(std::shared_ptr<const HapticMap> map, std::vector<ChannelGroup> groups, OnOffParams params,
                    std::optional<StateLattice> lattice = std::nullopt, std::string name = "onoff-mixture");

  /// From a ModelConfig (Sigma_x, Sigma_t, cutoff, k, floor, region and hand overrides, lattice rule).
  OnOffMixtureModel(std::shared_ptr<const HapticMap> map, std::vector<ChannelGroup> groups, const ModelConfig& config = {},
                    std::string name = "onoff-mixture");

  std::string name() const override { return name_; }
  const std::vector<std::size_t>& channels() const override { return channels_; }
  std::unique_ptr<ModelWorkspace> make_workspace() const override;
  const StateLattice* lattice() const override { return lattice_ ? &*lattice_ : nullptr; }
  void prepare(const Measurement& z, ModelWorkspace& ws) const override;
  void reserve(std::size_t n, ModelWorkspace& ws) const override;
  void exact_log_likelihood(const double* xy, std::size_t n, double* out, ModelWorkspace& ws) const override;
  void node_log_likelihood(std::span<const std::uint32_t> nodes, double* out, ModelWorkspace& ws) const override;

  struct Sensor {
    ChannelGroup group;
    Point2 offset;                                ///< o_s
    std::optional<ExactKernelMixture> on;         ///< Eq. 9 over on-feature pairs (exact)
    std::optional<LatticeKernelMixture> on_lattice;  ///< the same on the lattice
    Eigen::VectorXd off_mean;                     ///< z_off (Eq. 12)
    Eigen::MatrixXd off_cov;                      ///< Sigma_off including the floor
    Eigen::MatrixXd off_lower;                    ///< its Cholesky factor
    double off_log_c = 0.0;                       ///< -(log|Sigma_off| + d log 2 pi) / 2
    std::size_t on_count = 0, off_count = 0;
    std::vector<std::uint64_t> on_node_bits;      ///< on a lattice, bit per node: A_s(node) on-feature
    bool on_node(std::uint32_t node) const { return (on_node_bits[node >> 6] >> (node & 63)) & 1u; }
    const ExactKernelMixture& mixture() const { return on_lattice ? on_lattice->exact() : *on; }
  };
  const std::vector<Sensor>& sensors() const { return sensors_; }
  const Region& region() const { return region_; }

 private:
  std::shared_ptr<const HapticMap> map_;
  std::string name_;
  Region region_;
  std::optional<StateLattice> lattice_;
  std::vector<Sensor> sensors_;
  std::vector<std::size_t> channels_;
};

}  // namespace hapticloc
