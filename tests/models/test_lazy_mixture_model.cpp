#include "hapticloc/models/lazy_mixture_model.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

#include "hapticloc/core/error.hpp"
#include "hapticloc/models/gaussian.hpp"
#include "synthetic.hpp"

namespace hapticloc {
namespace {

using testing::random_corpus;

// Eq. 9 summed densely over `rows` (all training points if empty), eta = 1 / sum phi, every constant kept.
double dense_eq9(const HapticMap& map, const std::vector<std::size_t>& ch, double sx, double st, Point2 x,
                 const Measurement& z, std::vector<std::size_t> rows = {}) {
  if (rows.empty()) {
    rows.resize(map.size());
    std::iota(rows.begin(), rows.end(), 0);
  }
  const double d = static_cast<double>(ch.size());
  std::vector<double> lphi, lterm;
  for (std::size_t i : rows) {
    const auto r = static_cast<Eigen::Index>(i);
    const double dx = map.states()(r, 0) - x.x, dy = map.states()(r, 1) - x.y;
    const double log_phi = -std::log(2.0 * std::numbers::pi * sx) - (dx * dx + dy * dy) / (2.0 * sx);
    double dz2 = 0.0;
    for (std::size_t c : ch) {
      const double e = z(static_cast<Eigen::Index>(c)) - map.measurements()(r, static_cast<Eigen::Index>(c));
      dz2 += e * e;
    }
    const double log_n = -0.5 * d * std::log(2.0 * std::numbers::pi * st) - dz2 / (2.0 * st);
    lphi.push_back(log_phi);
    lterm.push_back(log_phi + log_n);
  }
  return log_sum_exp(lterm) - log_sum_exp(lphi);
}

class LazyMixtureDense : public ::testing::TestWithParam<double> {};

TEST_P(LazyMixtureDense, EqualsDenseSumWhenTheCutoffCoversTheMap) {
  // Tolerance 1e-9 in log-likelihood: the only difference is summation order and the skipped terms
  // below exp(-36) of the largest.
  const double st = GetParam();
  for (std::uint64_t seed : {11u, 12u, 13u, 14u, 15u}) {
    const auto map = HapticMap::build(random_corpus(seed, 150, 3));
    ModelConfig cfg;
    cfg.state_grid = 0.0;  // exact reference path
    cfg.gmm_sigma_t = st;
    cfg.gmm_cutoff_sigmas = 100.0;  // r = 8.7 in covers [0, 1]^2
    const std::vector<std::size_t> ch{0, 2};
    LazyMixtureModel model(map, ch, cfg);
    Rng rng(seed);
    std::uniform_real_distribution<double> u(-0.2, 1.2);
    StateMatrix s(15, 2);
    for (Eigen::Index i = 0; i < s.rows(); ++i) s.row(i) << u(rng), u(rng);
    Measurement z(3);
    z << u(rng), u(rng), u(rng);
    Eigen::VectorXd out(s.rows());
    model.log_likelihood(s, z, out);
    for (Eigen::Index i = 0; i < s.rows(); ++i)
      EXPECT_NEAR(out(i), dense_eq9(*map, ch, cfg.gmm_sigma_x, st, {s(i, 0), s(i, 1)}, z), 1e-9)
          << "seed " << seed << " state " << i;
  }
}

TEST_P(LazyMixtureDense, DefaultCutoffStaysWithinTheTruncationBound) {
  // With W_in, W_out the sums of phi inside/outside the radius, rho = W_out / W_in and
  // Nmax = (2 pi st)^(-d/2) >= every N(z; z_i, st):
  //   -log(1 + rho) <= log p_dense - log p_cut <= log(1 + rho * Nmax / p_cut).
  const double st = GetParam();
  for (std::uint64_t seed : {21u, 22u, 23u}) {
    const auto map = HapticMap::build(random_corpus(seed, 400, 3));
    ModelConfig cfg;
    cfg.state_grid = 0.0;  // exact reference path
    cfg.gmm_sigma_t = st;
    const std::vector<std::size_t> ch{0, 1, 2};
    LazyMixtureModel model(map, ch, cfg);
    const double r = model.mixture().radius();
    EXPECT_NEAR(r, 4.0 * std::sqrt(0.0075), 1e-15);
    Rng rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int q = 0; q < 20; ++q) {
      const Point2 x{u(rng), u(rng)};
      // z: a training measurement near x plus noise, or uniformly random (the hard case).
      Measurement z(3);
      if (q % 2 == 0) {
        std::vector<std::uint32_t> idx;
        std::vector<double> dist;
        map->index().knn(x, 1, idx, dist);
        z = map->measurements().row(idx[0]).transpose() + Eigen::Vector3d(0.01, -0.02, 0.015);
      } else {
        z << u(rng), u(rng), u(rng);
      }
      StateMatrix s(1, 2);
      s << x.x, x.y;
      Eigen::VectorXd out(1);
      model.log_likelihood(s, z, out);
      double w_in = 0.0, w_out = 0.0;
      for (Eigen::Index i = 0; i < map->states().rows(); ++i) {
        const double dx = map->states()(i, 0) - x.x, dy = map->states()(i, 1) - x.y;
        const double w = std::exp(-(dx * dx + dy * dy) / (2.0 * cfg.gmm_sigma_x));
        (std::sqrt(dx * dx + dy * dy) <= r ? w_in : w_out) += w;
      }
      ASSERT_GT(w_in, 0.0);
      const double rho = w_out / w_in;
      const double log_nmax = -1.5 * std::log(2.0 * std::numbers::pi * st);
      const double diff = dense_eq9(*map, ch, cfg.gmm_sigma_x, st, x, z) - out(0);
      EXPECT_GE(diff, -std::log1p(rho) - 1e-9) << "seed " << seed << " q " << q;
      EXPECT_LE(diff, std::log1p(rho * std::exp(log_nmax - out(0))) + 1e-9) << "seed " << seed << " q " << q;
      if (q % 2 == 0) {
        EXPECT_LT(std::abs(diff), 1e-2);  // z explained locally: the cutoff error is tiny
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(SigmaT, LazyMixtureDense, ::testing::Values(0.001, 0.05));

TEST(LazyMixtureModel, OffTheMapUsesTheKNearestPoints) {
  const auto map = HapticMap::build(random_corpus(31, 200, 2));
  ModelConfig cfg;
  cfg.state_grid = 0.0;  // exact reference path
  cfg.k = 12;
  cfg.gmm_sigma_t = 0.01;
  LazyMixtureModel model(map, {0, 1}, cfg);
  for (Point2 x : {Point2{5.0, 5.0}, Point2{-3.0, 0.5}, Point2{1e6, -1e6}}) {
    std::vector<std::size_t> order(map->size());
    std::iota(order.begin(), order.end(), 0);
    auto d2 = [&](std::size_t i) {
      const double dx = map->states()(static_cast<Eigen::Index>(i), 0) - x.x;
      const double dy = map->states()(static_cast<Eigen::Index>(i), 1) - x.y;
      return dx * dx + dy * dy;
    };
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return d2(a) < d2(b); });
    order.resize(12);
    Measurement z(2);
    z << 0.4, 0.6;
    StateMatrix s(1, 2);
    s << x.x, x.y;
    Eigen::VectorXd out(1);
    model.log_likelihood(s, z, out);
    ASSERT_TRUE(std::isfinite(out(0)));
    EXPECT_NEAR(out(0), dense_eq9(*map, {0, 1}, cfg.gmm_sigma_x, 0.01, x, z, order), 1e-9);
  }
}

TEST(LazyMixtureModel, AutoSigmaTIsScaleFree) {
  // Channels in units 1000x larger: auto sigma_t scales by 1e6, so log p shifts by exactly -d log 1000.
  Corpus a = random_corpus(41, 300, 3);
  Corpus b = a;
  b.z *= 1000.0;
  ModelConfig cfg;
  cfg.state_grid = 0.0;  // exact reference path
  cfg.gmm_sigma_t = 0.0;  // auto
  LazyMixtureModel ma(HapticMap::build(a), {0, 1, 2}, cfg);
  LazyMixtureModel mb(HapticMap::build(b), {0, 1, 2}, cfg);
  EXPECT_NEAR(mb.sigma_t() / ma.sigma_t(), 1e6, 1e-3);
  Measurement z(3);
  z << 0.2, 0.5, 0.9;
  StateMatrix s(3, 2);
  s << 0.5, 0.5, 0.1, 0.9, 3.0, 3.0;
  Eigen::VectorXd oa(3), ob(3);
  ma.log_likelihood(s, z, oa);
  mb.log_likelihood(s, z * 1000.0, ob);
  for (Eigen::Index i = 0; i < 3; ++i) EXPECT_NEAR(ob(i), oa(i) - 3.0 * std::log(1000.0), 1e-8);
  // The paper's default is kept when set.
  LazyMixtureModel paper(HapticMap::build(a), {0, 1, 2});
  EXPECT_DOUBLE_EQ(paper.sigma_t(), 0.001);
}

TEST(LazyMixtureModel, RejectsBadParameters) {
  const auto map = HapticMap::build(random_corpus(51, 50, 2));
  ModelConfig cfg;
  cfg.state_grid = 0.0;  // exact reference path
  cfg.gmm_sigma_x = 0.0;
  EXPECT_THROW(LazyMixtureModel(map, {0, 1}, cfg), ConfigError);
  cfg = {};
  cfg.gmm_cutoff_sigmas = -1.0;
  EXPECT_THROW(LazyMixtureModel(map, {0, 1}, cfg), ConfigError);
  EXPECT_THROW(LazyMixtureModel(map, {}, ModelConfig{}), ConfigError);
  Corpus flat = random_corpus(52, 50, 2);
  flat.z.setConstant(1.0);
  cfg = {};
  cfg.gmm_sigma_t = -1.0;  // auto on constant channels: nothing to scale by
  EXPECT_THROW(LazyMixtureModel(HapticMap::build(flat), {0, 1}, cfg), ConfigError);
}

}  // namespace
}  // namespace hapticloc
