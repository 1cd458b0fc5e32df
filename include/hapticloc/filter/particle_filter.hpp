#pragma once
// The SIR particle filter of Section III-B (Eq. 1-3), assembled from a motion model, a measurement
// model, systematic resampling and a uniform injector (13 % of particles re-drawn over the prior
// region every step, so the set never collapses onto one mode). Weights live in log space.
// Not thread-safe (it owns its RNG and scratch); the measurement model it shares is.
#include <cstdint>
#include <vector>

#include "hapticloc/core/types.hpp"
#include "hapticloc/filter/estimate.hpp"
#include "hapticloc/filter/motion_model.hpp"
#include "hapticloc/models/measurement_model.hpp"

namespace hapticloc {

struct FilterConfig {
  std::size_t particles = 75;       ///< paper: 75
  double process_var = 0.0004;      ///< Q = diag(process_var), inches^2 (paper: 0.0004)
  double inject_fraction = 0.13;    ///< fraction re-drawn uniformly over the prior each step (paper: 13 %)
  std::uint64_t seed = 1;
};

class ParticleFilter {
 public:
  /// `prior` is the region particles are drawn from at reset and at injection (inches).
  ParticleFilter(MeasurementModelPtr model, Box2 prior, FilterConfig config);

  /// Redraws all particles uniformly over the prior with equal weights (start of a swipe).
  void reset();
  /// Reseeds the filter's RNG, then reset(): each swipe of a log starts from a seed derived from the
  /// run seed and the swipe, so results do not depend on the order swipes are processed in.
  void reset(std::uint64_t seed);

  /// One SIR step: resample by the current weights and inject uniform particles, predict by the hand
  /// displacement u (Eq. 1, 3), weight by the measurement likelihood (Eq. 2). Returns the estimate.
  Estimate step(Point2 u, const Measurement& z);

  /// Prediction only, for a row whose measurement is unusable (NaN channel): the belief moves with
  /// the hand and spreads, weights are kept.
  Estimate predict_only(Point2 u);

  const StateMatrix& particles() const { return particles_; }
  const Eigen::VectorXd& log_weights() const { return log_w_; }
  const FilterConfig& config() const { return config_; }
  const Box2& prior() const { return prior_; }
  std::size_t underflow_count() const { return underflows_; }

 private:
  void draw_uniform(Eigen::Index begin, Eigen::Index end);

  MeasurementModelPtr model_;
  Box2 prior_;
  FilterConfig config_;
  GaussianMotionModel motion_;
  Rng rng_;
  StateMatrix particles_;
  StateMatrix scratch_;
  Eigen::VectorXd log_w_;
  Eigen::VectorXd log_lik_;
  std::vector<std::size_t> indices_;
  std::size_t underflows_ = 0;
  bool fresh_ = true;
};

}  // namespace hapticloc
