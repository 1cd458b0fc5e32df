#include "hapticloc/filter/particle_filter.hpp"
#include "hapticloc/core/error.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>

namespace hapticloc {
namespace {

// z = x + v, v ~ N(0, r I): the linear-Gaussian measurement of the Kalman reference.
class LinearGaussianModel final : public MeasurementModel {
 public:
  explicit LinearGaussianModel(double r) : r_(r) {}
  std::string name() const override { return "linear-gaussian"; }
  const std::vector<std::size_t>& channels() const override { return channels_; }
  void prepare(const Measurement& z, ModelWorkspace&) const override { z_ = z; }
  void exact_log_likelihood(const double* xy, std::size_t n, double* out, ModelWorkspace&) const override {
    for (std::size_t i = 0; i < n; ++i) {
      const double dx = z_[0] - xy[2 * i], dy = z_[1] - xy[2 * i + 1];
      out[i] = -0.5 * (dx * dx + dy * dy) / r_ - std::log(2 * M_PI * r_);
    }
  }

 private:
  double r_;
  std::vector<std::size_t> channels_{0, 1};
  mutable Eigen::Vector2d z_;  // test model: single-threaded
};

class ConstantModel final : public MeasurementModel {
 public:
  explicit ConstantModel(double v) : v_(v) {}
  std::string name() const override { return "constant"; }
  const std::vector<std::size_t>& channels() const override { return channels_; }
  void prepare(const Measurement&, ModelWorkspace&) const override {}
  void exact_log_likelihood(const double*, std::size_t n, double* out, ModelWorkspace&) const override {
    std::fill_n(out, n, v_);
  }

