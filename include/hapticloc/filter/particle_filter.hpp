#pragma once
// The SIR particle filter of Section III-B (Eq. 1-3), assembled from a motion model, a measurement
// model (with its workspace), systematic resampling and a uniform injector (13 % of particles
// re-drawn over the prior region every step, so the set never collapses onto one mode). Weights
// live in log space. After the first step, a step allocates nothing.
// Randomness: a master FastRng seeded from FilterConfig::seed draws one seed per step; every block
// of kBlock particles draws its noise and injections from its own stream of that seed, so results
// are identical for any thread count. Not thread-safe (it owns its RNG and workspace); the
// measurement model it shares is.
#include <cstdint>
#include <memory>
#include <vector>

#include "hapticloc/core/random.hpp"
#include "hapticloc/core/types.hpp"
#include "hapticloc/filter/estimate.hpp"
#include "hapticloc/filter/motion_model.hpp"
#include "hapticloc/models/measurement_model.hpp"

namespace hapticloc {

struct FilterConfig {
  std::size_t particles = 75;       ///< paper: 75
  double process_var = 0.0004;      ///< Q = diag(process_var), map length unit^2 (paper: 0.0004 in^2)
  double inject_fraction = 0.13;    ///< fraction re-drawn uniformly over the prior each step (paper: 13 %)
  std::uint64_t seed = 1;
  int threads = 1;                  ///< OpenMP threads for the per-particle loops (results do not depend on it)
  /// Particles whose likelihood is more than this many nats below the best particle's may be weighted
  /// by an upper bound of it instead (ModelWorkspace::negligible): their normalized weights stay below
  /// e^-60 ~ 1e-26 either way, under a double's rounding of the weights' sum even at 10^6 particles.
  /// +inf: every likelihood exact.
  double negligible_nats = 60.0;
};

class ParticleFilter {
 public:
  static constexpr std::size_t kBlock = 4096;  ///< particles per random stream
  static_assert(kBlock == kMomentBlock, "the estimate's blocks are the filter's");

  /// `prior` is the region particles are drawn from at reset and at injection.
  ParticleFilter(MeasurementModelPtr model, Box2 prior, FilterConfig config);

  /// Redraws all particles uniformly over the prior with equal weights (start of a swipe).
  void reset();
  /// Reseeds the filter's RNG, then reset(): each swipe of a log starts from a seed derived from the
  /// run seed and the swipe, so results do not depend on the order swipes are processed in.
  void reset(std::uint64_t seed);
  /// Replaces the region of reset() and injection (ConfigError if empty or not finite); particles
  /// are untouched. A task whose prior travels with the hand moves it before each step.
  void set_prior(const Box2& prior);

  /// One SIR step: resample by the current weights and inject uniform particles, predict by the hand
  /// displacement u (Eq. 1, 3), weight by the measurement likelihood (Eq. 2). Returns the estimate.
  Estimate step(Point2 u, const Measurement& z);

  /// Prediction only, for a row whose measurement is unusable (NaN channel): the belief moves with
  /// the hand and spreads, weights are kept.
  Estimate predict_only(Point2 u);

  const StateMatrix& particles() const { return particles_; }
  /// Normalized log weights of the particles (formed on the first call after a step).
  const Eigen::VectorXd& log_weights() const;
  const FilterConfig& config() const { return config_; }
  const Box2& prior() const { return prior_; }
  std::size_t underflow_count() const { return underflows_; }
  /// Particle weights so far from a bound of a negligible likelihood (FilterConfig::negligible_nats).
  std::uint64_t negligible_count() const { return ws_->states_culled; }
  /// True if the last step resampled and re-drew particles (false on the first step of a swipe).
  bool resampled() const { return resampled_; }

 private:
  void draw_uniform(double* xy, std::size_t n, FastRng& rng) const;
  void predict(Point2 u, std::uint64_t step_seed);
  void resample_and_predict(Point2 u, std::uint64_t step_seed);
  Estimate finish_estimate();
  void moments_of_weights();  ///< block_moments_ from w_

  MeasurementModelPtr model_;
  std::unique_ptr<ModelWorkspace> ws_;
  Box2 prior_;
  FilterConfig config_;
  GaussianMotionModel motion_;
  FastRng rng_;
  StateMatrix particles_, scratch_;
  mutable Eigen::VectorXd log_w_;  ///< log_lik_ - lse_ once log_weights() forms it
  Eigen::VectorXd log_lik_, w_;
  std::vector<double> block_sum_;  ///< per kBlock particles: sum of w_ (fixed order for any thread count)
  double w_sum_ = 1.0;             ///< sum of w_
  double lse_ = 0.0;               ///< log-sum-exp of log_lik_ (the last step's)
  mutable bool log_w_stale_ = false;
  std::vector<std::uint32_t> pick_;       ///< resampling's scratch
  std::vector<std::uint32_t> block_run_;  ///< per block: the running maximum of pick_ before it
  std::vector<WeightedMoments> block_moments_;  ///< per block: the estimate's sums of w_
  std::size_t underflows_ = 0;
  bool fresh_ = true, resampled_ = false;
};

}  // namespace hapticloc
