// Day-B drift (SimConfig::drift, DayDrift): identity at D = 0, changes that scale with D from one
// seeded draw, what each change does to the measurements, and the sidecar record.
#include <gtest/gtest.h>

#include <cmath>

#include "hapticloc/core/error.hpp"
#include "hapticloc/sim/swipe_simulator.hpp"

namespace hapticloc::sim {
namespace {

SimConfig day(double level, std::uint64_t seed = 77) {
  SimConfig c;
  c.drift.level = level;
  c.drift.seed = seed;
  return c;
}

TEST(Drift, LevelZeroIsTheTrainingDayBitForBit) {
  const SwipeSimulator a(SimConfig{}, 4), b(day(0.0), 4);
  const DayDrift& d = b.drift();
  EXPECT_EQ(d.squeeze, 1.0);
  EXPECT_EQ(d.feature_size, 1.0);
  for (int f = 0; f < kFingers; ++f)
    for (int k = 0; k < kGauges; ++k) {
      EXPECT_EQ(d.gauge_gain[f][k], 1.0);
      EXPECT_EQ(d.gauge_offset[f][k], 0.0);
    }
  const Corpus ta = a.test_corpus(), tb = b.test_corpus();
  EXPECT_TRUE(ta.z == tb.z);
  EXPECT_FALSE(b.sidecar("test").extra.contains("drift"));
}

TEST(Drift, ChangesScaleWithTheLevelFromOneDraw) {
  const DayDrift d1 = DayDrift::draw(day(1.0).drift), d2 = DayDrift::draw(day(2.0).drift);
  EXPECT_NEAR(d2.squeeze - 1.0, 2 * (d1.squeeze - 1.0), 1e-12);
  EXPECT_NEAR(d2.feature_size - 1.0, 2 * (d1.feature_size - 1.0), 1e-12);
  double rms = 0;
  for (int f = 0; f < kFingers; ++f)
    for (int k = 0; k < kGauges; ++k) {
      EXPECT_NEAR(d2.gauge_offset[f][k], 2 * d1.gauge_offset[f][k], 1e-12);
      rms += d1.gauge_offset[f][k] * d1.gauge_offset[f][k];
    }
  // 16 draws of N(0, 0.3^2): the rms is near the configured 0.3 of the rest gauge rms.
  rms = std::sqrt(rms / (kFingers * kGauges));
  EXPECT_GT(rms, 0.15);
  EXPECT_LT(rms, 0.5);
  const DayDrift other = DayDrift::draw(day(1.0, 78).drift);
  EXPECT_NE(other.gauge_offset[0][0], d1.gauge_offset[0][0]);
}

TEST(Drift, MovesTheOffFeatureMeasurementsAndIsRecorded) {
  const SwipeSimulator a(SimConfig{}, 4), b(day(1.0), 4);
  // Far from the feature: the training day's tactile vector differs from day B's by the drift.
  const Measurement za = a.noise_free({0.2, 0.2}), zb = b.noise_free({0.2, 0.2});
  EXPECT_GT((za - zb).tail(16).norm(), 0.05);
  if (b.drift().squeeze != 1.0) {
    EXPECT_NE(za(1), zb(1));  // a different squeeze compresses the material differently (d_index_thumb)
  }
  EXPECT_NEAR(b.feature().outer_radius, a.feature().outer_radius * b.drift().feature_size, 1e-12);
  const auto sc = b.sidecar("test");
  ASSERT_TRUE(sc.extra.contains("drift"));
  EXPECT_EQ(sc.extra["drift"]["squeeze"].get<double>(), b.drift().squeeze);
  EXPECT_EQ(sc.extra["simulator"]["drift"]["level"].get<double>(), 1.0);
  // The config round-trips through JSON with its drift section.
  EXPECT_EQ(sim_config_from_json(to_json(day(1.0))).drift.seed, 77u);
}

TEST(Drift, RejectsBadLevels) {
  SimConfig c = day(-1.0);
  EXPECT_THROW(validate(c), ConfigError);
  c.drift.level = 1.0;
  c.drift.gauge_gain = -0.1;
  EXPECT_THROW(validate(c), ConfigError);
}

}  // namespace
}  // namespace hapticloc::sim
