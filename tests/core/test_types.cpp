#include <gtest/gtest.h>

#include "hapticloc/core/types.hpp"

namespace hapticloc {
namespace {

TEST(BoundingBox, OfRows) {
  StateMatrix s(3, 2);
  s << 1.0, -2.0,  //
      -0.5, 4.0,   //
      2.0, 0.0;
  const Box2 b = bounding_box(s);
  EXPECT_EQ(b.x_min, -0.5);
  EXPECT_EQ(b.y_min, -2.0);
  EXPECT_EQ(b.x_max, 2.0);
  EXPECT_EQ(b.y_max, 4.0);
  EXPECT_DOUBLE_EQ(b.width(), 2.5);
  EXPECT_DOUBLE_EQ(b.height(), 6.0);
  EXPECT_EQ(b.center(), (Point2{0.75, 1.0}));
  EXPECT_TRUE(b.contains({-0.5, 4.0}));
  EXPECT_FALSE(b.contains({-0.6, 0.0}));
}

TEST(BoundingBox, EmptyIsZero) {
  const Box2 b = bounding_box(StateMatrix(0, 2));
  EXPECT_EQ(b.x_min, 0.0);
  EXPECT_EQ(b.x_max, 0.0);
  EXPECT_EQ(b.y_min, 0.0);
  EXPECT_EQ(b.y_max, 0.0);
}

TEST(Point2, Arithmetic) {
  const Point2 a{3.0, 4.0};
  EXPECT_EQ(norm(a), 5.0);
  EXPECT_EQ((a + Point2{1.0, 1.0}), (Point2{4.0, 5.0}));
  EXPECT_EQ((a - Point2{1.0, 1.0}), (Point2{2.0, 3.0}));
  EXPECT_EQ(2.0 * a, (Point2{6.0, 8.0}));
}

}  // namespace
}  // namespace hapticloc
