#include <gtest/gtest.h>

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

TEST(HandGeometry, Has) {
  HandGeometry h;
  h.sensor_offsets["index_tip"] = {0.0, 1.2};
  EXPECT_TRUE(h.has("index_tip"));
  EXPECT_FALSE(h.has("middle_tip"));
}

}  // namespace
}  // namespace hapticloc
