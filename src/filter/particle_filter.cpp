#include "hapticloc/filter/particle_filter.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

#include "hapticloc/core/error.hpp"
#include "hapticloc/core/parallel.hpp"
#include "hapticloc/core/simd.hpp"
#include "hapticloc/core/vector_math.hpp"
#include "hapticloc/filter/resampling.hpp"

namespace hapticloc {

namespace {
constexpr double kNegInf = -std::numeric_limits<double>::infinity();
constexpr std::uint64_t kNoiseStream = 0, kInjectStream = 1;
// Weights below exp(-708) of the best are set to 0 (its exp would be subnormal or 0): libmvec takes
// a scalar path for such lanes, ~25x slower (1-6 % of 100,000 particles on a sharp likelihood), and
// a weight that small is absorbed by every sum it enters (the best weight is 1).
constexpr double kWeightFloor = -708.0;

typedef double v4d __attribute__((vector_size(32)));

// w[i] = max(ll[i] - mx, kWeightFloor): the weights' exponents (AVX2 lanes where the CPU has them).
// Returns whether some exponent was below the floor.
HAPTICLOC_SIMD_CLONES_NO_FMA
bool weight_exponents(const double* ll, double mx, double* w, std::size_t n) {
  typedef long long v4l __attribute__((vector_size(32)));
  const v4d m = {mx, mx, mx, mx}, f = {kWeightFloor, kWeightFloor, kWeightFloor, kWeightFloor};
  v4l below = {0, 0, 0, 0};
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    v4d v;
    std::memcpy(&v, ll + i, sizeof v);
    v -= m;
    const v4l lo = v < f;
    below |= lo;
    v = lo ? f : v;
    std::memcpy(w + i, &v, sizeof v);
  }
  bool any = (below[0] | below[1] | below[2] | below[3]) != 0;
  for (; i < n; ++i) {
    any = any || ll[i] - mx < kWeightFloor;
    w[i] = std::max(ll[i] - mx, kWeightFloor);
  }
  return any;
}

// w[i] = 0 where ll[i] - mx < kWeightFloor (its exp was taken at the floor).
HAPTICLOC_SIMD_CLONES_NO_FMA
void zero_floored_weights(const double* ll, double mx, double* w, std::size_t n) {
  const v4d m = {mx, mx, mx, mx}, f = {kWeightFloor, kWeightFloor, kWeightFloor, kWeightFloor}, zero = {};
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    v4d v, x;
    std::memcpy(&v, ll + i, sizeof v);
    std::memcpy(&x, w + i, sizeof x);
    x = v - m < f ? zero : x;
    std::memcpy(w + i, &x, sizeof x);
  }
  for (; i < n; ++i) w[i] = ll[i] - mx < kWeightFloor ? 0.0 : w[i];
}
}  // namespace

ParticleFilter::ParticleFilter(MeasurementModelPtr model, Box2 prior, FilterConfig config)
    : model_(std::move(model)), prior_(prior), config_(config), motion_{config.process_var}, rng_(config.seed) {
  if (!model_) throw ConfigError("particle filter needs a measurement model");
  if (config_.particles == 0) throw ConfigError("particle count must be at least 1");
  if (!(config_.process_var >= 0.0) || !std::isfinite(config_.process_var))
    throw ConfigError("process variance must be finite and >= 0");
  if (!(config_.inject_fraction >= 0.0 && config_.inject_fraction <= 1.0))
    throw ConfigError("inject fraction must lie in [0, 1]");
  if (!(prior_.width() >= 0.0 && prior_.height() >= 0.0) || !std::isfinite(prior_.width() + prior_.height()))
    throw ConfigError("prior region is empty or not finite");
  if (!(config_.negligible_nats >= 0.0)) throw ConfigError("negligible_nats must be >= 0 (+inf: no cull)");
  if (config_.threads < 1) config_.threads = 1;
  ws_ = model_->make_workspace();
  ws_->set_threads(config_.threads);
  ws_->negligible = config_.negligible_nats;
  const auto n = static_cast<Eigen::Index>(config_.particles);
  particles_.resize(n, 2);
  scratch_.resize(n, 2);
  log_w_.resize(n);
  log_lik_.resize(n);
  w_.resize(n);
  pick_.resize(config_.particles);
  block_sum_.resize((config_.particles + kBlock - 1) / kBlock);
  block_run_.resize(block_sum_.size());
  block_moments_.resize(block_sum_.size());
  reset();
}

