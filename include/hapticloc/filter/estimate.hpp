#pragma once
#include <cstddef>
#include <limits>
#include <span>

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

/// The same from linear weights w >= 0 (renormalized here). Summed per block of kMomentBlock
/// particles (weighted_moments), blocks combined in order (combine_moments), as the filter does;
/// allocates nothing up to 64 blocks.
Estimate estimate_from_weights(const StateMatrix& particles, const Eigen::Ref<const Eigen::VectorXd>& w);

/// Particles per block of estimate_from_weights: the filter forms each block's sums while the
/// block's weights and states are in cache, right after its weights.
inline constexpr std::size_t kMomentBlock = 4096;

/// Weighted sums of one block of particles: the total weight, the sum of squares, sum w x, the
/// weighted mean, the sums of w (x - mean)(x - mean)^T about it (two passes over the block, no
/// cancellation), and the first particle of the largest weight (index in the whole set).
struct WeightedMoments {
  double sw = 0.0, s2 = 0.0, wx = 0.0, wy = 0.0, mean_x = 0.0, mean_y = 0.0, sxx = 0.0, sxy = 0.0, syy = 0.0;
  double best = -std::numeric_limits<double>::infinity();
  std::size_t arg = 0;
};

/// The block of n particles `xy` (interleaved) with weights `w`; `first` is the index of its
/// first particle in the whole set.
WeightedMoments weighted_moments(const double* xy, const double* w, std::size_t n, std::size_t first);

/// The estimate of a set from its blocks' sums, in block order: centred sums shifted to the
/// overall mean (sum_b [S_b + sw_b (m_b - m)(m_b - m)^T], Chan et al.), every term of the
/// variances non-negative. One block gives its two-pass moments exactly. Empty if no weight.
Estimate combine_moments(const StateMatrix& particles, std::span<const WeightedMoments> blocks);

}  // namespace hapticloc
