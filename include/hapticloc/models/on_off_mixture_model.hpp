#pragma once
// The on-feature / off-feature model of Section IV-A (Eq. 10-12). Each tactile sensor s sits at
// A_s(x) = x + o_s (HandGeometry offset from the thumb). With the delta approximation of Eq. 11 the
// likelihood is a product over sensors of P(z_s | A_s(x)):
//   A_s(x) on-feature:  Eq. 9 over the training pairs whose own sensor position x_i + o_s is
//                       on-feature. phi depends on |(x_i + o_s) - (x + o_s)| = |x_i - x|, so this is
//                       the lazy mixture over that subset of training states;
//   A_s(x) off-feature: one Gaussian N(z_s; z_off, Sigma_off) (Eq. 12), sample mean and covariance
//                       (1/n) over every training pair with x_i + o_s off-feature, Sigma_off floored
//                       like the local Gaussians.
// Both branches are densities in z_s, so on- and off-feature particles compete fairly.
// Immutable; const calls are thread-safe.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hapticloc/core/region.hpp"
#include "hapticloc/map/haptic_map.hpp"
#include "hapticloc/models/channel_groups.hpp"
#include "hapticloc/models/kernel_mixture.hpp"
#include "hapticloc/models/measurement_model.hpp"
#include "hapticloc/models/model_config.hpp"

namespace hapticloc {

class OnOffMixtureModel final : public MeasurementModel {
 public:
  /// One entry per tactile sensor in `groups` (see tactile_groups). The region is
  /// config.on_feature, else map->meta().on_feature; the hand is config.hand, else
  /// map->meta().hand. Throws ConfigError if the region is missing or empty, the hand is missing or
  /// lacks a sensor's offset, or a sensor has no on-feature or no off-feature training pair.
  OnOffMixtureModel(std::shared_ptr<const HapticMap> map, std::vector<ChannelGroup> groups,
                    const ModelConfig& config = {}, std::string name = "onoff-mixture");

  std::string name() const override { return name_; }
  std::vector<std::size_t> channels() const override;
  void log_likelihood(const StateMatrix& states, const Measurement& z,
                      Eigen::Ref<Eigen::VectorXd> out) const override;

  struct Sensor {
    ChannelGroup group;
    Point2 offset;                      ///< o_s, inches
    std::optional<KernelMixture> on;    ///< Eq. 9 over on-feature training pairs
    Eigen::VectorXd off_mean;           ///< z_off (Eq. 12)
    Eigen::MatrixXd off_cov;            ///< Sigma_off including the floor
    std::size_t on_count = 0, off_count = 0;
  };
  const std::vector<Sensor>& sensors() const { return sensors_; }
  const Region& region() const { return region_; }

 private:
  std::shared_ptr<const HapticMap> map_;
  std::string name_;
  Region region_;
  std::vector<Sensor> sensors_;
};

}  // namespace hapticloc
