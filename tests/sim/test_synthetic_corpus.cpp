// The benchmark matrix's second generator: channel counts and extents as asked, lengths written in
// the requested unit and read back as the same inches, value scale applied, reproducible by seed,
// and a sidecar from which the on/off model's region and hand offsets are read.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "hapticloc/core/error.hpp"
#include "hapticloc/io/corpus.hpp"
#include "hapticloc/sim/synthetic_corpus.hpp"
#include "support/test_support.hpp"

namespace hapticloc::sim {
namespace {

SyntheticCorpusConfig small() {
  SyntheticCorpusConfig c;
  c.pairs = 2000;
  c.test_swipes = 3;
  return c;
}

TEST(SyntheticCorpus, ChannelCountsAndExtentAsAsked) {
  auto c = small();
  c.proprio_channels = 5;
  c.tactile_sensors = 4;
  c.channels_per_sensor = 16;
  c.extent_x = 6.0;
  c.extent_y = 0.5;
  const auto d = synthetic_corpus(c, 3);
  EXPECT_EQ(d.train.size(), 2000u);
  EXPECT_EQ(d.train.channels.size(), 5u + 64u);
  EXPECT_EQ(d.train.channels.select("prop.*").size(), 5u);
  EXPECT_EQ(d.train.channels.select("tact.*").size(), 64u);
  EXPECT_EQ(d.train.channels.tactile_sensors().size(), 4u);
  EXPECT_EQ(d.test.channels, d.train.channels);
  const Box2 b = bounding_box(d.train.state);
  EXPECT_GE(b.x_min, 0.0);
  EXPECT_LE(b.x_max, 6.0);
  EXPECT_GT(b.width(), 5.5);   // the raster spans the patch
  EXPECT_GE(b.y_min, 0.0);
  EXPECT_LE(b.y_max, 0.5);
  EXPECT_GT(b.height(), 0.4);
  EXPECT_TRUE(d.train.z.allFinite());
  // The hand moves with the state (base frame = material frame + a fixed offset).
  EXPECT_NEAR(d.test.hand(5, 0) - d.test.hand(4, 0), d.test.state(5, 0) - d.test.state(4, 0), 1e-12);
  c.proprio_channels = 0;
  c.tactile_sensors = 1;
  c.channels_per_sensor = 1;
  const auto one = synthetic_corpus(c, 3);
  EXPECT_EQ(one.train.channels.size(), 1u);
  EXPECT_EQ(one.train.channels.names()[0], "tact.s0.0");
}

TEST(SyntheticCorpus, ReproducibleBySeed) {
  const auto a = synthetic_corpus(small(), 7), b = synthetic_corpus(small(), 7), c = synthetic_corpus(small(), 8);
  EXPECT_EQ(a.train.z, b.train.z);
  EXPECT_EQ(a.train.state, b.train.state);
  EXPECT_EQ(a.test.z, b.test.z);
  EXPECT_NE(a.train.z, c.train.z);
}

TEST(SyntheticCorpus, MeasurementsVaryWithStateAndScaleAsAsked) {
  auto c = small();
  c.noise = 0.0;
  const auto base = synthetic_corpus(c, 2);
  c.value_scale = 1000.0;
  c.value_offset = -5.0;
  const auto big = synthetic_corpus(c, 2);
  EXPECT_TRUE(big.train.z.isApprox((base.train.z.array() * 1000.0 - 5.0).matrix(), 1e-12));
  // Smooth but not flat: every channel spreads over the patch; close states have close values.
  const Eigen::RowVectorXd lo = base.train.z.colwise().minCoeff(), hi = base.train.z.colwise().maxCoeff();
  for (Eigen::Index k = 0; k < lo.size(); ++k) EXPECT_GT(hi(k) - lo(k), 0.1) << k;
  EXPECT_LT((base.train.z.row(1) - base.train.z.row(0)).cwiseAbs().maxCoeff(), 0.2);
}

TEST(SyntheticCorpus, UnitsScaleTheWrittenLengthsAndReadBackAsInches) {
  testing::TempDir dir;
  auto c = small();
  c.unit = "mm";
  const auto d = synthetic_corpus(c, 4);
  write_synthetic(dir.file("train.csv"), d.train, "mm");
  std::ifstream in(dir.file("train.csv"));
  std::string header, first;
  std::getline(in, header);
  std::getline(in, first);
  EXPECT_EQ(header.substr(0, 30), "scan,swipe,t,hand_x,hand_y,x,y");
  std::vector<double> f;
  std::stringstream ss(first);
  for (std::string cell; std::getline(ss, cell, ',');) f.push_back(std::stod(cell));
  EXPECT_NEAR(f[5], 25.4 * d.train.state(0, 0), 1e-9);  // x in mm
  EXPECT_NEAR(f[6], 25.4 * d.train.state(0, 1), 1e-9);
  CorpusReadOptions ro;  // fields set by name: designated initializers would warn on every later field
  ro.require_state = true;
  const Corpus back = read_corpus(dir.file("train.csv"), ro);
  EXPECT_EQ(back.sidecar.unit, "mm");
  EXPECT_TRUE(back.state.isApprox(d.train.state, 1e-12));
  EXPECT_TRUE(back.hand.isApprox(d.train.hand, 1e-12));
  EXPECT_EQ(back.z, d.train.z);  // measurements are not lengths
  ASSERT_EQ(back.sidecar.on_feature.discs.size(), 1u);
  EXPECT_NEAR(back.sidecar.on_feature.discs[0].radius, d.train.sidecar.on_feature.discs[0].radius, 1e-12);
  ASSERT_TRUE(back.sidecar.hand.has_value());
  EXPECT_NEAR(back.sidecar.hand->sensor_offsets.at("s0").y, d.train.sidecar.hand->sensor_offsets.at("s0").y, 1e-12);
  write_synthetic(dir.file("m.csv"), d.train, "m");
  EXPECT_TRUE(read_corpus(dir.file("m.csv")).state.isApprox(d.train.state, 1e-12));
}

TEST(SyntheticCorpus, EverySensorHasOnAndOffFeatureTrainingStatesAndTheLogCrossesTheFeature) {
  for (double extent : {0.5, 2.25, 6.0}) {
    auto c = small();
    c.extent_x = c.extent_y = extent;
    c.tactile_sensors = 3;
    const auto d = synthetic_corpus(c, 5);
    const Region& region = d.train.sidecar.on_feature;
    for (const auto& [name, o] : d.train.sidecar.hand->sensor_offsets) {
      std::size_t on = 0, on_test = 0;
      for (Eigen::Index i = 0; i < d.train.state.rows(); ++i)
        on += region.contains(Point2{d.train.state(i, 0), d.train.state(i, 1)} + o);
      for (Eigen::Index i = 0; i < d.test.state.rows(); ++i)
        on_test += region.contains(Point2{d.test.state(i, 0), d.test.state(i, 1)} + o);
      EXPECT_GT(on, 0u) << name << " extent " << extent;
      EXPECT_LT(on, d.train.size()) << name << " extent " << extent;
      EXPECT_GT(on_test, 0u) << name << " extent " << extent;
    }
    EXPECT_EQ(d.test.swipe.back(), 2);
  }
}

TEST(SyntheticCorpus, RejectsBadConfigurations) {
  auto c = small();
  c.tactile_sensors = 8;
  c.channels_per_sensor = 9;
  EXPECT_THROW(validate(c), ConfigError);  // 72 tactile channels
  c = small();
  c.unit = "ft";
  EXPECT_THROW(synthetic_corpus(c, 1), ConfigError);
  c = small();
  c.extent_x = 0.0;
  EXPECT_THROW(validate(c), ConfigError);
  c = small();
  c.channels_per_sensor = 0;
  EXPECT_THROW(validate(c), ConfigError);
}

}  // namespace
}  // namespace hapticloc::sim
