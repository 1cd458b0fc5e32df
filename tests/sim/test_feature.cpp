#include "hapticloc/sim/feature.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "hapticloc/core/error.hpp"

namespace hapticloc::sim {
namespace {

// Maximum slope magnitude along a radial line from the centre, and where it occurs.
std::pair<double, double> max_radial_slope(const Feature& f) {
  double best = 0.0, at = 0.0;
  for (double r = 0.0; r <= f.outer_radius + 0.1; r += 0.002) {
    double h = 0.0;
    Point2 g;
    f.height_and_gradient(f.center + Point2{r * 0.6, r * 0.8}, h, g);
    if (norm(g) > best) best = norm(g), at = r;
  }
  return {best, at};
}

TEST(Feature, ByNameKnowsTheThreeFeaturesAndListsThemOnError) {
  for (const auto& n : feature_names()) EXPECT_EQ(feature_by_name(n).name, n);
  try {
    feature_by_name("button");
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("button"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("bump, snap, grommet"));
  }
}

TEST(Feature, CentresAreInsideThePatchButNotOnRoundNumbers) {
  for (const auto& n : feature_names()) {
    const Feature f = feature_by_name(n);
    for (double c : {f.center.x, f.center.y}) {
      EXPECT_GT(c, 0.8);
      EXPECT_LT(c, 1.45);
      const double steps = c / 0.05;  // not a multiple of 0.05 in
      EXPECT_GT(std::abs(steps - std::round(steps)), 0.1) << n << " " << c;
    }
  }
  EXPECT_NE(Feature::bump().center, Feature::snap().center);
  EXPECT_NE(Feature::bump().center, Feature::grommet().center);
}

TEST(Feature, GradientMatchesFiniteDifferences) {
  Rng rng(11);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  const double e = 1e-6;
  for (const auto& n : feature_names()) {
    const Feature f = feature_by_name(n);
    for (int i = 0; i < 400; ++i) {
      const Point2 p = f.center + Point2{u(rng), u(rng)};
      double h = 0.0;
      Point2 g;
      f.height_and_gradient(p, h, g);
      const double gx = (f.height(p + Point2{e, 0}) - f.height(p - Point2{e, 0})) / (2 * e);
      const double gy = (f.height(p + Point2{0, e}) - f.height(p - Point2{0, e})) / (2 * e);
      EXPECT_NEAR(g.x, gx, 1e-5) << n << " at " << p.x << "," << p.y;
      EXPECT_NEAR(g.y, gy, 1e-5) << n;
      EXPECT_NEAR(h, f.height(p), 1e-15);
    }
  }
}

TEST(Feature, VanishesOutsideItsOuterRadius) {
  for (const auto& n : feature_names()) {
    const Feature f = feature_by_name(n);
    for (double a = 0.0; a < 6.3; a += 0.3) {
      const Point2 p = f.center + Point2{(f.outer_radius + 0.001) * std::cos(a), (f.outer_radius + 0.001) * std::sin(a)};
      EXPECT_NEAR(f.height(p), 0.0, 1e-9) << n;
      EXPECT_DOUBLE_EQ(f.height(f.center + Point2{2.0, 0.3}), 0.0);
    }
    EXPECT_DOUBLE_EQ(f.on_weight(f.center), 1.0);
    EXPECT_DOUBLE_EQ(f.on_weight(f.center + Point2{f.outer_radius + 0.06, 0}), 0.0);
  }
}

TEST(Feature, BumpIsANearlyFlatTopWithASteepRimBetween042And05) {
  const Feature f = Feature::bump();
  EXPECT_NEAR(2 * f.outer_radius, 1.0, 1e-12);
  EXPECT_GT(f.height(f.center), 0.2);
  // Nearly flat recess: a gentle, slightly off-centre dome on top.
  EXPECT_NEAR(f.height(f.center + Point2{0.3, 0.1}), f.height(f.center), 0.04);
  const auto [slope, at] = max_radial_slope(f);
  EXPECT_GT(slope, 3.0);
  EXPECT_GT(at, 0.42);
  EXPECT_LT(at, 0.5);
}

TEST(Feature, GrommetIsANarrowRing) {
  const Feature f = Feature::grommet();
  const double peak = f.height(f.center + Point2{0.3, 0.0});
  EXPECT_GT(peak, 0.05);
  // Less than half height a little off the ring on either side.
  EXPECT_LT(f.height(f.center + Point2{0.3 + 0.04, 0.0}), 0.5 * peak);
  EXPECT_LT(f.height(f.center + Point2{0.3 - 0.04, 0.0}), 0.5 * peak);
  EXPECT_LE(f.height(f.center), 0.0);  // the hole
}

TEST(Feature, SnapVariesOverItsWholeExtent) {
  const Feature f = Feature::snap();
  EXPECT_GT(2 * f.outer_radius, 0.8);
  EXPECT_LT(2 * f.outer_radius, 0.9);
  // Slope is non-negligible almost everywhere inside (unlike the bump's flat top).
  int informative = 0, total = 0;
  for (double x = -0.35; x <= 0.35; x += 0.01)
    for (double y = -0.35; y <= 0.35; y += 0.05) {
      if (x * x + y * y > 0.35 * 0.35) continue;
      double h = 0.0;
      Point2 g;
      f.height_and_gradient(f.center + Point2{x, y}, h, g);
      ++total;
      informative += norm(g) > 0.05;
      EXPECT_GT(h, 0.0);
    }
  EXPECT_GT(informative, 0.8 * total);
  int flat_top = 0;  // the bump's top, by contrast, is nearly flat
  const Feature b = Feature::bump();
  for (double x = -0.35; x <= 0.35; x += 0.01) {
    double h = 0.0;
    Point2 g;
    b.height_and_gradient(b.center + Point2{x, 0.0}, h, g);
    flat_top += norm(g) < 0.25;
  }
  EXPECT_GT(flat_top, 50);
}

}  // namespace
}  // namespace hapticloc::sim
