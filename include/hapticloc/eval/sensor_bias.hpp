#pragma once
// Sensor drift compensation for the tasks (issue 12): a per-channel additive bias b between the
// day's measurements and the training day's, removed before the filter sees them (z - b).
//  - rezero: the paper's calibration before a run (Section IV-B: "resets the tension affine
//    offsets"): b = mean of a short off-feature sample minus the map's off-feature mean z_off (the
//    mean of Eq. 12).
//  - online: b estimated during filtering from the samples the current posterior puts off the
//    feature with probability >= gate: a running mean over the first `window` such samples, then an
//    exponential average with that window. The off-feature hypothesis makes the bias observable:
//    there the map predicts z_off whatever the state.
// Gains and shape changes are not modelled (they are left to the models' covariances).
#include <cstddef>
#include <string>

#include "hapticloc/core/types.hpp"

namespace hapticloc {

enum class Compensation { kNone, kRezero, kOnline };
/// "none", "rezero", "online"; ConfigError listing them otherwise.
Compensation compensation_by_name(const std::string& name);
const char* compensation_name(Compensation c);

class SensorBias {
 public:
  /// `z_off`: the map's off-feature mean per channel.
  explicit SensorBias(Eigen::VectorXd z_off, std::size_t window = 50, double gate = 0.99);

  /// Sets b from the mean of an off-feature sample (rows = measurements).
  void rezero(const MeasurementMatrix& off_feature_sample);
  /// One online update with measurement z if p_off >= gate; returns whether it updated.
  bool update(const Measurement& z, double p_off);
  /// z - b.
  Measurement apply(const Measurement& z) const { return z - bias_; }
  const Eigen::VectorXd& bias() const { return bias_; }
  std::size_t updates() const { return n_; }

 private:
  Eigen::VectorXd z_off_, bias_;
  std::size_t window_, n_ = 0;
  double gate_;
};

}  // namespace hapticloc
