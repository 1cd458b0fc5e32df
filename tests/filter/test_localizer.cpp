// Localizer: the per-row stepper a robot runs (filter layer). The action is the hand's displacement
// (Eq. 3) with the right sign, a new swipe restarts from the prior with swipe_seed, keep_belief
// carries the belief (and the action) across swipes, non-finite rows only predict and are counted.
#include "hapticloc/filter/localizer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <set>

namespace hapticloc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// z = (x, y) + N(0, r I); `observe_x` false: z[0] is ignored, only y is observed.
class PointModel final : public MeasurementModel {
 public:
  PointModel(double r, bool observe_x) : r_(r), observe_x_(observe_x) {}
  std::string name() const override { return "point"; }
  const std::vector<std::size_t>& channels() const override { return channels_; }
  void prepare(const Measurement& z, ModelWorkspace&) const override { z_ = z; }
  void exact_log_likelihood(const double* xy, std::size_t n, double* out, ModelWorkspace&) const override {
    for (std::size_t i = 0; i < n; ++i) {
      const double dx = observe_x_ ? z_[0] - xy[2 * i] : 0.0, dy = z_[1] - xy[2 * i + 1];
      out[i] = -0.5 * (dx * dx + dy * dy) / r_;
    }
  }

 private:
  double r_;
  bool observe_x_;
  std::vector<std::size_t> channels_{0, 1};
  mutable Eigen::Vector2d z_;  // test model: single-threaded
};

const Box2 kPrior{0.0, 0.0, 2.0, 2.0};

LogRow row_at(long swipe, Point2 hand, Measurement z, long scan = 0) {
  LogRow r;
  r.scan = scan;
  r.swipe = swipe;
  r.hand = hand;
  r.state = hand;
  r.z = std::move(z);
  return r;
}

Measurement at(Point2 p) { return (Measurement(2) << p.x, p.y).finished(); }
Measurement unusable() { return (Measurement(2) << kNaN, 0.5).finished(); }

LocalizerOptions options(double inject = 0.13, std::uint64_t seed = 1) {
  LocalizerOptions o;
  o.filter.inject_fraction = inject;
  o.filter.seed = seed;
  return o;
}

// The truth (= the hand) moves +0.02 in x per row from a known start (a small prior box around it);
// the measurement only tells y, so x is carried by the action alone: the error stays small only if
// u = hand_t - hand_{t-1} (a reversed action ends 2 * 0.02 * 45 = 1.8 in off). No injection, small Q,
// so the spread of x stays ~0.07 in.
TEST(Localizer, ActionIsTheHandDisplacementWhenOnlyMotionCarriesTheState) {
  auto model_y = std::make_shared<PointModel>(0.0004, false);
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    auto o = options(0.0, seed);
    o.filter.process_var = 0.0001;
    Localizer loc(model_y, {0.2, 0.9, 0.3, 1.1}, o);
    Point2 hand{0.25, 1.0};
    double worst = 0.0;
    for (int t = 0; t < 46; ++t, hand.x += 0.02) {
      const Estimate e = loc.process(row_at(0, hand, at(hand))).estimate;
      worst = std::max(worst, std::hypot(e.mean.x - hand.x, e.mean.y - hand.y));
    }
    EXPECT_LT(worst, 0.2) << "seed " << seed;
  }
}

// Rows with an unusable measurement only predict: the belief must move with the hand.
TEST(Localizer, PredictOnlyRowsMoveTheBeliefWithTheHand) {
  auto model = std::make_shared<PointModel>(0.0004, true);
  Localizer loc(model, kPrior, options());
  Point2 hand{0.3, 1.0};
  for (int t = 0; t < 10; ++t, hand.x += 0.02) loc.process(row_at(0, hand, at(hand)));
  Localizer::Output out;
  for (int t = 0; t < 40; ++t, hand.x += 0.02) {
    out = loc.process(row_at(0, hand, unusable()));
    EXPECT_TRUE(out.skipped);
    EXPECT_FALSE(out.reset);
  }
  hand.x -= 0.02;  // the last row's hand
  EXPECT_LT(std::hypot(out.estimate.mean.x - hand.x, out.estimate.mean.y - hand.y), 0.1)
      << "mean " << out.estimate.mean.x << " vs truth " << hand.x;
  EXPECT_EQ(loc.skipped_rows(), 40u);
}

TEST(Localizer, NonFiniteActionPredictsInPlaceAndCountsTheRow) {
  auto model = std::make_shared<PointModel>(0.0004, true);
  Localizer loc(model, kPrior, options());
  loc.process(row_at(0, {1.0, 1.0}, at({1.0, 1.0})));
  const auto out = loc.process(row_at(0, {kNaN, 1.0}, at({1.0, 1.0})));
  EXPECT_TRUE(out.skipped);
  EXPECT_TRUE(std::isfinite(out.estimate.mean.x) && std::isfinite(out.estimate.mean.y));
  EXPECT_EQ(loc.skipped_rows(), 1u);
}

