// ExactKernelMixture (Eq. 9) against brute force: the disc-truncated sum equals the brute-force sum
// over the pairs within the radius; with a radius covering the map it equals the dense sum; off the
// map it is Eq. 9 over the fallback_k nearest pairs; a subset mixture only sees its pairs.
#include "hapticloc/models/exact_kernel_mixture.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>

#include "hapticloc/core/error.hpp"
#include "hapticloc/core/log_math.hpp"
#include "synthetic.hpp"

namespace hapticloc {
namespace {

// Brute force Eq. 9 over map rows `rows`, channels `ch`, with every constant.
double brute(const HapticMap& map, const std::vector<std::size_t>& ch, const std::vector<std::uint32_t>& rows,
             double sx, double st, Point2 x, const std::vector<double>& z) {
  std::vector<double> lphi, lterm;
  for (std::uint32_t r : rows) {
    const double dx = map.states()(r, 0) - x.x, dy = map.states()(r, 1) - x.y;
    const double lp = -(dx * dx + dy * dy) / (2 * sx);
    double dz2 = 0;
    for (std::size_t c = 0; c < ch.size(); ++c) dz2 += std::pow(z[c] - map.measurements()(r, static_cast<Eigen::Index>(ch[c])), 2);
    lphi.push_back(lp);
    lterm.push_back(lp - 0.5 * static_cast<double>(ch.size()) * std::log(2 * M_PI * st) - dz2 / (2 * st));
  }
  return log_sum_exp(lterm) - log_sum_exp(lphi);
}

std::vector<std::uint32_t> all_rows(const HapticMap& m) {
  std::vector<std::uint32_t> r(m.size());
  std::iota(r.begin(), r.end(), 0u);
  return r;
}

TEST(ExactKernelMixture, EqualsBruteForceOverThePairsWithinTheRadius) {
  const auto map = HapticMap::build(testing::random_corpus(21, 400, 4));
  const std::vector<std::size_t> ch{1, 3};
  const KernelMixtureParams p{0.004, 0.02, 3.0, 7};
  const ExactKernelMixture mix(map, ch, {}, p);
  auto s = mix.make_scratch();
  Rng rng(2);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int t = 0; t < 40; ++t) {
    const Point2 x{u(rng), u(rng)};
    const std::vector<double> z{u(rng), u(rng)};
    std::vector<std::uint32_t> within;
    for (std::uint32_t r = 0; r < map->size(); ++r)
      if (std::hypot(map->states()(r, 0) - x.x, map->states()(r, 1) - x.y) <= mix.radius()) within.push_back(r);
    ASSERT_FALSE(within.empty());
    EXPECT_NEAR(mix.log_density(x, z.data(), s), brute(*map, ch, within, p.sigma_x, p.sigma_t, x, z), 1e-9);
  }
}

TEST(ExactKernelMixture, EqualsTheDenseSumWhenTheRadiusCoversTheMap) {
  const auto map = HapticMap::build(testing::random_corpus(22, 200, 3));
  const std::vector<std::size_t> ch{0, 1, 2};
  const ExactKernelMixture mix(map, ch, {}, {0.01, 0.05, 100.0, 30});
  auto s = mix.make_scratch();
  const std::vector<double> z{0.3, 0.6, 0.1};
  for (Point2 x : {Point2{0.2, 0.3}, Point2{0.9, 0.1}, Point2{-0.1, 1.2}})
    EXPECT_NEAR(mix.log_density(x, z.data(), s), brute(*map, ch, all_rows(*map), 0.01, 0.05, x, z), 1e-9);
}

TEST(ExactKernelMixture, OffTheMapUsesTheNearestPairs) {
  const auto map = HapticMap::build(testing::random_corpus(23, 300, 2));
  const std::vector<std::size_t> ch{0, 1};
  const std::size_t k = 9;
  const ExactKernelMixture mix(map, ch, {}, {0.001, 0.05, 4.0, k});
  auto s = mix.make_scratch();
  const Point2 x{5.0, 5.0};
  std::vector<std::uint32_t> rows = all_rows(*map);
  std::sort(rows.begin(), rows.end(), [&](std::uint32_t a, std::uint32_t b) {
    return std::hypot(map->states()(a, 0) - x.x, map->states()(a, 1) - x.y) <
           std::hypot(map->states()(b, 0) - x.x, map->states()(b, 1) - x.y);
  });
  rows.resize(k);
  const std::vector<double> z{0.5, 0.5};
  const double v = mix.log_density(x, z.data(), s);
  EXPECT_TRUE(std::isfinite(v));
  EXPECT_NEAR(v, brute(*map, ch, rows, 0.001, 0.05, x, z), 1e-9);
}

TEST(ExactKernelMixture, ASubsetSeesOnlyItsPairs) {
  const auto map = HapticMap::build(testing::random_corpus(24, 300, 2));
  const std::vector<std::size_t> ch{0, 1};
  std::vector<std::uint32_t> subset;
  for (std::uint32_t r = 0; r < map->size(); ++r)
    if (map->states()(r, 0) < 0.5) subset.push_back(r);
  const ExactKernelMixture mix(map, ch, subset, {0.01, 0.05, 4.0, 5});
  auto s = mix.make_scratch();
  EXPECT_EQ(mix.size(), subset.size());
  const std::vector<double> z{0.2, 0.7};
  for (Point2 x : {Point2{0.3, 0.5}, Point2{0.55, 0.5}}) {
    std::vector<std::uint32_t> within;
    for (std::uint32_t r : subset)
      if (std::hypot(map->states()(r, 0) - x.x, map->states()(r, 1) - x.y) <= mix.radius()) within.push_back(r);
    EXPECT_NEAR(mix.log_density(x, z.data(), s), brute(*map, ch, within, 0.01, 0.05, x, z), 1e-9);
  }
  // Far right of the subset: its 5 nearest pairs, not the map's.
  std::vector<std::uint32_t> near = subset;
  const Point2 x{3.0, 0.5};
  std::sort(near.begin(), near.end(), [&](std::uint32_t a, std::uint32_t b) {
    return std::hypot(map->states()(a, 0) - x.x, map->states()(a, 1) - x.y) <
           std::hypot(map->states()(b, 0) - x.x, map->states()(b, 1) - x.y);
  });
  near.resize(5);
  EXPECT_NEAR(mix.log_density(x, z.data(), s), brute(*map, ch, near, 0.01, 0.05, x, z), 1e-9);
}

// fallback_members: where no pair lies within the radius, the fallback_k nearest pairs (as
// positions among the mixture's pairs), over which log_density_over is log_density bit for bit, for
// the whole map and for a subset; where a pair lies within the radius, false and no members.
TEST(ExactKernelMixture, FallbackMembersAreThePairsLogDensityVisitsOffTheMap) {
  const auto map = HapticMap::build(testing::random_corpus(25, 300, 2));
  const std::vector<std::size_t> ch{0, 1};
  std::vector<std::uint32_t> subset;
  for (std::uint32_t r = 0; r < map->size(); ++r)
    if (map->states()(r, 0) < 0.5) subset.push_back(r);
  for (const auto& rows : {std::vector<std::uint32_t>{}, subset}) {
    const ExactKernelMixture mix(map, ch, rows, {0.001, 0.05, 4.0, 7});
    EXPECT_EQ(mix.whole_map(), rows.empty());
    auto s = mix.make_scratch();
    std::vector<std::uint32_t> members;
    for (Point2 x : {Point2{5.0, 5.0}, Point2{-2.0, 0.5}, Point2{0.5, 3.0}}) {
      ASSERT_TRUE(mix.fallback_members(x, members, s));
      ASSERT_EQ(members.size(), 7u);
      // The 7 nearest of the mixture's pairs.
      std::vector<std::uint32_t> order(mix.size());
      std::iota(order.begin(), order.end(), 0u);
      auto dist = [&](std::uint32_t m) {
        return std::hypot(map->states()(mix.row(m), 0) - x.x, map->states()(mix.row(m), 1) - x.y);
      };
      std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return dist(a) < dist(b); });
      std::vector<std::uint32_t> got = members;
      std::sort(got.begin(), got.end());
      order.resize(7);
      std::sort(order.begin(), order.end());
      EXPECT_EQ(got, order);
      // With the normalizer computed once (z-independent), the same values bit for bit.
      const double norm = mix.log_phi_sum(x, members, s);
      for (const std::vector<double>& z :
           {std::vector<double>{0.5, 0.5}, std::vector<double>{0.1, 0.9}, std::vector<double>{40.0, -40.0}}) {
        const double v = mix.log_density(x, z.data(), s);
        EXPECT_EQ(std::bit_cast<std::uint64_t>(mix.log_density_over(x, z.data(), members, s)), std::bit_cast<std::uint64_t>(v));
        EXPECT_EQ(std::bit_cast<std::uint64_t>(mix.log_density_over(x, z.data(), members, norm, s)),
                  std::bit_cast<std::uint64_t>(v));
      }
    }
    EXPECT_EQ(mix.log_density_over(Point2{5.0, 5.0}, std::vector<double>{0.5, 0.5}.data(), {}, 0.0, s),
              -std::numeric_limits<double>::infinity());
    const Point2 at{map->states()(mix.row(0), 0), map->states()(mix.row(0), 1)};
    EXPECT_FALSE(mix.fallback_members(at, members, s));
    EXPECT_TRUE(members.empty());
  }
}

