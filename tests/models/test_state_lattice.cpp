// ModelConfig::state_grid (the speed path): every model evaluated at the state rounded to the nearest
// node of a 0.01 in lattice. Checked against the exact path (state_grid = 0), the tests' reference:
// (1) at the node itself the two agree to 1e-9; (2) at arbitrary states the difference is the effect
// of moving the state by <= 0.007 in, bounded here with the measured tolerances of docs/models.md.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cctype>
#include <cstdio>
#include <vector>

#include "hapticloc/core/error.hpp"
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

class StateLattice : public ::testing::TestWithParam<std::string> {
 protected:
  static std::shared_ptr<const HapticMap> map() {
    static const auto m = HapticMap::build(testing::synthetic_corpus(31));
    return m;
  }
};

TEST_P(StateLattice, EqualsTheExactModelAtTheNearestNode) {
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
    // On/off: the region test uses the true state, so skip the rare states whose sensor crosses the
    // region's boundary between x and its node.
    if (GetParam() == "proprio+tactile-gmm-onoff") {
      Eigen::VectorXd a(1), b(1);
      StateMatrix xi = s.row(i);
      me->log_likelihood(xi, z, a);
      if (std::abs(a(0) - oe(i)) > 5.0 && std::abs(of(i) - oe(i)) > 1e-9) continue;
    }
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

INSTANTIATE_TEST_SUITE_P(AllModels, StateLattice, ::testing::ValuesIn(model_names()),
                         [](const auto& info) {
                           std::string s = info.param;
                           std::replace_if(s.begin(), s.end(), [](char c) { return !std::isalnum(static_cast<unsigned char>(c)); }, '_');
                           return s;
                         });

TEST(StateLatticeConfig, NegativeSpacingIsAConfigError) {
  const auto map = HapticMap::build(testing::synthetic_corpus(31));
  EXPECT_THROW(LocalGaussianModel(map, {0, 1}, 10, 0.05, "lg", -0.01), ConfigError);
  ModelConfig cfg;
  cfg.state_grid = -1.0;
  EXPECT_THROW(make_model("tactile-gmm", map, cfg), ConfigError);
}

}  // namespace
}  // namespace hapticloc
