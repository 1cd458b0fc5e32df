#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "hapticloc/core/region.hpp"

namespace hapticloc {
namespace {

TEST(Region, EmptyContainsNothing) {
  const Region r;
  EXPECT_TRUE(r.empty());
  EXPECT_FALSE(r.contains({0.0, 0.0}));
}

TEST(Region, UnionOfDiscsAndBoxesBoundariesInclusive) {
  Region r;
  r.discs.push_back({{1.0, 1.0}, 0.5});
  r.boxes.push_back({3.0, -1.0, 4.0, 1.0});
  EXPECT_FALSE(r.empty());
  EXPECT_TRUE(r.contains({1.0, 1.0}));
  EXPECT_TRUE(r.contains({1.5, 1.0}));    // on the circle
  EXPECT_FALSE(r.contains({1.36, 1.36}));  // distance 0.509 > 0.5
  EXPECT_TRUE(r.contains({3.0, 1.0}));    // box corner
  EXPECT_TRUE(r.contains({3.5, 0.0}));
  EXPECT_FALSE(r.contains({4.01, 0.0}));
  EXPECT_FALSE(r.contains({2.0, 0.0}));   // between the parts
}

// contains() decides by squared distances away from the rim: the same answer as |p - c| <= r (hypot)
// everywhere, the rim's last bits and extreme magnitudes included.
TEST(Region, DiscTestAgreesWithTheDistanceEverywhere) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0), lr(-12.0, 12.0);
  for (int t = 0; t < 200000; ++t) {
    Region r;
    const double scale = std::pow(10.0, lr(rng));
    r.discs.push_back({{scale * u(rng), scale * u(rng)}, scale * std::abs(u(rng))});
    const auto& d = r.discs.front();
    Point2 p{scale * u(rng), scale * u(rng)};
    if (t % 2 == 0) {  // on the rim, to its last bits
      const double a = 3.14159 * u(rng);
      p = {d.center.x + d.radius * std::cos(a), d.center.y + d.radius * std::sin(a)};
    }
    ASSERT_EQ(r.contains(p), norm(p - d.center) <= d.radius) << "trial " << t;
  }
  Region neg;
  neg.discs.push_back({{0.0, 0.0}, -1.0});
  EXPECT_FALSE(neg.contains({0.0, 0.0}));
  Region big;
  big.discs.push_back({{0.0, 0.0}, 1e200});
  EXPECT_TRUE(big.contains({1e199, -1e199}));
  EXPECT_FALSE(big.contains({1e200, 1e200}));
}

TEST(HandGeometry, Has) {
  HandGeometry h;
  h.sensor_offsets["index_tip"] = {0.0, 1.2};
  EXPECT_TRUE(h.has("index_tip"));
  EXPECT_FALSE(h.has("middle_tip"));
}

}  // namespace
}  // namespace hapticloc