void ParticleFilter::draw_uniform(double* xy, std::size_t n, FastRng& rng) const {
  const double w = prior_.width(), h = prior_.height();
  for (std::size_t i = 0; i < n; ++i) {
    xy[2 * i] = prior_.x_min + w * rng.uniform();
    xy[2 * i + 1] = prior_.y_min + h * rng.uniform();
  }
}

void ParticleFilter::reset() {
  const std::uint64_t seed = rng_();
  const std::size_t n = config_.particles, blocks = (n + kBlock - 1) / kBlock;
  for (std::size_t b = 0; b < blocks; ++b) {
    FastRng r(seed, 2 * b + kInjectStream);
    const std::size_t lo = b * kBlock, len = std::min(kBlock, n - lo);
    draw_uniform(particles_.data() + 2 * lo, len, r);
  }
  log_w_.setConstant(-std::log(static_cast<double>(n)));
  log_w_stale_ = false;
  fresh_ = true;
}

void ParticleFilter::set_prior(const Box2& prior) {
  if (!(prior.width() >= 0.0 && prior.height() >= 0.0) || !std::isfinite(prior.width() + prior.height()))
    throw ConfigError("prior region is empty or not finite");
  prior_ = prior;
}

void ParticleFilter::reset(std::uint64_t seed) {
  rng_.seed_with(seed);
  reset();
}

void ParticleFilter::predict(Point2 u, std::uint64_t step_seed) {
  // Eq. 1, 3, per block of particles with the block's own noise stream.
  const std::size_t n = config_.particles;
  const auto blocks = static_cast<long>((n + kBlock - 1) / kBlock);
  parallel_for(blocks, config_.threads, [&](long b) {
    const std::size_t lo = static_cast<std::size_t>(b) * kBlock, len = std::min(kBlock, n - lo);
    FastRng r(step_seed, 2 * static_cast<std::uint64_t>(b) + kNoiseStream);
    motion_.predict(particles_.data() + 2 * lo, len, u, r);
  });
}

void ParticleFilter::resample_and_predict(Point2 u, std::uint64_t step_seed) {
  // Resample (SIR) n - m particles by weight, then re-draw m uniformly over the prior so the set
  // never collapses onto one mode (Section III-B: 13 % per step), then predict (Eq. 1, 3). Per block
  // of kBlock particles, all three while the block's rows are in cache: one pass over the set
  // instead of three. The same rows as systematic_resample_rows then predict().
  const std::size_t n = config_.particles;
  const auto m = static_cast<std::size_t>(std::llround(config_.inject_fraction * static_cast<double>(n)));
  const std::size_t kept = n - m;
  // w_ holds the last step's (or predict_only's) weights, summing to w_sum_: no second exp pass.
  const double u0 = FastRng(step_seed, ~0ULL).uniform();
  systematic_resample_starts(std::span<const double>(w_.data(), n), w_sum_, u0, kept, pick_);
  // Each block's first row continues the running maximum of the blocks before it (a maximum per
  // block, then over blocks in order), so blocks copy independently, on any number of threads.
  const auto blocks = static_cast<long>((n + kBlock - 1) / kBlock);
  parallel_for(blocks, config_.threads, [&](long b) {
    const std::size_t lo = static_cast<std::size_t>(b) * kBlock;
    block_run_[static_cast<std::size_t>(b)] = max_resampling_start(pick_, lo, std::max(lo, std::min(lo + kBlock, kept)));
  });
  std::uint32_t run = 0;
  for (auto& r : block_run_) r = std::exchange(run, std::max(run, r));  // max over the blocks before
  const double* src = particles_.data();
  double* dst = scratch_.data();
  parallel_for(blocks, config_.threads, [&](long b) {
    const auto bu = static_cast<std::size_t>(b);
    const std::size_t lo = bu * kBlock, hi = std::min(lo + kBlock, n);
    gather_resampled_rows(pick_, lo, std::min(hi, kept), block_run_[bu], src, dst);
    const std::size_t inject_lo = std::max(lo, kept);  // injected particles: [kept, n), per block stream
    if (inject_lo < hi) {
      FastRng r(step_seed, 2 * bu + kInjectStream);
      draw_uniform(dst + 2 * inject_lo, hi - inject_lo, r);
    }
    FastRng r(step_seed, 2 * bu + kNoiseStream);
    motion_.predict(dst + 2 * lo, hi - lo, u, r);
  });
  particles_.swap(scratch_);
}

