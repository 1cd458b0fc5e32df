// ModelConfig settings reach the models make_model builds: a model built with a non-default value
// behaves differently from one built with the default, and the same as another built with that value.
// (A registry that ignored a setting, e.g. k fixed at 30, fails here.)
#include <gtest/gtest.h>

#include <string>

#include "hapticloc/core/error.hpp"
#include "hapticloc/models/model_registry.hpp"
#include "models/synthetic.hpp"

namespace hapticloc {
namespace {

using testing::synthetic_corpus;
using testing::true_state;

StateMatrix states_near_the_bump() {
  StateMatrix s(25, 2);
  for (int i = 0; i < 25; ++i) s.row(i) << 0.6 + 0.04 * i, 0.8 + 0.02 * (i % 5);
  return s;
}

Eigen::VectorXd scores(const std::string& name, const std::shared_ptr<const HapticMap>& map, const ModelConfig& c,
                       const Measurement& z) {
  Eigen::VectorXd out(25);
  make_model(name, map, c)->log_likelihood(states_near_the_bump(), z, out);
  return out;
}

// Every model with a local-Gaussian part (Eq. 4-7) reads ModelConfig::k.
TEST(ModelSettings, KReachesEveryLocalGaussianPart) {
  const auto map = HapticMap::build(synthetic_corpus(3));
  Rng rng(2);
  const Measurement z = testing::synthetic_measurement(true_state(), rng);
  // The exact path (no lattice precomputation) keeps the test fast; the registry passes k to both.
  ModelConfig k5, k30;
  k5.k = 5;
  k30.k = 30;
  k5.state_grid = k30.state_grid = 0.0;
  for (const std::string name : {"proprio", "proprio+tactile", "proprio+tactile-gmm", "proprio+tactile-gmm-onoff",
                                 "tactile"}) {
    const Eigen::VectorXd a = scores(name, map, k5, z), b = scores(name, map, k30, z);
    EXPECT_GT((a - b).cwiseAbs().maxCoeff(), 1e-3) << name << ": k = 5 scores as k = 30";
  }
  // k beyond the corpus is rejected by the part that uses it, whatever the default.
  ModelConfig too_many;
  too_many.k = map->size() + 1;
  EXPECT_THROW(make_model("proprio", map, too_many), ConfigError);
}

TEST(ModelSettings, FloorFractionAndKernelWidthReachTheirModels) {
  const auto map = HapticMap::build(synthetic_corpus(3));
  Rng rng(2);
  const Measurement z = testing::synthetic_measurement(true_state(), rng);
  ModelConfig base, floor, wide;
  base.state_grid = 0.0;
  floor = wide = base;
  floor.floor_fraction = 0.5;
  wide.gmm_sigma_x = 0.03;
  EXPECT_GT((scores("proprio", map, floor, z) - scores("proprio", map, base, z)).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_GT((scores("tactile-gmm", map, wide, z) - scores("tactile-gmm", map, base, z)).cwiseAbs().maxCoeff(), 1e-3);
}

}  // namespace
}  // namespace hapticloc
