#include "hapticloc/sim/sim_config.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>

#include "hapticloc/core/error.hpp"

namespace hapticloc::sim {
namespace {

TEST(SimConfig, DefaultsAreThePapersSetup) {
  const SimConfig c;
  EXPECT_EQ(c.feature, "bump");
  EXPECT_EQ(c.protocol.train_scans, 6);
  EXPECT_EQ(c.protocol.swipes_per_scan, 23);
  EXPECT_EQ(c.protocol.samples_per_swipe, 182);
  EXPECT_DOUBLE_EQ(c.protocol.sample_spacing, 0.011);
  EXPECT_DOUBLE_EQ(c.protocol.swipe_spacing, 0.1);
  EXPECT_DOUBLE_EQ(c.protocol.test_swipe_spacing, 0.0);  // auto: 0.1 in for the bump
  EXPECT_DOUBLE_EQ(c.protocol.speed, 1.3);
  EXPECT_EQ(c.protocol.test_swipes, 20);
  EXPECT_DOUBLE_EQ(c.hand.squeeze_force, 0.75);
  EXPECT_NO_THROW(validate(c));
}

TEST(SimConfig, JsonRoundTripsEveryField) {
  SimConfig c;
  c.feature = "snap";
  c.protocol.base_offset = {-1.5, 2.5};
  c.hand.calibration_seed = 0xfedcba9876543210ULL;
  c.noise.edge_slip = 0.123;
  c.noise.edge_drag_sigma = 0.077;
  c.material.variation_waves = 4;
  const nlohmann::json j = to_json(c);
  EXPECT_EQ(j.at("protocol").at("base_offset"), nlohmann::json({-1.5, 2.5}));
  const SimConfig back = sim_config_from_json(j);
  EXPECT_EQ(to_json(back), j);
  EXPECT_EQ(back.hand.calibration_seed, 0xfedcba9876543210ULL);
  EXPECT_EQ(back.feature, "snap");
  EXPECT_DOUBLE_EQ(back.noise.edge_drag_sigma, 0.077);
  // Missing keys keep their defaults.
  EXPECT_EQ(to_json(sim_config_from_json(nlohmann::json::object())), to_json(SimConfig{}));
}

TEST(SimConfig, JsonErrorsNameTheKey) {
  auto message = [](const nlohmann::json& j) {
    try {
      sim_config_from_json(j);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(message({{"noise", {{"prop_sigmaa", 0.1}}}}), ::testing::HasSubstr("noise.prop_sigmaa"));
  EXPECT_THAT(message({{"protocol", {{"train_scans", "six"}}}}), ::testing::HasSubstr("protocol.train_scans"));
  EXPECT_THAT(message({{"protocol", {{"train_scans", 2.5}}}}), ::testing::HasSubstr("integer"));
  EXPECT_THAT(message({{"hand", {{"index_offset", {1.0}}}}}), ::testing::HasSubstr("hand.index_offset"));
  EXPECT_THAT(message({{"hand", {{"calibration_seed", -3}}}}), ::testing::HasSubstr("non-negative"));
  EXPECT_THAT(message({{"colour", 1}}), ::testing::HasSubstr("colour"));
  EXPECT_THAT(message(nlohmann::json::array()), ::testing::HasSubstr("object"));
}

TEST(SimConfig, ValidateNamesTheBadParameter) {
  auto message = [](const SimConfig& c) {
    try {
      validate(c);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  SimConfig c;
  c.protocol.sample_spacing = 0;
  EXPECT_THAT(message(c), ::testing::HasSubstr("sample_spacing"));
  c = SimConfig{};
  c.noise.stick_slip_corr = 1.0;
  EXPECT_THAT(message(c), ::testing::HasSubstr("stick_slip_corr"));
  c = SimConfig{};
  c.material.wavelength_max = 0.1;
  EXPECT_THAT(message(c), ::testing::HasSubstr("wavelength"));
  c = SimConfig{};
  c.protocol.speed = std::numeric_limits<double>::infinity();
  EXPECT_THAT(message(c), ::testing::HasSubstr("protocol.speed"));
  c = SimConfig{};
  c.feature = "rivet";
  EXPECT_THAT(message(c), ::testing::HasSubstr("bump, snap, grommet"));
}

}  // namespace
}  // namespace hapticloc::sim