 private:
  double v_;
  std::vector<std::size_t> channels_;
};

struct KalmanResult {
  Eigen::Vector2d mean;
  Eigen::Matrix2d cov;
};

// Runs the exact Kalman filter and the particle filter on the same simulated 2-D trajectory.
// The KF prior matches the first moments of the PF's uniform prior; after 30 informative steps the
// prior's shape no longer matters.
void run_pair(std::size_t particles, std::uint64_t seed, KalmanResult& kf, Estimate& pf) {
  const double q = 0.0004, r = 0.01;
  const Box2 prior{0.0, 0.0, 2.0, 2.0};
  FilterConfig cfg;
  cfg.particles = particles;
  cfg.process_var = q;
  cfg.inject_fraction = 0.0;  // pure SIR: injection is not part of the linear-Gaussian model
  cfg.seed = seed;
  ParticleFilter filter(std::make_shared<LinearGaussianModel>(r), prior, cfg);
  Rng world(1234);  // the same trajectory for every particle count
  std::normal_distribution<double> n01(0.0, 1.0);
  Eigen::Vector2d x(0.7, 1.3);
  kf.mean = Eigen::Vector2d(1.0, 1.0);
  kf.cov = Eigen::Matrix2d::Identity() * (4.0 / 12.0);
  const Point2 u{0.011, 0.002};
  for (int t = 0; t < 30; ++t) {
    x += Eigen::Vector2d(u.x, u.y) + std::sqrt(q) * Eigen::Vector2d(n01(world), n01(world));
    Measurement z = x + std::sqrt(r) * Eigen::Vector2d(n01(world), n01(world));
    // The PF's first step predicts from its prior as well, so the KF predicts every step.
    kf.mean += Eigen::Vector2d(u.x, u.y);
    kf.cov += q * Eigen::Matrix2d::Identity();
    const Eigen::Matrix2d k = kf.cov * (kf.cov + r * Eigen::Matrix2d::Identity()).inverse();
    kf.mean += k * (z - kf.mean);
    kf.cov = (Eigen::Matrix2d::Identity() - k) * kf.cov;
    pf = filter.step(u, z);
  }
}

TEST(ParticleFilter, ApproachesKalmanFilterAsParticlesGrow) {
  double err_small = 0.0, err_large = 0.0, cov_err_large = 0.0;
  const int seeds = 4;
  for (int s = 0; s < seeds; ++s) {
    KalmanResult kf;
    Estimate pf;
    run_pair(50, 100 + s, kf, pf);
    err_small += std::hypot(pf.mean.x - kf.mean[0], pf.mean.y - kf.mean[1]) / seeds;
    run_pair(20000, 200 + s, kf, pf);
    err_large += std::hypot(pf.mean.x - kf.mean[0], pf.mean.y - kf.mean[1]) / seeds;
    cov_err_large += (std::abs(pf.cov_xx - kf.cov(0, 0)) + std::abs(pf.cov_yy - kf.cov(1, 1))) /
                     (kf.cov(0, 0) + kf.cov(1, 1)) / seeds;
    EXPECT_NEAR(pf.cov_xy, kf.cov(0, 1), 0.2 * kf.cov(0, 0));
  }
  // Posterior std is ~0.02 in here: 20000 particles put the mean within a small fraction of it.
  EXPECT_LT(err_large, 0.004);
  EXPECT_LT(err_large, 0.5 * err_small);
  EXPECT_LT(cov_err_large, 0.15);
}

TEST(ParticleFilter, IsReproducibleFromItsSeed) {
  KalmanResult kf;
  Estimate a, b, c;
  run_pair(200, 9, kf, a);
  run_pair(200, 9, kf, b);
  run_pair(200, 10, kf, c);
  EXPECT_EQ(a.mean, b.mean);
  EXPECT_NE(a.mean, c.mean);
}

TEST(ParticleFilter, ResetDrawsUniformlyOverThePrior) {
  FilterConfig cfg;
  cfg.particles = 4000;
  const Box2 prior{1.0, -2.0, 3.0, 0.0};
  ParticleFilter f(std::make_shared<ConstantModel>(0.0), prior, cfg);
  const auto& p = f.particles();
  for (Eigen::Index i = 0; i < p.rows(); ++i) EXPECT_TRUE(prior.contains({p(i, 0), p(i, 1)}));
  EXPECT_NEAR(p.col(0).mean(), 2.0, 0.05);
  EXPECT_NEAR(p.col(1).mean(), -1.0, 0.05);
}

TEST(ParticleFilter, UnderflowForEveryParticleRecoversWithoutNaN) {
  FilterConfig cfg;
  ParticleFilter f(std::make_shared<ConstantModel>(-std::numeric_limits<double>::infinity()), {0, 0, 1, 1}, cfg);
  for (int t = 0; t < 5; ++t) {
    const Estimate e = f.step({0.01, 0.0}, Measurement::Zero(2));
    EXPECT_TRUE(e.recovered);
    EXPECT_TRUE(std::isfinite(e.mean.x) && std::isfinite(e.mean.y) && std::isfinite(e.trace()));
  }
  EXPECT_EQ(f.underflow_count(), 5u);
  for (Eigen::Index i = 0; i < f.log_weights().size(); ++i) EXPECT_TRUE(std::isfinite(f.log_weights()[i]));
}

TEST(ParticleFilter, NaNLikelihoodsNeverReachTheEstimate) {
  FilterConfig cfg;
  ParticleFilter f(std::make_shared<ConstantModel>(std::numeric_limits<double>::quiet_NaN()), {0, 0, 1, 1}, cfg);
  const Estimate e = f.step({0.0, 0.0}, Measurement::Zero(2));
  EXPECT_TRUE(std::isfinite(e.mean.x) && std::isfinite(e.mean.y));
}

TEST(ParticleFilter, KidnappedStateIsRecoveredThroughInjection) {
  // Well-localized filter; the true state jumps by 1 in. Injection (13 %) must bring it back.
  FilterConfig cfg;
  cfg.seed = 5;
  ParticleFilter f(std::make_shared<LinearGaussianModel>(0.01), {0, 0, 3, 3}, cfg);
  Measurement z(2);
  z << 1.0, 1.0;
  for (int t = 0; t < 20; ++t) f.step({0, 0}, z);
  z << 2.0, 1.5;  // kidnapped
  int recovered_at = -1;
  for (int t = 0; t < 60; ++t) {
    const Estimate e = f.step({0, 0}, z);
    if (std::hypot(e.mean.x - 2.0, e.mean.y - 1.5) < 0.1) {
      recovered_at = t;
      break;
    }
  }
  EXPECT_GE(recovered_at, 0);
  EXPECT_LE(recovered_at, 20);
}

TEST(ParticleFilter, RejectsInvalidConfiguration) {
  FilterConfig cfg;
  cfg.particles = 0;
  EXPECT_THROW(ParticleFilter(std::make_shared<ConstantModel>(0.0), {0, 0, 1, 1}, cfg), ConfigError);
  cfg.particles = 10;
  cfg.inject_fraction = 1.5;
  EXPECT_THROW(ParticleFilter(std::make_shared<ConstantModel>(0.0), {0, 0, 1, 1}, cfg), ConfigError);
}

}  // namespace
}  // namespace hapticloc

namespace hapticloc {
namespace {

// Threads change nothing: every block of particles draws from its own stream of the step's seed.
TEST(ParticleFilterThreads, IdenticalResultsForAnyThreadCount) {
  auto model = std::make_shared<LinearGaussianModel>(0.05);
  std::vector<Estimate> runs[2];
  for (int t : {1, 2}) {
    FilterConfig c;
    c.particles = 3 * ParticleFilter::kBlock + 17;  // several blocks and a partial one
    c.seed = 21;
    c.threads = t;
    ParticleFilter pf(model, {0, 0, 2, 2}, c);
    Measurement z(2);
    for (int s = 0; s < 6; ++s) {
      z << 1.0 + 0.05 * s, 0.7;
      runs[t - 1].push_back(pf.step({0.05, 0.0}, z));
    }
  }
  for (std::size_t s = 0; s < runs[0].size(); ++s) {
    EXPECT_EQ(runs[0][s].mean.x, runs[1][s].mean.x);
    EXPECT_EQ(runs[0][s].mean.y, runs[1][s].mean.y);
    EXPECT_EQ(runs[0][s].cov_xy, runs[1][s].cov_xy);
    EXPECT_EQ(runs[0][s].ess, runs[1][s].ess);
  }
}

}  // namespace
}  // namespace hapticloc
