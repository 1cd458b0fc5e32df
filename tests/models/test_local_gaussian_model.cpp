#include "hapticloc/models/local_gaussian_model.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

#include "hapticloc/core/error.hpp"
#include "synthetic.hpp"

namespace hapticloc {
namespace {

using testing::random_corpus;

// Brute force Eq. 4/5: sort every training state by distance, take the k first, 1/k moments.
void brute_moments(const HapticMap& map, const std::vector<std::size_t>& ch, std::size_t k, Point2 x,
                   Eigen::VectorXd& mean, Eigen::MatrixXd& cov) {
  std::vector<std::size_t> order(map.size());
  std::iota(order.begin(), order.end(), 0);
  auto d2 = [&](std::size_t i) {
    const double dx = map.states()(static_cast<Eigen::Index>(i), 0) - x.x;
    const double dy = map.states()(static_cast<Eigen::Index>(i), 1) - x.y;
    return dx * dx + dy * dy;
  };
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return d2(a) < d2(b); });
  const auto d = static_cast<Eigen::Index>(ch.size());
  Eigen::MatrixXd nb(static_cast<Eigen::Index>(k), d);
  for (std::size_t j = 0; j < k; ++j)
    for (Eigen::Index c = 0; c < d; ++c)
      nb(static_cast<Eigen::Index>(j), c) = map.measurements()(static_cast<Eigen::Index>(order[j]),
                                                              static_cast<Eigen::Index>(ch[static_cast<std::size_t>(c)]));
  mean = nb.colwise().mean().transpose();
  const Eigen::MatrixXd centred = nb.rowwise() - mean.transpose();
  cov = centred.transpose() * centred / static_cast<double>(k);
}

double direct_log_normal(const Eigen::VectorXd& dz, const Eigen::MatrixXd& cov) {
  const double d = static_cast<double>(dz.size());
  return -0.5 * (dz.dot(cov.inverse() * dz) + std::log(cov.determinant()) + d * std::log(2.0 * std::numbers::pi));
}

TEST(LocalGaussianModel, MomentsMatchBruteForceKnn) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const auto map = HapticMap::build(random_corpus(seed, 300, 4));
    const std::vector<std::size_t> ch{0, 2, 3};
    LocalGaussianModel model(map, ch, {30, 0.05});
    Rng rng(seed + 100);
    std::uniform_real_distribution<double> u(-0.5, 1.5);
    for (int q = 0; q < 20; ++q) {
      const Point2 x{u(rng), u(rng)};
      Eigen::VectorXd mean, bmean;
      Eigen::MatrixXd cov, bcov;
      model.moments(x, mean, cov);
      brute_moments(*map, ch, 30, x, bmean, bcov);
      bcov.diagonal() += model.floor_variance();
      EXPECT_TRUE(mean.isApprox(bmean, 1e-12)) << "seed " << seed << " query " << q;
      EXPECT_LT((cov - bcov).cwiseAbs().maxCoeff(), 1e-14);
    }
  }
}

TEST(LocalGaussianModel, FloorIsFractionOfCorpusStd) {
  const auto map = HapticMap::build(random_corpus(4, 100, 2));
  LocalGaussianModel model(map, {0, 1}, {10, 0.1});
  for (Eigen::Index c = 0; c < 2; ++c)
    EXPECT_DOUBLE_EQ(model.floor_variance()(c), std::pow(0.1 * map->channel_std()(c), 2));
}

TEST(LocalGaussianModel, LogLikelihoodMatchesDirectFormula) {
  const auto map = HapticMap::build(random_corpus(5, 400, 3));
  const std::vector<std::size_t> ch{0, 1, 2};
  LocalGaussianModel model(map, ch, {30, 0.05});
  Rng rng(55);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  StateMatrix states(25, 2);
  for (Eigen::Index i = 0; i < states.rows(); ++i) states.row(i) << u(rng) * 1.4 - 0.2, u(rng) * 1.4 - 0.2;
  Measurement z(3);
  z << 0.3, 0.6, 0.5;
  Eigen::VectorXd out(states.rows());
  model.log_likelihood(states, z, out);
  for (Eigen::Index i = 0; i < states.rows(); ++i) {
    Eigen::VectorXd mean;
    Eigen::MatrixXd cov;
    brute_moments(*map, ch, 30, {states(i, 0), states(i, 1)}, mean, cov);
    cov.diagonal() += model.floor_variance();
    EXPECT_NEAR(out(i), direct_log_normal(z - mean, cov), 1e-9) << "state " << i;
  }
}

TEST(LocalGaussianModel, FloorKeepsIdenticalMeasurementsFinite) {
  // Every measurement identical: Eq. 5 gives a zero covariance; channel std is 0, so the floor is 1.
  Corpus c = random_corpus(6, 60, 3);
  c.z.setConstant(0.25);
  const auto map = HapticMap::build(c);
  LocalGaussianModel model(map, {0, 1, 2}, {30, 0.05});
  StateMatrix s(3, 2);
  s << 0.5, 0.5, 100.0, -100.0, 0.0, 0.0;
  Measurement z = Measurement::Constant(3, 0.25);
  Eigen::VectorXd out(3);
  model.log_likelihood(s, z, out);
  for (Eigen::Index i = 0; i < 3; ++i) {
    ASSERT_TRUE(std::isfinite(out(i)));
    EXPECT_NEAR(out(i), -1.5 * std::log(2.0 * std::numbers::pi), 1e-12);  // N(0; 0, I)
  }
}