TEST(Localizer, NewSwipeOrScanResetsFromTheSwipeSeed) {
  auto model = std::make_shared<PointModel>(0.01, true);
  // Swipe (0, 2) processed after swipe (0, 1) and on its own: identical estimates, because each
  // swipe restarts from the prior with swipe_seed(run seed, scan, swipe).
  std::vector<LogRow> first, second;
  for (int t = 0; t < 20; ++t) first.push_back(row_at(1, {0.2 + 0.02 * t, 0.5}, at({0.2 + 0.02 * t, 0.5})));
  for (int t = 0; t < 20; ++t) second.push_back(row_at(2, {0.2 + 0.02 * t, 1.5}, at({0.2 + 0.02 * t, 1.5})));
  Localizer both(model, kPrior, options(0.13, 9)), alone(model, kPrior, options(0.13, 9));
  for (const auto& r : first) EXPECT_EQ(both.process(r).reset, &r == &first.front());
  for (const auto& r : second) {
    const auto a = both.process(r), b = alone.process(r);
    EXPECT_EQ(a.reset, &r == &second.front());
    EXPECT_EQ(a.estimate.mean, b.estimate.mean);
    EXPECT_EQ(a.estimate.cov_xy, b.estimate.cov_xy);
  }
  // A new scan with the same swipe number is a new swipe too.
  EXPECT_TRUE(both.process(row_at(2, {0.2, 1.5}, at({0.2, 1.5}), 1)).reset);
  // The reset draws with the swipe's seed: the first estimate equals a filter reset with it.
  ParticleFilter reference(model, kPrior, options(0.13, 9).filter);
  reference.reset(swipe_seed(9, 0, 2));
  Localizer fresh(model, kPrior, options(0.13, 9));
  EXPECT_EQ(fresh.process(second.front()).estimate.mean, reference.step({0, 0}, second.front().z).mean);
}

TEST(Localizer, KeepBeliefCarriesTheBeliefAndTheActionAcrossSwipes) {
  auto model = std::make_shared<PointModel>(0.0004, true);
  auto o = options();
  o.keep_belief_across_swipes = true;
  Localizer keep(model, kPrior, o), restart(model, kPrior, options());
  Point2 hand{0.3, 0.5};
  for (int t = 0; t < 15; ++t, hand.x += 0.02) {
    keep.process(row_at(0, hand, at(hand)));
    restart.process(row_at(0, hand, at(hand)));
  }
  // The next swipe starts 0.8 in higher, its first row without a usable measurement: the kept belief
  // follows the hand's jump (the action spans the swipes), the restarted one is the prior's.
  const Point2 next{0.3, 1.3};
  const auto k = keep.process(row_at(1, next, unusable()));
  const auto r = restart.process(row_at(1, next, unusable()));
  EXPECT_FALSE(k.reset);
  EXPECT_TRUE(r.reset);
  EXPECT_LT(std::hypot(k.estimate.mean.x - next.x, k.estimate.mean.y - next.y), 0.1);
  EXPECT_LT(k.estimate.trace(), 0.05);
  EXPECT_GT(r.estimate.trace(), 0.3);  // uniform over the 2 x 2 in prior: trace 2 * 4 / 12
  EXPECT_NEAR(r.estimate.mean.x, 1.0, 0.3);
}

TEST(SwipeSeed, IsSplitMix64OfTheMixedIds) {
  // SplitMix64's first output from state 0 (the published reference value).
  EXPECT_EQ(swipe_seed(0, 0, 0), 0xE220A8397B1DCDAFULL);
  EXPECT_EQ(swipe_seed(1, 0, 0), 0x910A2DEC89025CC1ULL);
  // Deterministic, and distinct over neighbouring runs, scans and swipes.
  std::set<std::uint64_t> seen;
  for (std::uint64_t run = 1; run <= 3; ++run)
    for (long scan = 0; scan < 3; ++scan)
      for (long swipe = 0; swipe < 30; ++swipe) {
        EXPECT_EQ(swipe_seed(run, scan, swipe), swipe_seed(run, scan, swipe));
        seen.insert(swipe_seed(run, scan, swipe));
      }
  EXPECT_EQ(seen.size(), 3u * 3u * 30u);
  EXPECT_NE(swipe_seed(1, 0, 1), swipe_seed(1, 1, 0));  // scan and swipe are not interchangeable
}

}  // namespace
}  // namespace hapticloc
