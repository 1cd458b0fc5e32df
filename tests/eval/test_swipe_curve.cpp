// SwipeCurve, summarize and position_along_swipe on constructed inputs whose answers are known.
#include "hapticloc/eval/swipe_curve.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace hapticloc {
namespace {

TEST(PositionAlongSwipe, ProjectsOntoTheSwipeDirectionFromTheCentre) {
  EXPECT_DOUBLE_EQ(position_along_swipe({1.5, 0.7}, {1.0, 0.7}, {1.0, 0.0}), 0.5);
  EXPECT_DOUBLE_EQ(position_along_swipe({0.4, 9.0}, {1.0, 0.7}, {1.0, 0.0}), -0.6);  // lateral offset ignored
  EXPECT_DOUBLE_EQ(position_along_swipe({1.0, 2.0}, {1.0, 0.7}, {0.0, -1.0}), -1.3);  // swiping towards -y
  const double s = std::sqrt(0.5);
  EXPECT_NEAR(position_along_swipe({1.0, 1.0}, {0.0, 0.0}, {s, s}), std::sqrt(2.0), 1e-12);
}

TEST(SwipeCurve, BinsByRoundedPositionAndAveragesPerBin) {
  SwipeCurve c(0.1);
  EXPECT_DOUBLE_EQ(c.bin_width(), 0.1);
  c.add(1, 0.04, 1.0, 0.5, 2.0);   // bin 0
  c.add(1, -0.04, 3.0, 1.5, 4.0);  // bin 0
  c.add(2, 0.06, 5.0, 2.0, 6.0);   // bin 1 (0.06 rounds to 0.1)
  c.add(2, 0.01, 2.0, 1.0, 3.0);   // bin 0, another swipe
  c.add(3, std::numeric_limits<double>::quiet_NaN(), 1.0, 1.0, 1.0);  // non-finite: ignored
  const auto b = c.bins();
  ASSERT_EQ(b.size(), 2u);
  EXPECT_DOUBLE_EQ(b[0].position, 0.0);
  EXPECT_EQ(b[0].count, 3u);
  EXPECT_EQ(b[0].swipes, 2u);
  EXPECT_DOUBLE_EQ(b[0].mean_error, 2.0);
  EXPECT_DOUBLE_EQ(b[0].mean_variance, 1.0);
  EXPECT_DOUBLE_EQ(b[0].mean_prior_error, 3.0);
  EXPECT_NEAR(b[1].position, 0.1, 1e-12);
  EXPECT_EQ(b[1].count, 1u);
  EXPECT_EQ(b[1].swipes, 1u);
  EXPECT_DOUBLE_EQ(b[1].mean_error, 5.0);
}

TEST(SwipeCurve, MergeSumsCountsAndUnitesSwipes) {
  SwipeCurve a(0.05), b(0.05);
  a.add(1, -0.2, 1.0, 0.1, 1.0);
  a.add(1, 0.0, 1.0, 0.1, 1.0);
  b.add(2, 0.0, 3.0, 0.3, 1.0);
  b.add(1, 0.0, 2.0, 0.2, 1.0);  // swipe 1 already counted in a's bin
  b.add(2, 0.3, 4.0, 0.4, 1.0);
  a.merge(b);
  const auto bins = a.bins();
  ASSERT_EQ(bins.size(), 3u);
  EXPECT_NEAR(bins[0].position, -0.2, 1e-12);
  EXPECT_DOUBLE_EQ(bins[1].position, 0.0);
  EXPECT_EQ(bins[1].count, 3u);
  EXPECT_EQ(bins[1].swipes, 2u);
  EXPECT_DOUBLE_EQ(bins[1].mean_error, 2.0);
  EXPECT_NEAR(bins[2].position, 0.3, 1e-12);
}

CurveBin bin(double pos, double err, double var, std::size_t swipes = 10, double prior = 1.0, std::size_t count = 10) {
  return {pos, count, swipes, err, var, prior};
}

// A curve over [-1, 1] in steps of 0.1, radius 0.35 (no bin on a window's edge): error = 1 + pos * 10
// (distinct per bin), variance = 2 + pos. Every window has a mean that can be computed by hand.
std::vector<CurveBin> ramp() {
  std::vector<CurveBin> b;
  for (int i = -10; i <= 10; ++i) b.push_back(bin(0.1 * i, 1.0 + i, 2.0 + 0.1 * i));
  return b;
}

TEST(Summarize, WindowsOfTheFeatureRadius) {
  const CurveSummary s = summarize(ramp(), 0.35, 5);
  // window |pos| <= r: i = -3..3 -> mean error 1, mean variance 2
  EXPECT_NEAR(s.window_mean_error, 1.0, 1e-12);
  EXPECT_NEAR(s.window_mean_variance, 2.0, 1e-12);
  // pre-contact pos < -r: i = -10..-4 -> error mean 1 - 7 = -6, variance 2 - 0.7
  EXPECT_NEAR(s.pre_contact_mean_error, -6.0, 1e-12);
  EXPECT_NEAR(s.pre_contact_mean_variance, 1.3, 1e-12);
  // post-contact 0 <= pos <= r: i = 0..3 -> error mean 1 + 1.5 = 2.5 (not the whole feature window)
  EXPECT_NEAR(s.post_contact_mean_error, 2.5, 1e-12);
  EXPECT_NEAR(s.min_mean_error, -9.0, 1e-12);
  EXPECT_NEAR(s.min_at, -1.0, 1e-12);
  EXPECT_NEAR(s.final_mean_error, 11.0, 1e-12);
  EXPECT_NEAR(s.prior_mean_error, 1.0, 1e-12);
}

// The post-contact window is [0, r] (the fingers have crossed the feature's centre), distinct from
// the whole feature [-r, r]: a curve that is high before the centre and low after it separates them.
TEST(Summarize, PostContactWindowStartsAtTheCentreNotAtTheNearEdge) {
  std::vector<CurveBin> b;
  for (int i = -10; i <= 10; ++i) b.push_back(bin(0.05 * i, i < 0 ? 0.8 : 0.1, 0.01));
  const CurveSummary s = summarize(b, 0.27, 1);
  EXPECT_NEAR(s.post_contact_mean_error, 0.1, 1e-12);
  EXPECT_GT(s.window_mean_error, 0.3);  // the whole feature includes the high half
}

TEST(Summarize, BinsWithFewSwipesAreLeftOutOfEveryFigure) {
  std::vector<CurveBin> b = ramp();
  b.front().swipes = 1;  // pos -1.0 with error -9 cannot set the minimum
  b.back().swipes = 1;   // pos 1.0 is not the final bin
  b[10].swipes = 2;      // pos 0 (error 1) leaves the windows
  const CurveSummary s = summarize(b, 0.35, 3);
  EXPECT_NEAR(s.min_mean_error, -8.0, 1e-12);
  EXPECT_NEAR(s.min_at, -0.9, 1e-12);
  EXPECT_NEAR(s.final_mean_error, 10.0, 1e-12);
  EXPECT_NEAR(s.window_mean_error, 1.0, 1e-12);         // i = -3..3 without 0: (-2 - 1 + 0 + 2 + 3 + 4) / 6
  EXPECT_NEAR(s.post_contact_mean_error, 3.0, 1e-12);   // i = 1..3: 2, 3, 4
}

TEST(Summarize, PriorErrorIsWeightedBySteps) {
  std::vector<CurveBin> b{bin(-0.5, 1, 1, 5, 2.0, 10), bin(0.0, 1, 1, 5, 5.0, 30)};
  EXPECT_NEAR(summarize(b, 0.1, 1).prior_mean_error, (2.0 * 10 + 5.0 * 30) / 40, 1e-12);
}

TEST(Summarize, EmptyWindowsAreNaN) {
  const CurveSummary s = summarize({bin(0.5, 1.0, 1.0)}, 0.1, 1);
  EXPECT_TRUE(std::isnan(s.window_mean_error));
  EXPECT_TRUE(std::isnan(s.pre_contact_mean_error));
  EXPECT_TRUE(std::isnan(s.post_contact_mean_error));
  EXPECT_NEAR(s.final_mean_error, 1.0, 1e-12);
  const CurveSummary none = summarize({}, 0.1, 1);
  EXPECT_TRUE(std::isnan(none.min_mean_error));
  EXPECT_TRUE(std::isnan(none.prior_mean_error));
}

}  // namespace
}  // namespace hapticloc
