#include "hapticloc/filter/particle_filter.hpp"
#include "hapticloc/core/error.hpp"
#include "hapticloc/models/model_registry.hpp"
#include "models/synthetic.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <map>
#include <utility>
#include <vector>

namespace hapticloc {
namespace {

// z = x + v, v ~ N(0, R), R = r [[1, rho], [rho, 1]]: the linear-Gaussian measurement of the Kalman
// reference. rho != 0 makes the posterior's cross-covariance non-zero.
class LinearGaussianModel final : public MeasurementModel {
 public:
  explicit LinearGaussianModel(double r, double rho = 0.0) : r_(r), rho_(rho) {}
  std::string name() const override { return "linear-gaussian"; }
  const std::vector<std::size_t>& channels() const override { return channels_; }
  void prepare(const Measurement& z, ModelWorkspace&) const override { z_ = z; }
  void exact_log_likelihood(const double* xy, std::size_t n, double* out, ModelWorkspace&) const override {
    const double det1 = 1.0 - rho_ * rho_;
    for (std::size_t i = 0; i < n; ++i) {
      const double dx = z_[0] - xy[2 * i], dy = z_[1] - xy[2 * i + 1];
      out[i] = -0.5 * (dx * dx - 2 * rho_ * dx * dy + dy * dy) / (r_ * det1) - std::log(2 * M_PI * r_ * std::sqrt(det1));
    }
  }