Estimate ParticleFilter::step(Point2 u, const Measurement& z) {
  const std::size_t n = config_.particles;
  const std::uint64_t step_seed = rng_();
  resampled_ = !fresh_;
  if (fresh_)
    predict(u, step_seed);
  else
    resample_and_predict(u, step_seed);
  fresh_ = false;
  model_->log_likelihood(particles_, z, log_lik_, *ws_);
  // Eq. 2. Before this measurement every weight is 1/n (a reset or a resampling came first), so the
  // posterior log weights are log_lik - logsumexp(log_lik) and the evidence is logsumexp - log n. One
  // exp pass; w_ (unnormalized, summing to w_sum_) is reused by the estimate and the next
  // resampling. The model's values are finite or -inf, so no NaN and no +inf reach the weights.
  // Per block of kBlock particles (threads over blocks), the block sums added in block order: the
  // same values for any thread count. The log weights are formed only when asked for (log_weights()).
  const double mx = log_lik_.maxCoeff();
  double evidence = kNegInf;
  if (mx > kNegInf) {
    const auto blocks = static_cast<long>((n + kBlock - 1) / kBlock);
    parallel_for(blocks, config_.threads, [&](long b) {
      const auto lo = static_cast<Eigen::Index>(static_cast<std::size_t>(b) * kBlock);
      const auto len = static_cast<Eigen::Index>(std::min(kBlock, n - static_cast<std::size_t>(lo)));
      auto w = w_.segment(lo, len);
      const bool floored = weight_exponents(log_lik_.data() + lo, mx, w.data(), static_cast<std::size_t>(len));
      exp_inplace(w.data(), static_cast<std::size_t>(len));
      if (floored) zero_floored_weights(log_lik_.data() + lo, mx, w.data(), static_cast<std::size_t>(len));
      block_sum_[static_cast<std::size_t>(b)] = w.sum();
      // The estimate's sums of this block while its weights and states are in cache.
      block_moments_[static_cast<std::size_t>(b)] = weighted_moments(
          particles_.data() + 2 * lo, w.data(), static_cast<std::size_t>(len), static_cast<std::size_t>(lo));
    });
    w_sum_ = block_sum_[0];  // >= 1: the maximum contributes exp(0)
    for (long b = 1; b < blocks; ++b) w_sum_ += block_sum_[static_cast<std::size_t>(b)];
    lse_ = mx + std::log(w_sum_);
    log_w_stale_ = true;
    evidence = lse_ - std::log(static_cast<double>(n));
  } else {
    log_w_.setConstant(-std::log(static_cast<double>(n)));
    log_w_stale_ = false;
    w_.setConstant(1.0);
    w_sum_ = static_cast<double>(n);
    moments_of_weights();
  }
  Estimate e = combine_moments(particles_, block_moments_);
  e.log_evidence = evidence;
  if (!(evidence > kNegInf)) {
    // Every likelihood underflowed: keep the predicted particles with equal weights rather than
    // dividing by zero; the injection keeps exploring.
    e.recovered = true;
    ++underflows_;
  }
  return e;
}

Estimate ParticleFilter::predict_only(Point2 u) {
  predict(u, rng_());
  Estimate e = finish_estimate();
  e.log_evidence = 0.0;
  return e;
}

const Eigen::VectorXd& ParticleFilter::log_weights() const {
  if (log_w_stale_) {
    log_w_ = log_lik_.array() - lse_;
    log_w_stale_ = false;
  }
  return log_w_;
}

Estimate ParticleFilter::finish_estimate() {
  log_weights();  // materialize before reading log_w_
  w_ = log_w_.array().exp();
  w_sum_ = w_.sum();
  moments_of_weights();
  return combine_moments(particles_, block_moments_);
}

void ParticleFilter::moments_of_weights() {
  const std::size_t n = config_.particles;
  const auto blocks = static_cast<long>(block_moments_.size());
  parallel_for(blocks, config_.threads, [&](long b) {
    const std::size_t lo = static_cast<std::size_t>(b) * kBlock, len = std::min(kBlock, n - lo);
    block_moments_[static_cast<std::size_t>(b)] = weighted_moments(particles_.data() + 2 * lo, w_.data() + lo, len, lo);
  });
}

}  // namespace hapticloc
