// estimate_from_particles against hand computations: weighted mean and covariance, the
// highest-weight particle, and the effective sample size 1 / sum(w_i^2) of the normalized weights.
#include "hapticloc/filter/estimate.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace hapticloc {
namespace {

// Three particles with weights 0.5, 0.25, 0.25 (given as normalized log weights).
struct Three {
  StateMatrix p{3, 2};
  Eigen::VectorXd log_w{3};
  Three() {
    p << 0.0, 0.0,  //
        2.0, 0.0,   //
        0.0, 4.0;
    log_w << std::log(0.25), std::log(0.5), std::log(0.25);
  }
};

TEST(EstimateFromParticles, WeightedMeanAndCovarianceByHand) {
  const Three t;
  const Estimate e = estimate_from_particles(t.p, t.log_w);
  // mean = 0.25 (0,0) + 0.5 (2,0) + 0.25 (0,4) = (1, 1)
  EXPECT_NEAR(e.mean.x, 1.0, 1e-12);
  EXPECT_NEAR(e.mean.y, 1.0, 1e-12);
  // deviations (-1,-1), (1,-1), (-1,3): cov_xx = 0.25 + 0.5 + 0.25 = 1,
  // cov_xy = 0.25*1 + 0.5*(-1) + 0.25*(-3) = -1, cov_yy = 0.25 + 0.5 + 0.25*9 = 3.
  EXPECT_NEAR(e.cov_xx, 1.0, 1e-12);
  EXPECT_NEAR(e.cov_xy, -1.0, 1e-12);
  EXPECT_NEAR(e.cov_yy, 3.0, 1e-12);
  EXPECT_NEAR(e.trace(), 4.0, 1e-12);
}

TEST(EstimateFromParticles, EffectiveSampleSizeByHand) {
  const Three t;
  // 1 / (0.25^2 + 0.5^2 + 0.25^2) = 1 / 0.375
  EXPECT_NEAR(estimate_from_particles(t.p, t.log_w).ess, 1.0 / 0.375, 1e-12);
  // Equal weights: ESS = N; all weight on one particle: ESS = 1.
  StateMatrix p = StateMatrix::Random(10, 2);
  Eigen::VectorXd equal = Eigen::VectorXd::Constant(10, -std::log(10.0));
  EXPECT_NEAR(estimate_from_particles(p, equal).ess, 10.0, 1e-9);
  Eigen::VectorXd one = Eigen::VectorXd::Constant(10, -std::numeric_limits<double>::infinity());
  one[6] = 0.0;
  const Estimate e = estimate_from_particles(p, one);
  EXPECT_NEAR(e.ess, 1.0, 1e-12);
  EXPECT_NEAR(e.mean.x, p(6, 0), 1e-12);
  EXPECT_NEAR(e.trace(), 0.0, 1e-12);
}

TEST(EstimateFromParticles, MaxWeightIsTheHighestWeightParticleNotTheLowest) {
  const Three t;
  const Estimate e = estimate_from_particles(t.p, t.log_w);
  EXPECT_EQ(e.max_weight, (Point2{2.0, 0.0}));  // weight 0.5
  // The argmax moves with the weights.
  Eigen::VectorXd w(3);
  w << std::log(0.1), std::log(0.2), std::log(0.7);
  EXPECT_EQ(estimate_from_particles(t.p, w).max_weight, (Point2{0.0, 4.0}));
  w << std::log(0.6), std::log(0.3), std::log(0.1);
  EXPECT_EQ(estimate_from_particles(t.p, w).max_weight, (Point2{0.0, 0.0}));
}

// On a long set the first of tied largest weights: at the start, on both sides of a 64-particle
// boundary, in the tail and at the last particle (what a search in SIMD spans must keep).
TEST(EstimateFromWeights, MaxWeightIsTheFirstOfTheLargestOnLongSets) {
  const Eigen::Index n = 1000;
  StateMatrix p(n, 2);
  for (Eigen::Index i = 0; i < n; ++i) p(i, 0) = static_cast<double>(i), p(i, 1) = 0.0;
  for (const Eigen::Index first : {Eigen::Index{0}, Eigen::Index{63}, Eigen::Index{64}, Eigen::Index{130},
                                   Eigen::Index{970}, Eigen::Index{999}}) {
    Eigen::VectorXd w = Eigen::VectorXd::Constant(n, 0.5);
    w(first) = 2.0;
    if (first + 70 < n) w(first + 70) = 2.0;  // a later tie in another span
    if (first + 1 < n) w(first + 1) = 2.0;    // and one in the same span
    EXPECT_EQ(estimate_from_weights(p, w).max_weight.x, static_cast<double>(first)) << first;
  }
}

TEST(EstimateFromParticles, EqualWeightsGiveTheSampleMoments) {
  Rng rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  StateMatrix p(200, 2);
  for (Eigen::Index i = 0; i < p.rows(); ++i) p(i, 0) = 1.0 + n(rng), p(i, 1) = -2.0 + 0.5 * n(rng) + 0.3 * p(i, 0);
  const Eigen::VectorXd w = Eigen::VectorXd::Constant(200, -std::log(200.0));
  const Estimate e = estimate_from_particles(p, w);
  const Eigen::RowVector2d mean = p.colwise().mean();
  const StateMatrix d = p.rowwise() - mean;
  const Eigen::Matrix2d cov = (d.transpose() * d) / 200.0;  // population (weighted) covariance
  EXPECT_NEAR(e.mean.x, mean(0), 1e-12);
  EXPECT_NEAR(e.mean.y, mean(1), 1e-12);
  EXPECT_NEAR(e.cov_xx, cov(0, 0), 1e-12);
  EXPECT_NEAR(e.cov_xy, cov(0, 1), 1e-12);
  EXPECT_NEAR(e.cov_yy, cov(1, 1), 1e-12);
  EXPECT_NEAR(e.ess, 200.0, 1e-9);
}

// Over several blocks (kMomentBlock particles each) the blocks' centred sums, shifted to the overall
// mean, give the covariance of one centred pass over the set; the belief far from the origin (mean
// 1e3, spread 1e-3) is where an uncentred sum would cancel. The first of tied largest weights across
// a block boundary is the one reported, and a block without weight adds nothing.
TEST(EstimateFromWeights, BlocksCombineToTheMomentsOfOnePass) {
  const auto n = static_cast<Eigen::Index>(3 * kMomentBlock + 101);
  Rng rng(9);
  std::normal_distribution<double> g(0.0, 1e-3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  StateMatrix p(n, 2);
  Eigen::VectorXd w(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    p(i, 0) = 1e3 + g(rng);
    p(i, 1) = -2e3 + g(rng) + 0.5 * (p(i, 0) - 1e3);
    w(i) = u(rng);
  }
  w.segment(static_cast<Eigen::Index>(kMomentBlock), static_cast<Eigen::Index>(kMomentBlock)).setZero();  // block 1
  const auto first = static_cast<Eigen::Index>(kMomentBlock - 1), second = static_cast<Eigen::Index>(2 * kMomentBlock);
  w(first) = 2.0;   // last particle of block 0
  w(second) = 2.0;  // first of block 2: a later tie
  long double sw = 0, mx = 0, my = 0;
  for (Eigen::Index i = 0; i < n; ++i) sw += w(i), mx += w(i) * p(i, 0), my += w(i) * p(i, 1);
  mx /= sw, my /= sw;
  long double sxx = 0, sxy = 0, syy = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const long double dx = p(i, 0) - mx, dy = p(i, 1) - my;
    sxx += w(i) * dx * dx, sxy += w(i) * dx * dy, syy += w(i) * dy * dy;
  }
  const Estimate e = estimate_from_weights(p, w);
  EXPECT_NEAR(e.mean.x, static_cast<double>(mx), 1e-12 * 1e3);
  EXPECT_NEAR(e.mean.y, static_cast<double>(my), 1e-12 * 2e3);
  EXPECT_NEAR(e.cov_xx, static_cast<double>(sxx / sw), 1e-9 * static_cast<double>(sxx / sw));
  EXPECT_NEAR(e.cov_xy, static_cast<double>(sxy / sw), 1e-9 * static_cast<double>(sxx / sw));
  EXPECT_NEAR(e.cov_yy, static_cast<double>(syy / sw), 1e-9 * static_cast<double>(syy / sw));
  EXPECT_EQ(e.max_weight.x, p(first, 0));
  // One block: exactly the two-pass moments of that block alone.
  const StateMatrix head = p.topRows(static_cast<Eigen::Index>(kMomentBlock));
  const Eigen::VectorXd wh = w.head(static_cast<Eigen::Index>(kMomentBlock));
  const WeightedMoments m = weighted_moments(head.data(), wh.data(), kMomentBlock, 0);
  const Estimate one = estimate_from_weights(head, wh);
  EXPECT_EQ(one.mean.x, m.wx / m.sw);
  EXPECT_EQ(one.cov_xx, m.sxx / m.sw);
  EXPECT_EQ(one.cov_xy, m.sxy / m.sw);
  EXPECT_EQ(one.ess, m.sw * m.sw / m.s2);
}

}  // namespace
}  // namespace hapticloc
