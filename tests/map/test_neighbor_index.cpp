// NeighborIndex against brute force: k nearest (several k, ties excluded by construction), radius
// queries, queries far off the map, k larger than the point set.
#include "hapticloc/map/neighbor_index.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

namespace hapticloc {
namespace {

StateMatrix random_points(std::size_t n, std::uint64_t seed) {
  Rng rng(seed);
  std::uniform_real_distribution<double> u(0.0, 2.25);
  StateMatrix p(static_cast<Eigen::Index>(n), 2);
  for (Eigen::Index i = 0; i < p.rows(); ++i) p(i, 0) = u(rng), p(i, 1) = u(rng);
  return p;
}

double dist(const StateMatrix& p, std::size_t i, Point2 q) {
  const auto r = static_cast<Eigen::Index>(i);
  return std::hypot(p(r, 0) - q.x, p(r, 1) - q.y);
}

// Indices sorted by distance to q (stable by index for equal distances).
std::vector<std::uint32_t> brute_order(const StateMatrix& p, Point2 q) {
  std::vector<std::uint32_t> idx(static_cast<std::size_t>(p.rows()));
  std::iota(idx.begin(), idx.end(), 0u);
  std::stable_sort(idx.begin(), idx.end(), [&](auto a, auto b) { return dist(p, a, q) < dist(p, b, q); });
  return idx;
}

TEST(NeighborIndex, KnnMatchesBruteForceForSeveralK) {
  const StateMatrix pts = random_points(2000, 7);
  const NeighborIndex index(pts);
  ASSERT_EQ(index.size(), 2000u);
  EXPECT_EQ(index.points(), pts);
  Rng rng(8);
  std::uniform_real_distribution<double> u(-0.2, 2.45);
  std::vector<std::uint32_t> got;
  std::vector<double> d;
  for (int trial = 0; trial < 50; ++trial) {
    const Point2 q{u(rng), u(rng)};
    const auto want = brute_order(pts, q);
    for (std::size_t k : {1u, 5u, 30u, 100u}) {
      index.knn(q, k, got, d);
      ASSERT_EQ(got.size(), k);
      ASSERT_EQ(d.size(), k);
      for (std::size_t j = 0; j < k; ++j) {
        EXPECT_EQ(got[j], want[j]) << "k " << k << " rank " << j;
        EXPECT_NEAR(d[j], dist(pts, want[j], q), 1e-12) << "distances are Euclidean, not squared";
        if (j > 0) {
          EXPECT_LE(d[j - 1], d[j]) << "nearest first";
        }
      }
    }
  }
}

TEST(NeighborIndex, QueriesFarOffTheMapReturnTheNearestBoundaryPoints) {
  const StateMatrix pts = random_points(500, 9);
  const NeighborIndex index(pts);
  std::vector<std::uint32_t> got;
  std::vector<double> d;
  for (const Point2 q : {Point2{-50.0, 1.0}, Point2{1.0, 80.0}, Point2{1e6, -1e6}}) {
    const auto want = brute_order(pts, q);
    index.knn(q, 10, got, d);
    ASSERT_EQ(got.size(), 10u);
    for (std::size_t j = 0; j < 10; ++j) {
      EXPECT_EQ(got[j], want[j]);
      EXPECT_NEAR(d[j], dist(pts, want[j], q), 1e-9 * dist(pts, want[j], q));
    }
  }
}

TEST(NeighborIndex, KLargerThanThePointSetReturnsEveryPoint) {
  const StateMatrix pts = random_points(12, 10);
  const NeighborIndex index(pts);
  std::vector<std::uint32_t> got;
  std::vector<double> d;
  index.knn({1.0, 1.0}, 50, got, d);
  ASSERT_EQ(got.size(), 12u);
  EXPECT_EQ(got, brute_order(pts, {1.0, 1.0}));
}

TEST(NeighborIndex, RadiusMatchesBruteForceIncludingTheBoundary) {
  const StateMatrix pts = random_points(1500, 11);
  const NeighborIndex index(pts);
  std::vector<std::uint32_t> got;
  for (double r : {0.0, 0.05, 0.3, 5.0}) {
    for (const Point2 q : {Point2{1.1, 0.9}, Point2{-0.5, -0.5}, Point2{2.25, 0.0}}) {
      index.radius(q, r, got);
      std::sort(got.begin(), got.end());
      std::vector<std::uint32_t> want;
      for (std::size_t i = 0; i < 1500; ++i)
        if (dist(pts, i, q) <= r) want.push_back(static_cast<std::uint32_t>(i));
      EXPECT_EQ(got, want) << "r " << r << " at (" << q.x << ", " << q.y << ")";
    }
  }
  // A point exactly at the radius is inside (inclusive).
  StateMatrix line(3, 2);
  line << 0.0, 0.0, 0.5, 0.0, 1.0, 0.0;
  const NeighborIndex small(line);
  small.radius({0.0, 0.0}, 0.5, got);
  std::sort(got.begin(), got.end());
  EXPECT_EQ(got, (std::vector<std::uint32_t>{0, 1}));
}

TEST(NeighborIndex, MovedIndexAnswersAsBefore) {
  const StateMatrix pts = random_points(300, 12);
  NeighborIndex a(pts);
  NeighborIndex b(std::move(a));
  std::vector<std::uint32_t> got;
  std::vector<double> d;
  b.knn({1.0, 1.0}, 7, got, d);
  const auto want = brute_order(pts, {1.0, 1.0});
  EXPECT_EQ(got, std::vector<std::uint32_t>(want.begin(), want.begin() + 7));
}

}  // namespace
}  // namespace hapticloc
