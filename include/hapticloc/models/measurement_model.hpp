#pragma once
// The measurement-model interface (Eq. 2 weights). A model reads a fixed subset of the map's
// channels and scores a whole batch of particle states against one measurement, so per-measurement
// work (selecting channels, inverting a shared covariance) happens once per step, not per particle.
// Implementations are immutable after construction: const calls are safe from many threads.
#include <memory>
#include <string>
#include <vector>

#include "hapticloc/core/types.hpp"

namespace hapticloc {

class MeasurementModel {
 public:
  virtual ~MeasurementModel() = default;

  /// Registry name, e.g. "proprio", "proprio+tactile-gmm".
  virtual std::string name() const = 0;

  /// Indices into the map's ChannelLayout that this model reads.
  virtual std::vector<std::size_t> channels() const = 0;

  /// out(i) = log p(z | states.row(i)). `z` is a full measurement in map channel order, all finite.
  /// Results are finite or -infinity, never NaN. `out.size()` must equal `states.rows()`.
  virtual void log_likelihood(const StateMatrix& states, const Measurement& z,
                              Eigen::Ref<Eigen::VectorXd> out) const = 0;
};

using MeasurementModelPtr = std::shared_ptr<const MeasurementModel>;

}  // namespace hapticloc
