#include "hapticloc/sim/hand.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

namespace hapticloc::sim {
namespace {

TEST(HandModel, GeometryUsesTheTactileSensorNames) {
  const HandModel hand{HandConfig{}};
  const HandGeometry g = hand.geometry();
  ASSERT_TRUE(g.has("index_tip"));
  ASSERT_TRUE(g.has("middle_tip"));
  EXPECT_EQ(g.sensor_offsets.at("index_tip"), HandConfig{}.index_offset);
  // Side by side, perpendicular to the swipe, about 0.3 in either side of the thumb.
  EXPECT_NEAR(std::abs(g.sensor_offsets.at("index_tip").y), 0.3, 0.05);
  EXPECT_NEAR(std::abs(g.sensor_offsets.at("middle_tip").y), 0.3, 0.05);
  EXPECT_LT(g.sensor_offsets.at("index_tip").y * g.sensor_offsets.at("middle_tip").y, 0.0);
}

TEST(HandModel, FingerDisplacementsMatchSectionIIIC) {
  const HandModel hand{HandConfig{}};
  const auto rest = hand.distances({0.0, 0.0}, {1.0, 1.0});
  // At rest the middle fingertip sits further from the thumb than the index.
  EXPECT_GT(hand.fingertip(Finger::Middle, 0, 1)[2], hand.fingertip(Finger::Index, 0, 1)[2]);
  for (double h : {0.02, 0.1, 0.2, 0.26}) {
    // Middle crosses the feature: away from both index and thumb.
    const auto m = hand.distances({0.0, h}, {1.0, 1.0});
    EXPECT_GT(m[0], rest[0]) << h;
    EXPECT_DOUBLE_EQ(m[1], rest[1]);
    EXPECT_GT(m[2], rest[2]) << h;
    // Index crosses: away from the thumb, towards the middle finger.
    const auto i = hand.distances({h, 0.0}, {1.0, 1.0});
    EXPECT_LT(i[0], rest[0]) << h;
    EXPECT_GT(i[1], rest[1]) << h;
    EXPECT_DOUBLE_EQ(i[2], rest[2]);
  }
  // A harder squeeze compresses the material: fingers closer to the thumb.
  const auto hard = hand.distances({0.0, 0.0}, {1.05, 1.05});
  EXPECT_LT(hard[1], rest[1]);
  EXPECT_LT(hard[2], rest[2]);
}

TEST(HandModel, GaugeMatricesAreFullRankAndBelongToTheRobot) {
  const HandModel a{HandConfig{}}, b{HandConfig{}};
  HandConfig other;
  other.calibration_seed = 99;
  const HandModel c{other};
  for (Finger f : {Finger::Index, Finger::Middle}) {
    EXPECT_EQ(a.gauge_matrix(f), b.gauge_matrix(f));
    EXPECT_NE(a.gauge_matrix(f), c.gauge_matrix(f));
    Eigen::Matrix<double, kGauges, kLoads> g;
    for (int i = 0; i < kGauges; ++i)
      for (int j = 0; j < kLoads; ++j) g(i, j) = a.gauge_matrix(f)[static_cast<std::size_t>(i * kLoads + j)];
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(g);
    EXPECT_GT(svd.singularValues()(kLoads - 1), 1e-3 * svd.singularValues()(0));
    EXPECT_GT(a.gauge_rms(f), 0.0);
  }
  EXPECT_NE(a.gauge_matrix(Finger::Index), a.gauge_matrix(Finger::Middle));
}

TEST(HandModel, SlopeAndFrictionChangeTheLoad) {
  const HandModel hand{HandConfig{}};
  SurfacePoint flat;
  flat.friction = 0.35;
  const auto l0 = hand.load(flat, 1.0, 1.3);
  EXPECT_NEAR(l0.v[2], 0.75, 1e-12);          // Fz = squeeze force on a flat surface
  EXPECT_NEAR(l0.v[0], -0.35 * 0.75, 1e-12);  // friction against +x travel
  EXPECT_NEAR(l0.v[1], 0.0, 1e-12);
  SurfacePoint slope = flat;
  slope.gradient = {0.0, 1.0};
  const auto l1 = hand.load(slope, 1.0, 1.3);
  EXPECT_LT(l1.v[1], -0.2);                 // the slope pushes the fingertip sideways
  EXPECT_GT(std::abs(l1.v[3]), 0.05);       // and moves the contact on the cap: torque
  SurfacePoint rough = flat;
  rough.friction = 0.40;
  EXPECT_LT(hand.load(rough, 1.0, 1.3).v[0], l0.v[0]);
}

TEST(HandModel, NormalizeUnitMakesUnitVectorsAndLeavesZeroAlone) {
  std::array<double, kGauges> v{1, 2, 3, 4, 5, 6, 7, 8};
  normalize_unit(v);
  double ss = 0;
  for (double x : v) ss += x * x;
  EXPECT_NEAR(ss, 1.0, 1e-14);
  std::array<double, kGauges> z{};
  normalize_unit(z);
  for (double x : z) EXPECT_EQ(x, 0.0);
}

}  // namespace
}  // namespace hapticloc::sim