TEST(LocalGaussianModel, FloorKeepsLocallyDegenerateNeighbourhoodFinite) {
  // Measurements constant on the left half of the map, varied on the right: a left query has a zero
  // Eq. 5 covariance, and the floor (f * corpus std)^2 alone makes it definite.
  Corpus c = random_corpus(7, 400, 2);
  for (Eigen::Index i = 0; i < c.z.rows(); ++i)
    if (c.state(i, 0) < 0.5) c.z.row(i) << 0.5, 0.5;
  const auto map = HapticMap::build(c);
  LocalGaussianModel model(map, {0, 1}, {30, 0.05});
  Eigen::VectorXd mean;
  Eigen::MatrixXd cov;
  model.moments({0.2, 0.5}, mean, cov);
  EXPECT_LT((cov - Eigen::MatrixXd(model.floor_variance().asDiagonal())).cwiseAbs().maxCoeff(), 1e-15);
  StateMatrix s(1, 2);
  s << 0.2, 0.5;
  Measurement z(2);
  z << 0.5, 0.7;
  Eigen::VectorXd out(1);
  model.log_likelihood(s, z, out);
  EXPECT_NEAR(out(0), direct_log_normal(z - mean, cov), 1e-9);
}

TEST(LocalGaussianModel, TactileUnitVectorsRankDeficiencyIsHandledByTheFloor) {
  // Noise-free unit 8-vectors that depend on state: they lie on a 2-D surface of the unit sphere,
  // so Eq. 7 over 30 neighbours is (numerically) rank-deficient, at least along the sphere's normal.
  Corpus c = testing::synthetic_corpus(8, 1, 0.03, 0.1, false, true);
  for (Eigen::Index i = 0; i < c.z.rows(); ++i) {
    const Point2 x{c.state(i, 0), c.state(i, 1)};
    const Eigen::VectorXd v = testing::tactile_raw(x + testing::kMiddleOffset).normalized();
    c.z.row(i).segment(8, 8) = v.transpose();
  }
  const auto map = HapticMap::build(c);
  const auto ch = map->channels().select("tact.middle_tip.*");
  const Point2 q = testing::true_state();
  LocalGaussianModel raw(map, ch, {30, 0.0});
  LocalGaussianModel floored(map, ch, {30, 0.05});
  Eigen::VectorXd mean;
  Eigen::MatrixXd cov;
  raw.moments(q, mean, cov);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(cov);
  EXPECT_LT(es.eigenvalues()(0), 1e-12 * es.eigenvalues()(7));  // rank-deficient without floor
  floored.moments(q, mean, cov);
  es.compute(cov);
  EXPECT_GE(es.eigenvalues()(0), 0.999 * floored.floor_variance().minCoeff());
  // On the sphere, and off it (a measurement scaled by 1.1): finite either way, lower off it.
  Measurement z = Measurement::Zero(static_cast<Eigen::Index>(map->channels().size()));
  for (std::size_t j = 0; j < ch.size(); ++j) z(static_cast<Eigen::Index>(ch[j])) = mean(static_cast<Eigen::Index>(j));
  Measurement z_off = z * 1.1;
  StateMatrix s(1, 2);
  s << q.x, q.y;
  Eigen::VectorXd on(1), off(1), raw_out(1);
  floored.log_likelihood(s, z, on);
  floored.log_likelihood(s, z_off, off);
  EXPECT_TRUE(std::isfinite(on(0)));
  EXPECT_TRUE(std::isfinite(off(0)));
  EXPECT_GT(on(0), off(0));
  // Without floor, the jitter fallback still never gives NaN.
  raw.log_likelihood(s, z_off, raw_out);
  EXPECT_FALSE(std::isnan(raw_out(0)));
}

TEST(LocalGaussianModel, NonFiniteStateGivesMinusInfinity) {
  const auto map = HapticMap::build(random_corpus(9, 50, 2));
  LocalGaussianModel model(map, {0, 1}, {10});
  StateMatrix s(2, 2);
  s << std::nan(""), 0.5, 0.5, 0.5;
  Eigen::VectorXd out(2);
  model.log_likelihood(s, Measurement::Constant(2, 0.5), out);
  EXPECT_EQ(out(0), -std::numeric_limits<double>::infinity());
  EXPECT_TRUE(std::isfinite(out(1)));
}

TEST(LocalGaussianModel, RejectsBadArguments) {
  const auto map = HapticMap::build(random_corpus(10, 50, 2));
  EXPECT_THROW(LocalGaussianModel(map, {0, 1}, {0}), ConfigError);
  EXPECT_THROW(LocalGaussianModel(map, {0, 1}, {51}), ConfigError);
  EXPECT_THROW(LocalGaussianModel(map, {0, 1}, {10, -0.1}), ConfigError);
  EXPECT_THROW(LocalGaussianModel(map, {}, {10}), ConfigError);
  EXPECT_THROW(LocalGaussianModel(map, {0, 2}, {10}), ConfigError);
  EXPECT_THROW(LocalGaussianModel(map, {1, 1}, {10}), ConfigError);
  LocalGaussianModel model(map, {0, 1}, {10});
  StateMatrix s(2, 2);
  s.setZero();
  Eigen::VectorXd out(3);
  EXPECT_THROW(model.log_likelihood(s, Measurement::Zero(2), out), ConfigError);     // out size
  Eigen::VectorXd out2(2);
  EXPECT_THROW(model.log_likelihood(s, Measurement::Zero(3), out2), ConfigError);    // z size
  Measurement bad = Measurement::Zero(2);
  bad(1) = std::nan("");
  EXPECT_THROW(model.log_likelihood(s, bad, out2), ConfigError);                     // z not finite
}

}  // namespace
}  // namespace hapticloc
