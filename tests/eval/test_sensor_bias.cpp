// Drift compensation's bias estimate and the tempered likelihood, against their definitions.
#include "hapticloc/eval/sensor_bias.hpp"

#include <gtest/gtest.h>

#include "hapticloc/core/error.hpp"
#include "hapticloc/eval/tempered_model.hpp"
#include "hapticloc/models/model_registry.hpp"
#include "hapticloc/sim/swipe_simulator.hpp"

namespace hapticloc {
namespace {

TEST(SensorBias, RezeroIsTheSampleMeanMinusTheOffFeatureMean) {
  Eigen::VectorXd z_off(2);
  z_off << 1.0, -1.0;
  SensorBias b(z_off);
  MeasurementMatrix s(3, 2);
  s << 1.5, -0.5, 1.7, -0.7, 1.3, -0.3;
  b.rezero(s);
  EXPECT_NEAR(b.bias()(0), 0.5, 1e-12);
  EXPECT_NEAR(b.bias()(1), 0.5, 1e-12);
  Measurement z(2);
  z << 2.0, 0.0;
  EXPECT_NEAR(b.apply(z)(0), 1.5, 1e-12);
  EXPECT_THROW(b.rezero(MeasurementMatrix(0, 2)), ConfigError);
}

TEST(SensorBias, OnlineLearnsOnlyWhenOffFeatureAndConverges) {
  Eigen::VectorXd z_off = Eigen::VectorXd::Zero(1);
  SensorBias b(z_off, 10, 0.99);
  Measurement z(1);
  z << 0.3;
  EXPECT_FALSE(b.update(z, 0.5));  // the belief may be on the feature: no update
  EXPECT_EQ(b.bias()(0), 0.0);
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(b.update(z, 1.0));
  EXPECT_NEAR(b.bias()(0), 0.3, 1e-12);  // running mean of equal values
  z << 0.0;
  for (int i = 0; i < 200; ++i) b.update(z, 1.0);
  EXPECT_NEAR(b.bias()(0), 0.0, 1e-6);  // exponential forgetting with window 10
  EXPECT_EQ(compensation_by_name("online"), Compensation::kOnline);
  EXPECT_THROW(compensation_by_name("magic"), ConfigError);
}

TEST(TemperedModel, ScalesTheLogLikelihoodByBeta) {
  sim::SimConfig sc;
  sc.protocol.train_scans = 1;
  const sim::SwipeSimulator s(sc, 2);
  const auto map = HapticMap::build(s.training_corpus());
  const auto inner = make_model("proprio+tactile-gmm-onoff", map);
  const TemperedModel half(inner, 0.5);
  StateMatrix x(3, 2);
  x << 0.6, 1.1, 1.0, 1.2, 1.8, 0.4;
  const Measurement z = s.noise_free({1.0, 1.2});
  Eigen::VectorXd a(3), b(3);
  inner->log_likelihood(x, z, a);
  half.log_likelihood(x, z, b);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(b(i), 0.5 * a(i), 1e-9 * (1 + std::abs(a(i))));
  EXPECT_THROW(TemperedModel(inner, 0.0), ConfigError);
  EXPECT_THROW(TemperedModel(inner, 1.5), ConfigError);
}

}  // namespace
}  // namespace hapticloc
