#include "hapticloc/filter/particle_filter.hpp"

#include <algorithm>
#include <cmath>

#include "hapticloc/core/error.hpp"
#include "hapticloc/filter/resampling.hpp"

namespace hapticloc {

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
  const auto n = static_cast<Eigen::Index>(config_.particles);
  particles_.resize(n, 2);
  scratch_.resize(n, 2);
  log_w_.resize(n);
  log_lik_.resize(n);
  indices_.resize(config_.particles);
  reset();
}

void ParticleFilter::draw_uniform(Eigen::Index begin, Eigen::Index end) {
  std::uniform_real_distribution<double> ux(prior_.x_min, prior_.x_max), uy(prior_.y_min, prior_.y_max);
  for (Eigen::Index i = begin; i < end; ++i) {
    particles_(i, 0) = prior_.width() > 0 ? ux(rng_) : prior_.x_min;
    particles_(i, 1) = prior_.height() > 0 ? uy(rng_) : prior_.y_min;
  }
}

void ParticleFilter::reset() {
  draw_uniform(0, particles_.rows());
  log_w_.setConstant(-std::log(static_cast<double>(particles_.rows())));
  fresh_ = true;
}

void ParticleFilter::reset(std::uint64_t seed) {
  rng_.seed(seed);
  reset();
}

Estimate ParticleFilter::step(Point2 u, const Measurement& z) {
  const Eigen::Index n = particles_.rows();
  if (!fresh_) {
    // Resample (SIR), then re-draw a random subset uniformly over the prior so the set never
    // collapses onto one mode (Section III-B: 13 % per step).
    systematic_resample(log_w_, rng_, indices_);
    for (Eigen::Index i = 0; i < n; ++i) scratch_.row(i) = particles_.row(static_cast<Eigen::Index>(indices_[i]));
    particles_.swap(scratch_);
    const auto m = static_cast<Eigen::Index>(std::llround(config_.inject_fraction * static_cast<double>(n)));
    // Partial Fisher-Yates: the injected particles are a uniformly random subset.
    for (Eigen::Index i = 0; i < m; ++i) {
      std::uniform_int_distribution<Eigen::Index> pick(i, n - 1);
      const Eigen::Index j = pick(rng_);
      if (j != i) particles_.row(i).swap(particles_.row(j));
    }
    draw_uniform(0, m);
    log_w_.setConstant(-std::log(static_cast<double>(n)));
  }
  fresh_ = false;
  motion_.predict(particles_, u, rng_);  // Eq. 1, 3
  model_->log_likelihood(particles_, z, log_lik_);
  log_w_ += log_lik_;  // Eq. 2
  const double evidence = normalize_log_weights(log_w_);
  Estimate e = estimate_from_particles(particles_, log_w_);
  e.log_evidence = evidence;
  if (!std::isfinite(evidence) && evidence < 0) {
    // Every likelihood underflowed: keep the predicted particles with equal weights rather than
    // dividing by zero; the injection keeps exploring.
    e.recovered = true;
    ++underflows_;
  }
  return e;
}

Estimate ParticleFilter::predict_only(Point2 u) {
  motion_.predict(particles_, u, rng_);
  Estimate e = estimate_from_particles(particles_, log_w_);
  e.log_evidence = 0.0;
  return e;
}

}  // namespace hapticloc
