// ModelConfig::state_grid (the speed path): every model evaluated at the state rounded to the nearest
// node of a 0.01 in lattice. Checked against the exact path (state_grid = 0), the tests' reference:
// (1) at the node itself the two agree to 1e-9 (Eq. 9: the exact path on the map with its training
// states rounded to the lattice too, as the fast path rounds them); (2) at arbitrary states the
// difference is the effect of moving states by <= 0.007 in, bounded with the measured tolerances of
// docs/models.md.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cctype>
#include <cstdio>
#include <numbers>
#include <vector>

#include "hapticloc/core/error.hpp"
#include "hapticloc/models/kernel_mixture.hpp"
#include "hapticloc/models/local_gaussian_model.hpp"
#include "hapticloc/models/model_registry.hpp"
#include "synthetic.hpp"

namespace hapticloc {
namespace {

constexpr double kH = 0.01;

StateMatrix random_states(Rng& rng, int n) {
  std::uniform_real_distribution<double> u(0.0, 2.0);
  StateMatrix s(n, 2);
  for (int i = 0; i < n; ++i) s.row(i) << u(rng), u(rng);
  return s;
}

StateMatrix snapped(const StateMatrix& s) {
  StateMatrix out(s.rows(), 2);
  for (Eigen::Index i = 0; i < s.rows(); ++i)
    out.row(i) << std::round(s(i, 0) / kH) * kH, std::round(s(i, 1) / kH) * kH;
  return out;
}

// Eq. 9 on the lattice (the separable path): equals a brute-force sum over every training pair with
// both states rounded to the lattice and phi truncated to the square of half-side ceil(r / h) steps;
// and differs from the exact disc-truncated sum on rounded states only by the corner terms.
TEST(StateLatticeMixture, EqualsTheBruteForceSumOnRoundedStatesAtEveryNode) {
  Rng rng(9);
  const StateMatrix states = random_states(rng, 3000);
  std::normal_distribution<double> g(0.0, 0.05);
  MeasurementMatrix z(states.rows(), 4);
  for (Eigen::Index i = 0; i < z.rows(); ++i)
    for (Eigen::Index c = 0; c < 4; ++c) z(i, c) = std::sin(3.0 * states(i, 0) + c) * std::cos(2.0 * states(i, 1)) + g(rng);
  KernelMixtureParams fast_p, exact_p;
  fast_p.grid_cell = kH;
  const KernelMixture fast(states, z, fast_p), exact(snapped(states), z, exact_p);
  const StateMatrix rounded = snapped(states);
  const long half = static_cast<long>(std::ceil(fast.radius() / kH));
  auto brute = [&](Point2 x, const Eigen::VectorXd& zq) {
    std::vector<double> lphi, lterm;
    for (Eigen::Index i = 0; i < rounded.rows(); ++i) {
      const long kx = std::lround(std::abs(rounded(i, 0) - x.x) / kH), ky = std::lround(std::abs(rounded(i, 1) - x.y) / kH);
      if (kx > half || ky > half) continue;
      const double d2 = static_cast<double>(kx * kx + ky * ky) * kH * kH;
      lphi.push_back(-d2 / (2.0 * fast_p.sigma_x));
      lterm.push_back(lphi.back() - (zq - z.row(i).transpose()).squaredNorm() / (2.0 * fast_p.sigma_t));
    }
    auto lse = [](const std::vector<double>& v) {
      const double m = *std::max_element(v.begin(), v.end());
      double s = 0.0;
      for (double e : v) s += std::exp(e - m);
      return m + std::log(s);
    };
    return -0.5 * 4.0 * std::log(2.0 * std::numbers::pi * fast_p.sigma_t) + lse(lterm) - lse(lphi);
  };
  KernelMixture::Scratch sf, se;
  std::uniform_real_distribution<double> near(-0.15, 0.15);
  std::vector<double> to_disc;
  for (int rep = 0; rep < 3; ++rep) {
    const Eigen::Index k = rep * 100;
    const Eigen::VectorXd zq = z.row(k).transpose();
    fast.prepare(zq.data(), sf);
    // Random nodes (most far down in the underflow regime, the log-space path) and nodes near the
    // state the measurement came from (the prepared path).
    StateMatrix q = random_states(rng, 80);
    for (Eigen::Index i = 40; i < q.rows(); ++i) q.row(i) << states(k, 0) + near(rng), states(k, 1) + near(rng);
    q = snapped(q);
    for (Eigen::Index i = 0; i < q.rows(); ++i) {
      const Point2 x{q(i, 0), q(i, 1)};
      const double a = fast.log_density(x, zq.data(), sf), b = brute(x, zq);
      EXPECT_NEAR(a, b, 1e-8 * std::max(1.0, std::abs(b))) << "node " << q.row(i);
      if (i >= 40) to_disc.push_back(std::abs(a - exact.log_density(x, zq.data(), se)));
    }
  }
  // Near the data the square's corners (phi < exp(-8) of the peak) change nothing that matters.
  std::sort(to_disc.begin(), to_disc.end());
  EXPECT_LT(to_disc[to_disc.size() / 2], 1e-3);
  EXPECT_LT(to_disc.back(), 0.1);
}

class StateLattice : public ::testing::TestWithParam<std::string> {
 protected:
  static std::shared_ptr<const HapticMap> map() {
    static const auto m = HapticMap::build(testing::synthetic_corpus(31));
    return m;
  }
};

class StateLatticeAtNode : public StateLattice {};

TEST_P(StateLatticeAtNode, EqualsTheExactModelAtTheNearestNode) {
  ModelConfig fast, exact;
  fast.state_grid = kH;
  exact.state_grid = 0.0;
  const auto mf = make_model(GetParam(), map(), fast), me = make_model(GetParam(), map(), exact);
  Rng rng(5);
  const Measurement z = testing::synthetic_measurement(testing::true_state(), rng);
  const StateMatrix s = random_states(rng, 300), node = snapped(s);
  Eigen::VectorXd of(s.rows()), oe(s.rows());
  mf->log_likelihood(s, z, of);
  me->log_likelihood(node, z, oe);
  int compared = 0;
  for (Eigen::Index i = 0; i < s.rows(); ++i) {
    ++compared;
    EXPECT_NEAR(of(i), oe(i), 1e-9 * std::max(1.0, std::abs(oe(i)))) << "state " << s.row(i);
  }
  EXPECT_GT(compared, 250);
}

TEST_P(StateLattice, AgreesWithTheExactModelAtArbitraryStates) {
  ModelConfig fast, exact;
  fast.state_grid = kH;
  exact.state_grid = 0.0;
  const auto mf = make_model(GetParam(), map(), fast), me = make_model(GetParam(), map(), exact);
  Rng rng(6);
  std::vector<double> diff;
  for (int rep = 0; rep < 4; ++rep) {
    const Measurement z = testing::synthetic_measurement(rep % 2 ? testing::true_state() : testing::flat_state(), rng);
    const StateMatrix s = random_states(rng, 250);
    Eigen::VectorXd of(s.rows()), oe(s.rows());
    mf->log_likelihood(s, z, of);
    me->log_likelihood(s, z, oe);
    // Only states that could carry posterior weight: within 20 nats of the best state.
    const double best = oe.maxCoeff();
    for (Eigen::Index i = 0; i < s.rows(); ++i)
      if (oe(i) > best - 20.0) diff.push_back(std::abs(of(i) - oe(i)));
  }
  ASSERT_GT(diff.size(), 50u);
  std::sort(diff.begin(), diff.end());
  const double median = diff[diff.size() / 2], p95 = diff[diff.size() * 95 / 100];
  std::printf("%s: %zu states, |fast - exact| median %.3g, 95th pct %.3g, max %.3g nats\n", GetParam().c_str(),
              diff.size(), median, p95, diff.back());
  EXPECT_LT(median, 0.5);
  EXPECT_LT(p95, 2.0);
}

std::string test_name(const ::testing::TestParamInfo<std::string>& info) {
  std::string s = info.param;
  std::replace_if(s.begin(), s.end(), [](char c) { return !std::isalnum(static_cast<unsigned char>(c)); }, '_');
  return s;
}

INSTANTIATE_TEST_SUITE_P(AllModels, StateLattice, ::testing::ValuesIn(model_names()), test_name);
// The local Gaussians (Eq. 4-7) at a node are exact; Eq. 9 is covered by StateLatticeMixture.
INSTANTIATE_TEST_SUITE_P(LocalGaussianModels, StateLatticeAtNode,
                         ::testing::Values("proprio", "proprio+tactile", "tactile"), test_name);

TEST(StateLatticeConfig, NegativeSpacingIsAConfigError) {
  const auto map = HapticMap::build(testing::synthetic_corpus(31));
  EXPECT_THROW(LocalGaussianModel(map, {0, 1}, 10, 0.05, "lg", -0.01), ConfigError);
  ModelConfig cfg;
  cfg.state_grid = -1.0;
  EXPECT_THROW(make_model("tactile-gmm", map, cfg), ConfigError);
}

}  // namespace
}  // namespace hapticloc