 private:
  double r_, rho_;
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
void run_pair(std::size_t particles, std::uint64_t seed, KalmanResult& kf, Estimate& pf, double rho = 0.0) {
  const double q = 0.0004, r = 0.01;
  Eigen::Matrix2d R;
  R << r, rho * r, rho * r, r;
  const Eigen::Matrix2d L = R.llt().matrixL();
  const Box2 prior{0.0, 0.0, 2.0, 2.0};
  FilterConfig cfg;
  cfg.particles = particles;
  cfg.process_var = q;
  cfg.inject_fraction = 0.0;  // pure SIR: injection is not part of the linear-Gaussian model
  cfg.seed = seed;
  ParticleFilter filter(std::make_shared<LinearGaussianModel>(r, rho), prior, cfg);
  Rng world(1234);  // the same trajectory for every particle count
  std::normal_distribution<double> n01(0.0, 1.0);
  Eigen::Vector2d x(0.7, 1.3);
  kf.mean = Eigen::Vector2d(1.0, 1.0);
  kf.cov = Eigen::Matrix2d::Identity() * (4.0 / 12.0);
  const Point2 u{0.011, 0.002};
  for (int t = 0; t < 30; ++t) {
    x += Eigen::Vector2d(u.x, u.y) + std::sqrt(q) * Eigen::Vector2d(n01(world), n01(world));
    Measurement z = x + L * Eigen::Vector2d(n01(world), n01(world));
    // The PF's first step predicts from its prior as well, so the KF predicts every step.
    kf.mean += Eigen::Vector2d(u.x, u.y);
    kf.cov += q * Eigen::Matrix2d::Identity();
    const Eigen::Matrix2d k = kf.cov * (kf.cov + R).inverse();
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

// Correlated measurement noise (rho = 0.8): the posterior's cross-covariance is a large fraction of its
// variances, so an estimate whose cov_xy is wrong or stuck at 0 fails here.
TEST(ParticleFilter, CrossCovarianceMatchesTheKalmanFilterWhereItIsNonZero) {
  const int seeds = 4;
  double kf_xy = 0.0, pf_xy = 0.0, kf_xx = 0.0;
  for (int s = 0; s < seeds; ++s) {
    KalmanResult kf;
    Estimate pf;
    run_pair(20000, 300 + s, kf, pf, 0.8);
    kf_xy += kf.cov(0, 1) / seeds;
    kf_xx += kf.cov(0, 0) / seeds;
    pf_xy += pf.cov_xy / seeds;
    EXPECT_NEAR(pf.mean.x, kf.mean[0], 0.01);
    EXPECT_NEAR(pf.mean.y, kf.mean[1], 0.01);
  }
  ASSERT_GT(kf_xy, 0.3 * kf_xx) << "the reference problem must have a clearly non-zero cross-covariance";
  EXPECT_NEAR(pf_xy, kf_xy, 0.15 * kf_xy);
}

// log_evidence = log p(z_t | z_{1:t-1}) ~ log of the mean likelihood over the (equally weighted,
// resampled and predicted) particles the step weighted: checked against that sum computed here.
TEST(ParticleFilter, LogEvidenceIsTheLogMeanLikelihoodOfTheWeightedParticles) {
  auto model = std::make_shared<LinearGaussianModel>(0.05);
  FilterConfig cfg;
  cfg.particles = 500;
  cfg.seed = 4;
  ParticleFilter filter(model, {0.0, 0.0, 2.0, 2.0}, cfg);
  Eigen::VectorXd ll(500);
  for (int t = 0; t < 5; ++t) {
    const Measurement z = (Measurement(2) << 1.0 + 0.01 * t, 0.8).finished();
    const Estimate e = filter.step({0.01, 0.0}, z);
    model->log_likelihood(filter.particles(), z, ll);
    const double m = ll.maxCoeff();
    const double want = m + std::log((ll.array() - m).exp().mean());
    EXPECT_NEAR(e.log_evidence, want, 1e-9) << "step " << t;
    // The normalized weights are the likelihoods over their sum.
    for (Eigen::Index i = 0; i < 500; i += 50) EXPECT_NEAR(filter.log_weights()[i], ll[i] - want - std::log(500.0), 1e-9);
  }
  // A constant likelihood c: the evidence is c whatever the particles.
  ParticleFilter flat(std::make_shared<ConstantModel>(-3.25), {0.0, 0.0, 2.0, 2.0}, cfg);
  EXPECT_NEAR(flat.step({0, 0}, Measurement::Zero(2)).log_evidence, -3.25, 1e-12);
  EXPECT_NEAR(flat.step({0, 0}, Measurement::Zero(2)).log_evidence, -3.25, 1e-12);
}

// A sharp likelihood (thousands of nats across the prior): the weights below exp(-708) of the best,
// which the filter sets to 0 instead of taking their subnormal exp (libmvec's slow lanes), change
// no estimate: mean, covariance, ESS and evidence as from the exact weights, in long double.
TEST(ParticleFilter, WeightsFarBelowTheBestChangeNoEstimate) {
  auto model = std::make_shared<LinearGaussianModel>(2e-4);
  FilterConfig cfg;
  cfg.particles = 20000;
  cfg.seed = 6;
  ParticleFilter filter(model, {0.0, 0.0, 2.0, 2.0}, cfg);
  const Measurement z = (Measurement(2) << 1.1, 0.9).finished();
  Eigen::VectorXd ll(20000);
  for (int t = 0; t < 3; ++t) {
    const Estimate e = filter.step({0.0, 0.0}, z);
    model->log_likelihood(filter.particles(), z, ll);
    const double m = ll.maxCoeff();
    std::size_t floored = 0;
    long double sw = 0, s2 = 0, mx = 0, my = 0;
    for (Eigen::Index i = 0; i < ll.size(); ++i) {
      const long double w = std::exp(static_cast<long double>(ll[i] - m));
      floored += ll[i] - m < -708.0;
      sw += w, s2 += w * w, mx += w * filter.particles()(i, 0), my += w * filter.particles()(i, 1);
    }
    mx /= sw, my /= sw;
    long double sxx = 0, syy = 0;
    for (Eigen::Index i = 0; i < ll.size(); ++i) {
      const long double w = std::exp(static_cast<long double>(ll[i] - m));
      const long double dx = filter.particles()(i, 0) - mx, dy = filter.particles()(i, 1) - my;
      sxx += w * dx * dx, syy += w * dy * dy;
    }
    if (t == 0) {
      EXPECT_GT(floored, 1000u);  // the uniform prior: most particles far below the best
    }
    EXPECT_NEAR(e.mean.x, static_cast<double>(mx), 1e-13) << "step " << t;
    EXPECT_NEAR(e.mean.y, static_cast<double>(my), 1e-13) << "step " << t;
    EXPECT_NEAR(e.cov_xx, static_cast<double>(sxx / sw), 1e-12 * static_cast<double>(sxx / sw)) << "step " << t;
    EXPECT_NEAR(e.cov_yy, static_cast<double>(syy / sw), 1e-12 * static_cast<double>(syy / sw)) << "step " << t;
    EXPECT_NEAR(e.ess, static_cast<double>(sw * sw / s2), 1e-9 * e.ess) << "step " << t;
    EXPECT_NEAR(e.log_evidence, m + static_cast<double>(std::log(sw)) - std::log(20000.0), 1e-12) << "step " << t;
    for (Eigen::Index i = 0; i < ll.size(); i += 97) ASSERT_TRUE(std::isfinite(filter.log_weights()[i]));
  }
}

// predict_only moves the particles with the hand (Q = 0: exactly by u), keeps their weights and
// reports the estimate of the moved set.
TEST(ParticleFilter, PredictOnlyShiftsTheParticlesAndKeepsTheWeights) {
  FilterConfig cfg;
  cfg.particles = 100;
  cfg.process_var = 0.0;
  ParticleFilter filter(std::make_shared<LinearGaussianModel>(0.05), {0.0, 0.0, 2.0, 2.0}, cfg);
  filter.step({0, 0}, (Measurement(2) << 1.0, 1.0).finished());
  const StateMatrix before = filter.particles();
  const Eigen::VectorXd w = filter.log_weights();
  const Estimate e = filter.predict_only({0.25, -0.5});
  ASSERT_EQ(filter.particles().rows(), before.rows());
  for (Eigen::Index i = 0; i < before.rows(); ++i) {
    EXPECT_NEAR(filter.particles()(i, 0), before(i, 0) + 0.25, 1e-12);
    EXPECT_NEAR(filter.particles()(i, 1), before(i, 1) - 0.5, 1e-12);
  }
  EXPECT_EQ(filter.log_weights(), w);
  const Estimate want = estimate_from_particles(filter.particles(), w);
  EXPECT_NEAR(e.mean.x, want.mean.x, 1e-12);
  EXPECT_NEAR(e.mean.y, want.mean.y, 1e-12);
  EXPECT_NEAR(e.ess, want.ess, 1e-9);
  // With Q > 0 the cloud also spreads by Q per step (Eq. 1).
  FilterConfig noisy = cfg;
  noisy.process_var = 0.01;
  noisy.particles = 4000;
  ParticleFilter spread(std::make_shared<ConstantModel>(0.0), {1.0, 1.0, 1.0, 1.0}, noisy);  // a point prior
  Estimate s;
  for (int t = 0; t < 4; ++t) s = spread.predict_only({0.1, 0.0});
  EXPECT_NEAR(s.mean.x, 1.4, 0.02);
  EXPECT_NEAR(s.cov_xx, 0.04, 0.006);
  EXPECT_NEAR(s.cov_yy, 0.04, 0.006);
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

// Every particle re-drawn each step (no resampled rows): the step still moves the fresh draws.
TEST(ParticleFilter, FullInjectionRedrawsEveryParticleOverThePrior) {
  FilterConfig cfg;
  cfg.particles = 5000;
  cfg.inject_fraction = 1.0;
  cfg.process_var = 0.0;
  const Box2 prior{1.0, -2.0, 3.0, 0.0};
  ParticleFilter f(std::make_shared<ConstantModel>(0.0), prior, cfg);
  f.step({0.0, 0.0}, Measurement::Zero(1));
  const StateMatrix first = f.particles();
  f.step({0.5, 0.0}, Measurement::Zero(1));  // resamples none, injects all, then moves them by u
  const auto& p = f.particles();
  for (Eigen::Index i = 0; i < p.rows(); ++i) ASSERT_TRUE(prior.contains({p(i, 0) - 0.5, p(i, 1)})) << i;
  EXPECT_NEAR(p.col(0).mean(), 2.5, 0.05);
  EXPECT_NE(p(0, 0), first(0, 0) + 0.5);  // new draws, not the last step's set moved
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
  cfg.inject_fraction = 0.13;
  for (const double m : {-1.0, std::numeric_limits<double>::quiet_NaN()}) {
    cfg.negligible_nats = m;
    EXPECT_THROW(ParticleFilter(std::make_shared<ConstantModel>(0.0), {0, 0, 1, 1}, cfg), ConfigError);
  }
}

// negligible_nats: particles whose likelihood is more than 60 nats below the best one's may be
// weighted by a bound instead (the engine's cull); their weights stay below e^-60 either way, so a
// swipe's estimates are the exact ones to rounding, while the cull did happen.
TEST(ParticleFilter, NegligibleParticlesWeightedByABoundGiveTheSameEstimates) {
  const auto map = HapticMap::build(testing::synthetic_corpus(5));
  ModelConfig mc;
  mc.gmm_sigma_t = 0.0002;  // a sharp kernel: far particles are hundreds of nats below the best
  for (const char* name : {"tactile-gmm", "proprio+tactile-gmm"}) {
    const auto model = make_model(name, map, mc);
    FilterConfig exact, cull;
    exact.negligible_nats = std::numeric_limits<double>::infinity();
    exact.seed = cull.seed = 4;
    ParticleFilter a(model, map->bounds(), exact), b(model, map->bounds(), cull);
    Rng rng(9);
    const Point2 u{0.035, 0.0};
    double largest = 0.0;
    for (int t = 0; t < 40; ++t) {
      const Measurement z = testing::synthetic_measurement({0.3 + 0.035 * t, 1.0}, rng);
      const Estimate ea = a.step(u, z), eb = b.step(u, z);
      largest = std::max({largest, std::abs(ea.mean.x - eb.mean.x), std::abs(ea.mean.y - eb.mean.y),
                          std::abs(ea.cov_xx - eb.cov_xx), std::abs(ea.cov_yy - eb.cov_yy)});
      EXPECT_NEAR(ea.log_evidence, eb.log_evidence, 1e-9) << name << " step " << t;
    }
    EXPECT_LT(largest, 1e-9) << name;
    EXPECT_EQ(a.negligible_count(), 0u) << name;
    EXPECT_GT(b.negligible_count(), 40u) << name;  // more than one particle a step
  }
}

}  // namespace
}  // namespace hapticloc

namespace hapticloc {
namespace {

// Threads change nothing: every block of particles draws from its own stream of the step's seed.
// With Q = 0 and no injection a step copies resampled particles and moves them by u, so every new
// particle is an old one plus u and particle j has floor or ceil of n w_j copies (systematic
// resampling). Several blocks, weight on few particles: most blocks start inside one particle's run
// of copies, which a block must continue from the blocks before it (on any thread count).
TEST(ParticleFilterThreads, AStepCopiesEachParticleInProportionToItsWeight) {
  for (int threads : {1, 2}) {
    FilterConfig c;
    c.particles = 3 * ParticleFilter::kBlock + 17;
    c.process_var = 0.0;
    c.inject_fraction = 0.0;
    c.seed = 5;
    c.threads = threads;
    ParticleFilter pf(std::make_shared<LinearGaussianModel>(1e-5), {0, 0, 2, 2}, c);
    Measurement z(2);
    z << 0.6, 1.1;
    pf.step({0.0, 0.0}, z);
    const StateMatrix before = pf.particles();
    const Eigen::VectorXd w = pf.log_weights().array().exp();
    const Point2 u{0.001, -0.002};
    pf.step(u, z);
    const StateMatrix& after = pf.particles();
    std::map<std::pair<double, double>, Eigen::Index> index;
    for (Eigen::Index j = 0; j < before.rows(); ++j) index[{before(j, 0) + u.x, before(j, 1) + u.y}] = j;
    ASSERT_EQ(index.size(), static_cast<std::size_t>(before.rows()));  // distinct particles
    std::vector<double> copies(static_cast<std::size_t>(before.rows()), 0.0);
    for (Eigen::Index i = 0; i < after.rows(); ++i) {
      const auto it = index.find({after(i, 0), after(i, 1)});
      ASSERT_NE(it, index.end()) << "particle " << i << " is no old particle moved by u";
      copies[static_cast<std::size_t>(it->second)] += 1.0;
    }
    int heavy = 0;
    const double n = static_cast<double>(c.particles);
    for (Eigen::Index j = 0; j < before.rows(); ++j) {
      EXPECT_LT(std::abs(copies[static_cast<std::size_t>(j)] - n * w[j]), 1.0 + 1e-9) << "particle " << j;
      heavy += n * w[j] > static_cast<double>(ParticleFilter::kBlock);  // a run across a block boundary
    }
    EXPECT_GT(heavy, 0) << "no particle holds a run longer than a block";
  }
}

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
