// Filter faults (issue 4) in the library: a kidnapped hand and a measurement that underflows every
// particle. The CLI's faults (NaN rows, truncated log, killed stream) are in tests/robustness_cli.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "hapticloc/filter/localizer.hpp"
#include "hapticloc/io/corpus.hpp"
#include "hapticloc/map/haptic_map.hpp"
#include "hapticloc/models/model_registry.hpp"

namespace hapticloc {
namespace {

// Two channels that observe the state everywhere: z = (x + 0.3 y, y - 0.2 x) + noise.
Measurement sense(double x, double y, Rng& rng, double sigma) {
  std::normal_distribution<double> n(0.0, sigma);
  Measurement z(2);
  z << x + 0.3 * y + n(rng), y - 0.2 * x + n(rng);
  return z;
}

// A training grid over [0, 2] x [0, 2] in.
std::shared_ptr<const HapticMap> grid_map() {
  Corpus c;
  c.source = "grid";
  c.channels = ChannelLayout({"prop.a", "prop.b"});
  Rng rng(11);
  std::vector<LogRow> rows;
  for (int i = 0; i <= 40; ++i)
    for (int j = 0; j <= 40; ++j) {
      LogRow r;
      r.swipe = j;
      r.t = 0.01 * i;
      r.hand = {0.05 * i, 0.05 * j};
      r.state = Point2{0.05 * i, 0.05 * j};
      r.z = sense(r.state->x, r.state->y, rng, 0.01);
      r.line = rows.size() + 2;
      rows.push_back(r);
    }
  c.append(rows);
  return HapticMap::build(c, MapConfig{30});
}

// One swipe along +x at y0; at step `kidnap_at` the material slips: the state jumps by `jump` while
// the hand keeps its path. Returns the steps after the jump until the error stays below 0.1 in, or -1.
int steps_to_recover(const std::shared_ptr<const HapticMap>& map, std::uint64_t seed, Point2 jump, int kidnap_at) {
  LocalizerOptions o;
  o.filter.seed = seed;
  Localizer loc(make_model("proprio", map), map->bounds(), o);
  Rng rng(seed * 7 + 1);
  Point2 state{0.1, 0.6}, offset{0, 0};
  int settled = -1;
  for (int t = 0; t < 60; ++t) {
    if (t == kidnap_at) offset = jump;
    LogRow row;
    row.t = 0.02 * t;
    row.hand = {state.x, state.y};
    row.line = static_cast<std::size_t>(t + 2);
    const Point2 truth{state.x + offset.x, state.y + offset.y};
    row.z = sense(truth.x, truth.y, rng, 0.01);
    const Estimate e = loc.process(row).estimate;
    EXPECT_TRUE(std::isfinite(e.mean.x) && std::isfinite(e.mean.y) && std::isfinite(e.trace()));
    const double err = std::hypot(e.mean.x - truth.x, e.mean.y - truth.y);
    if (t >= kidnap_at) {
      if (err < 0.1 && settled < 0) settled = t - kidnap_at;
      if (err >= 0.25) settled = -1;  // must stay recovered, not pass through
    }
    state.x += 0.02;
  }
  return settled;
}

TEST(FilterFaults, KidnappedHandIsRecoveredWithinBoundedSteps) {
  const auto map = grid_map();
  // Before the jump the filter is on track; an inch's jump mid-swipe (two directions, several seeds)
  // is found again through the 13 % uniform re-draw, and it stays found.
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    EXPECT_EQ(steps_to_recover(map, seed, {0.0, 0.0}, 15), 0) << "seed " << seed << ": not on track without a jump";
    const int up = steps_to_recover(map, seed, {0.0, 1.0}, 15);
    EXPECT_GE(up, 0) << "seed " << seed;
    EXPECT_LE(up, 40) << "seed " << seed;
    const int diag = steps_to_recover(map, seed, {0.6, 0.8}, 15);
    EXPECT_GE(diag, 0) << "seed " << seed;
    EXPECT_LE(diag, 40) << "seed " << seed;
  }
}

TEST(FilterFaults, MeasurementUnderflowingEveryParticleRecoversWithoutNaN) {
  const auto map = grid_map();
  LocalizerOptions o;
  Localizer loc(make_model("proprio", map), map->bounds(), o);
  Rng rng(3);
  for (int t = 0; t < 60; ++t) {
    LogRow row;
    row.hand = {0.2 + 0.02 * t, 1.0};
    row.z = sense(row.hand.x, row.hand.y, rng, 0.01);
    if (t == 20 || t == 21) row.z << 1e200, -1e200;  // a sensor glitch far outside the map: every likelihood is 0
    const auto r = loc.process(row);
    const Estimate& e = r.estimate;
    ASSERT_TRUE(std::isfinite(e.mean.x) && std::isfinite(e.mean.y) && std::isfinite(e.trace())) << "step " << t;
    ASSERT_TRUE(std::isfinite(e.ess)) << "step " << t;
    for (Eigen::Index i = 0; i < loc.filter().log_weights().size(); ++i)
      ASSERT_FALSE(std::isnan(loc.filter().log_weights()[i])) << "step " << t;
    if (t >= 40) {
      EXPECT_LT(std::hypot(e.mean.x - row.hand.x, e.mean.y - row.hand.y), 0.1) << "step " << t;
    }
  }
  EXPECT_GE(loc.filter().underflow_count(), 2u);
}

}  // namespace
}  // namespace hapticloc
