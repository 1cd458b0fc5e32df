#pragma once
#include "hapticloc/core/types.hpp"

namespace hapticloc {

/// The filter's belief summary after one step.
struct Estimate {
  Point2 mean;                       ///< weighted mean of the particles (inches)
  double cov_xx = 0, cov_xy = 0, cov_yy = 0;  ///< weighted covariance (inches^2)
  Point2 max_weight;                 ///< the highest-weight particle
  double ess = 0;                    ///< effective sample size before resampling
  double log_evidence = 0;           ///< log p(z_t | z_{1:t-1}) estimate; -inf if every particle underflowed
  bool recovered = false;            ///< true if every likelihood underflowed and weights were reset
  double trace() const { return cov_xx + cov_yy; }
};

/// Weighted mean, covariance and argmax of `particles` under normalized log weights.
Estimate estimate_from_particles(const StateMatrix& particles, const Eigen::Ref<const Eigen::VectorXd>& normalized_log_w);

/// The same from linear weights w >= 0 (renormalized here); the filter's allocation-free path.
Estimate estimate_from_weights(const StateMatrix& particles, const Eigen::Ref<const Eigen::VectorXd>& w);

}  // namespace hapticloc