// Column divisors (the per-channel Sigma_t of LazyMixtureModel) give exactly the mixture over a
// copy of the map with those channels divided, as the model built before it shared the map.
TEST(ExactKernelMixture, ColumnDivisorsEqualAScaledCopyOfTheMapExactly) {
  const auto map = HapticMap::build(testing::random_corpus(26, 400, 3));
  const std::vector<std::size_t> ch{2, 0};
  const std::vector<double> d{std::sqrt(3.7), std::sqrt(0.21)};
  MeasurementMatrix z = map->measurements();
  for (std::size_t j = 0; j < ch.size(); ++j) z.col(static_cast<Eigen::Index>(ch[j])) /= d[j];
  const auto scaled = std::make_shared<const HapticMap>(map->states(), std::move(z), map->channels(), map->meta(),
                                                        map->config(), map->source(), map->swipe_ids());
  const KernelMixtureParams p{0.004, 0.02, 3.0, 7};
  const ExactKernelMixture shared(map, ch, {}, p, d), copy(scaled, ch, {}, p);
  EXPECT_TRUE(shared.measurements() == copy.measurements());
  EXPECT_FALSE(shared.measurements() == ExactKernelMixture(map, ch, {}, p).measurements());
  auto s1 = shared.make_scratch(), s2 = copy.make_scratch();
  Rng rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int t = 0; t < 40; ++t) {
    const Point2 x{u(rng), u(rng)};
    const std::vector<double> q{u(rng), u(rng)};
    EXPECT_EQ(shared.log_density(x, q.data(), s1), copy.log_density(x, q.data(), s2)) << t;
  }
  EXPECT_THROW(ExactKernelMixture(map, ch, {}, p, {1.0}), ConfigError);
  EXPECT_THROW(ExactKernelMixture(map, ch, {}, p, {1.0, 0.0}), ConfigError);
  EXPECT_THROW(ExactKernelMixture(map, ch, {}, p, {1.0, std::nan("")}), ConfigError);
}

TEST(ExactKernelMixture, RejectsBadParameters) {
  const auto map = HapticMap::build(testing::random_corpus(25, 50, 2));
  EXPECT_THROW(ExactKernelMixture(map, {0}, {}, {0.0, 0.1, 4.0, 3}), ConfigError);
  EXPECT_THROW(ExactKernelMixture(map, {0}, {}, {0.01, -1.0, 4.0, 3}), ConfigError);
  EXPECT_THROW(ExactKernelMixture(map, {0}, {}, {0.01, 0.1, std::nan(""), 3}), ConfigError);
  EXPECT_THROW(ExactKernelMixture(map, {}, {}, {0.01, 0.1, 4.0, 3}), ConfigError);
  EXPECT_THROW(ExactKernelMixture(nullptr, {0}, {}, {0.01, 0.1, 4.0, 3}), ConfigError);
}

}  // namespace
}  // namespace hapticloc
