#include "hapticloc/eval/map_query.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "hapticloc/core/error.hpp"
#include "hapticloc/models/local_gaussian_model.hpp"
#include "hapticloc/models/model_registry.hpp"
#include "models/synthetic.hpp"

namespace hapticloc {
namespace {

using testing::synthetic_corpus;

TEST(MapQuery, PartsSumToTheModelAndCarryLocalMoments) {
  const Corpus c = synthetic_corpus(3);
  const auto map = HapticMap::build(c);
  const auto model = make_model("proprio+tactile", map);
  const Measurement z = measurement_row(c, 200);
  const Point2 x{1.3, 0.9};
  const StateQuery q = query_state(*model, map->channels(), x, z);
  ASSERT_EQ(q.parts.size(), 3u);  // prop + one Gaussian per tactile sensor
  double sum = 0;
  for (const auto& p : q.parts) {
    sum += p.log_likelihood;
    EXPECT_TRUE(p.has_moments) << p.name;
    EXPECT_EQ(p.mean.size(), static_cast<Eigen::Index>(p.channels.size()));
    EXPECT_EQ(p.covariance.rows(), p.mean.size());
    EXPECT_NEAR((p.covariance - p.covariance.transpose()).norm(), 0, 1e-12);
  }
  EXPECT_NEAR(q.log_likelihood, sum, 1e-9 * std::abs(sum) + 1e-9);
  EXPECT_THAT(q.parts[0].channels, ::testing::ElementsAre("prop.thumb_index", "prop.thumb_middle", "prop.index_middle"));
  // The proprio part's moments equal the model's own Eq. 4-5 moments.
  LocalGaussianModel ref(map, map->channels().select("prop.*"));
  Eigen::VectorXd m;
  Eigen::MatrixXd s;
  ref.moments(x, m, s);
  EXPECT_NEAR((q.parts[0].mean - m).norm(), 0, 1e-12);
  EXPECT_NEAR((q.parts[0].covariance - s).norm(), 0, 1e-12);
}

TEST(MapQuery, MixtureHasNoMomentsButALikelihood) {
  const Corpus c = synthetic_corpus(4);
  const auto map = HapticMap::build(c);
  const auto model = make_model("proprio+tactile-gmm", map);
  const StateQuery q = query_state(*model, map->channels(), {1.0, 0.5}, measurement_row(c, 10));
  ASSERT_EQ(q.parts.size(), 3u);
  EXPECT_TRUE(q.parts[0].has_moments);
  EXPECT_FALSE(q.parts[1].has_moments);
  EXPECT_TRUE(std::isfinite(q.parts[1].log_likelihood));
}

TEST(MapQuery, GridEqualsPointQueriesAndPeaksNearTheTruth) {
  const Corpus c = synthetic_corpus(5);
  const auto map = HapticMap::build(c);
  const auto model = make_model("proprio", map);
  const std::size_t row = 333;
  const Measurement z = measurement_row(c, row);
  const GridQuery g = query_grid(*model, map->bounds(), 0.05, z);
  EXPECT_EQ(g.points.rows(), static_cast<Eigen::Index>(g.nx * g.ny));
  EXPECT_GE(g.nx, 40u);
  Eigen::Index best = 0;
  g.log_likelihood.maxCoeff(&best);
  for (Eigen::Index i : {Eigen::Index{0}, best, g.points.rows() - 1}) {
    const Point2 p{g.points(i, 0), g.points(i, 1)};
    EXPECT_TRUE(map->bounds().contains(p));
    EXPECT_NEAR(query_state(*model, map->channels(), p, z).log_likelihood, g.log_likelihood(i), 1e-9);
  }
  // Proprioception alone is ambiguous, but the best cell's measurement mean must be closer to z than
  // an average cell: check the true state scores far above the grid's median.
  const Point2 truth{c.state(row, 0), c.state(row, 1)};
  std::vector<double> v(g.log_likelihood.data(), g.log_likelihood.data() + g.log_likelihood.size());
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  EXPECT_GT(query_state(*model, map->channels(), truth, z).log_likelihood, v[v.size() / 2]);
  EXPECT_THROW(query_grid(*model, map->bounds(), 0, z), ConfigError);
  EXPECT_THROW(query_grid(*model, map->bounds(), 1e-5, z), ConfigError);
}

TEST(MapQuery, MissingRowNamesTheFile) {
  const Corpus c = synthetic_corpus(6);
  try {
    measurement_row(c, c.size());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("synthetic.csv"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("data rows"));
  }
}

}  // namespace
}  // namespace hapticloc
