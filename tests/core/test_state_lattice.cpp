#include "hapticloc/core/state_lattice.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace hapticloc {
namespace {

TEST(StateLattice, CoversTheBoxWithNodesAtMultiplesOfTheSpacing) {
  const auto l = StateLattice::covering({0.13, -0.52, 1.01, 0.4}, 0.05, 0.1, 1e6);
  ASSERT_TRUE(l);
  EXPECT_LE(l->node(0, 0).x, 0.13 - 0.1 + 1e-12);
  EXPECT_LE(l->node(0, 0).y, -0.52 - 0.1 + 1e-12);
  EXPECT_GE(l->node(l->nx - 1, l->ny - 1).x, 1.01 + 0.1 - 1e-12);
  EXPECT_GE(l->node(l->nx - 1, l->ny - 1).y, 0.4 + 0.1 - 1e-12);
  EXPECT_NEAR(l->node(3, 2).x / 0.05, std::round(l->node(3, 2).x / 0.05), 1e-9);
  EXPECT_EQ(l->nodes(), static_cast<std::size_t>(l->nx * l->ny));
  EXPECT_EQ(l->index(2, 3), static_cast<std::size_t>(3 * l->nx + 2));
}

TEST(StateLattice, LocateGivesTheCellAndFractions) {
  const auto l = *StateLattice::covering({0, 0, 1, 1}, 0.1, 0.0, 1e6);
  long i = 0, j = 0;
  double fx = 0, fy = 0;
  ASSERT_TRUE(l.locate({0.234, 0.71}, i, j, fx, fy));
  EXPECT_NEAR(l.node(i, j).x + fx * 0.1, 0.234, 1e-12);
  EXPECT_NEAR(l.node(i, j).y + fy * 0.1, 0.71, 1e-12);
  EXPECT_GE(fx, 0.0);
  EXPECT_LE(fx, 1.0);
  // The far edge belongs to the last cell, with fraction 1.
  ASSERT_TRUE(l.locate(l.node(l.nx - 1, l.ny - 1), i, j, fx, fy));
  EXPECT_EQ(i, l.nx - 2);
  EXPECT_DOUBLE_EQ(fx, 1.0);
  EXPECT_FALSE(l.locate({1.2, 0.5}, i, j, fx, fy));
  EXPECT_FALSE(l.locate({std::nan(""), 0.5}, i, j, fx, fy));
  EXPECT_FALSE(l.locate({1e300, 0.5}, i, j, fx, fy));
}

TEST(StateLattice, RefusesWhatItCannotRepresent) {
  EXPECT_FALSE(StateLattice::covering({0, 0, 1, 1}, 0.0, 0.0, 1e6));
  EXPECT_FALSE(StateLattice::covering({0, 0, 1, 1}, -0.1, 0.0, 1e6));
  EXPECT_FALSE(StateLattice::covering({0, 0, 1, 1}, std::nan(""), 0.0, 1e6));
  EXPECT_FALSE(StateLattice::covering({0, 0, 1e300, 1}, 0.01, 0.0, 1e6));
  EXPECT_FALSE(StateLattice::covering({0, 0, 1, 1}, 0.001, 0.0, 1e5));  // 1e6 nodes > limit
}

}  // namespace
}  // namespace hapticloc
