// evaluate() on a constructed problem: a map whose two channels observe the state everywhere, a test
// scan of four swipes along +x through a feature at (1, 1). Its outputs are checked against their
// definitions (curve bins, summarize, the geometry taken from the sidecars) and for independence from
// the thread count; its errors name what is missing.
#include "hapticloc/eval/evaluation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "hapticloc/core/error.hpp"

namespace hapticloc {
namespace {

Measurement sense(Point2 p, Rng& rng, double sigma) {
  std::normal_distribution<double> n(0.0, sigma);
  Measurement z(2);
  z << p.x + 0.3 * p.y + n(rng), p.y - 0.2 * p.x + n(rng);
  return z;
}

std::shared_ptr<const HapticMap> grid_map(bool with_geometry) {
  Corpus c;
  c.source = "grid.csv";
  c.channels = ChannelLayout({"prop.a", "prop.b"});
  Rng rng(11);
  std::vector<LogRow> rows;
  for (int i = 0; i <= 40; ++i)
    for (int j = 0; j <= 40; ++j) {
      LogRow r;
      r.swipe = j;
      r.hand = {0.05 * i, 0.05 * j};
      r.state = r.hand;
      r.z = sense(r.hand, rng, 0.01);
      rows.push_back(r);
    }
  c.append(rows);
  if (with_geometry) {
    c.sidecar.feature = "map-feature";
    c.sidecar.feature_center = Point2{1.0, 1.0};
    c.sidecar.feature_radius = 0.25;
    c.sidecar.swipe_direction = {0.0, 1.0};
  }
  return HapticMap::build(c, MapConfig{30});
}

// Four swipes (scan 0, swipes 0..3) at y = 0.85 .. 1.15 along +x from 0.2 to 1.8.
Corpus test_scan(bool with_geometry) {
  Corpus c;
  c.source = "test.csv";
  c.channels = ChannelLayout({"prop.a", "prop.b"});
  Rng rng(5);
  std::vector<LogRow> rows;
  for (int s = 0; s < 4; ++s)
    for (int k = 0; k <= 80; ++k) {
      LogRow r;
      r.swipe = s;
      r.t = 0.01 * k;
      r.hand = {0.2 + 0.02 * k, 0.85 + 0.1 * s};
      r.state = r.hand;
      r.z = sense(r.hand, rng, 0.01);
      rows.push_back(r);
    }
  c.append(rows);
  if (with_geometry) {
    c.sidecar.feature = "bump";
    c.sidecar.feature_center = Point2{1.0, 1.0};
    c.sidecar.feature_radius = 0.3;
  }
  return c;
}

EvaluationConfig config(std::size_t threads) {
  EvaluationConfig cfg;
  cfg.models = {"proprio"};
  cfg.bin_width = 0.1;
  cfg.threads = threads;
  cfg.localizer.filter.seed = 7;
  return cfg;
}

TEST(Evaluate, CurvesAndSummariesFollowTheirDefinitions) {
  const auto map = grid_map(false);
  const Evaluation ev = evaluate(map, test_scan(true), config(1));
  EXPECT_EQ(ev.feature, "bump");
  EXPECT_EQ(ev.test_swipes, 4u);
  EXPECT_EQ(ev.seed, 7u);
  EXPECT_EQ(ev.feature_center, (Point2{1.0, 1.0}));
  EXPECT_DOUBLE_EQ(ev.feature_radius, 0.3);
  EXPECT_EQ(ev.swipe_direction, (Point2{1.0, 0.0}));
  ASSERT_EQ(ev.models.size(), 1u);
  const ModelEvaluation& m = ev.models[0];
  EXPECT_EQ(m.model, "proprio");
  EXPECT_EQ(m.steps, 4u * 81u);
  EXPECT_EQ(m.skipped_rows, 0u);
  // Positions along +x from the centre: -0.8 .. 0.8 in bins of 0.1, every bin reached by all swipes.
  ASSERT_EQ(m.curve.size(), 17u);
  EXPECT_NEAR(m.curve.front().position, -0.8, 1e-9);
  EXPECT_NEAR(m.curve.back().position, 0.8, 1e-9);
  std::size_t steps = 0;
  for (const auto& b : m.curve) {
    EXPECT_EQ(b.swipes, 4u);
    steps += b.count;
  }
  EXPECT_EQ(steps, m.steps);
  // The summary is summarize() of the curve with half the swipes required.
  const CurveSummary s = summarize(m.curve, 0.3, 2);
  EXPECT_DOUBLE_EQ(m.summary.window_mean_error, s.window_mean_error);
  EXPECT_DOUBLE_EQ(m.summary.post_contact_mean_error, s.post_contact_mean_error);
  EXPECT_DOUBLE_EQ(m.summary.min_mean_error, s.min_mean_error);
  // The channels observe the state: the filter localizes, far below the prior's error.
  EXPECT_LT(m.summary.window_mean_error, 0.1);
  EXPECT_GT(m.summary.prior_mean_error, 0.3);
  // The prior's error at a step is |prior mean - truth|, the prior mean being the map's centre (1, 1).
  // The first bin (-0.85 <= pos < -0.75) holds x = 0.20, 0.22, 0.24 of every swipe.
  double prior = 0.0;
  for (double x : {0.20, 0.22, 0.24})
    for (double y : {0.85, 0.95, 1.05, 1.15}) prior += std::hypot(1.0 - x, 1.0 - y) / 12.0;
  EXPECT_EQ(m.curve.front().count, 12u);
  EXPECT_NEAR(m.curve.front().mean_prior_error, prior, 1e-9);
}

TEST(Evaluate, IsIdenticalForAnyThreadCount) {
  const auto map = grid_map(false);
  auto cfg = config(1);
  cfg.models = {"proprio", "proprio"};
  const Evaluation a = evaluate(map, test_scan(true), cfg);
  cfg.threads = 3;
  const Evaluation b = evaluate(map, test_scan(true), cfg);
  ASSERT_EQ(a.models.size(), b.models.size());
  for (std::size_t m = 0; m < a.models.size(); ++m) {
    ASSERT_EQ(a.models[m].curve.size(), b.models[m].curve.size());
    for (std::size_t i = 0; i < a.models[m].curve.size(); ++i) {
      EXPECT_EQ(a.models[m].curve[i].mean_error, b.models[m].curve[i].mean_error);
      EXPECT_EQ(a.models[m].curve[i].mean_variance, b.models[m].curve[i].mean_variance);
    }
  }
  // The same model twice gives the same curve: each swipe is seeded from the run seed and the swipe.
  EXPECT_EQ(a.models[0].curve[3].mean_error, a.models[1].curve[3].mean_error);
}

TEST(Evaluate, GeometryComesFromTheMapWhenTheTestSidecarHasNone) {
  const auto map = grid_map(true);
  const Evaluation ev = evaluate(map, test_scan(false), config(1));
  EXPECT_EQ(ev.feature, "map-feature");
  EXPECT_DOUBLE_EQ(ev.feature_radius, 0.25);
  EXPECT_EQ(ev.swipe_direction, (Point2{0.0, 1.0}));
  // Along +y from (1, 1) the four swipes sit at -0.15 .. 0.15: at most four bins.
  EXPECT_LE(ev.models[0].curve.size(), 4u);
}

TEST(Evaluate, ErrorsNameWhatIsMissing) {
  const auto map = grid_map(false);
  // No ground truth.
  Corpus no_truth = test_scan(true);
  no_truth.state.resize(0, 2);
  EXPECT_THROW(evaluate(map, no_truth, config(1)), InputError);
  // Channels other than the map's.
  Corpus other = test_scan(true);
  other.channels = ChannelLayout({"prop.a", "prop.c"});
  EXPECT_THROW(evaluate(map, other, config(1)), InputError);
  // An unknown model.
  auto cfg = config(1);
  cfg.models = {"nope"};
  EXPECT_THROW(evaluate(map, test_scan(true), cfg), ConfigError);
}

// Issue 10: a log without a feature (no centre or radius in either sidecar) is evaluated by step and
// by distance travelled; the position figures are absent (NaN), the step figures follow their definitions.
TEST(Evaluate, WithoutAFeatureGivesStepAndDistanceFigures) {
  const auto map = grid_map(false);
  auto cfg = config(1);
  cfg.after_steps = 5;
  cfg.converge_threshold = 0.05;
  const Evaluation ev = evaluate(map, test_scan(false), cfg);
  EXPECT_FALSE(ev.has_feature);
  const ModelEvaluation& m = ev.models[0];
  EXPECT_TRUE(m.curve.empty());
  // 81 steps per swipe, all four swipes in every step bin; step numbers 1..81.
  ASSERT_EQ(m.step_curve.size(), 81u);
  EXPECT_DOUBLE_EQ(m.step_curve.front().position, 1.0);
  EXPECT_DOUBLE_EQ(m.step_curve.back().position, 81.0);
  for (const auto& b : m.step_curve) EXPECT_EQ(b.swipes, 4u);
  // Distance: the hand moves 0.02 in per row, 1.6 in per swipe: bins of 0.1 from 0 to 1.6.
  ASSERT_EQ(m.distance_curve.size(), 17u);
  EXPECT_NEAR(m.distance_curve.back().position, 1.6, 1e-9);
  const auto f = summary_figures(ev, m);
  EXPECT_TRUE(std::isnan(f.at("window_mean_error")));
  EXPECT_TRUE(std::isnan(f.at("pre_contact_mean_error")));
  EXPECT_DOUBLE_EQ(f.at("final_mean_error"), m.step_curve.back().mean_error);  // the step curve's last bin
  EXPECT_DOUBLE_EQ(f.at("swipe_final_mean_error"), m.step_curve.back().mean_error);  // equal-length swipes
  EXPECT_DOUBLE_EQ(f.at("error_after_steps"), m.step_curve[4].mean_error);
  // The channels observe the state: every swipe converges, and far below the prior's error.
  EXPECT_DOUBLE_EQ(f.at("converged_fraction"), 1.0);
  EXPECT_LT(f.at("final_mean_error"), 0.05);
  EXPECT_GT(f.at("prior_mean_error"), 0.3);
  // With a feature the same swipes give the same step curve (figures are added, not changed).
  const Evaluation with = evaluate(map, test_scan(true), cfg);
  EXPECT_EQ(with.models[0].step_curve.back().mean_error, m.step_curve.back().mean_error);
  EXPECT_FALSE(with.models[0].curve.empty());
}

TEST(Evaluate, StepSummaryFollowsItsDefinitions) {
  // Swipe A converges at step 3 (errors 0.5 0.3 0.04 0.03), B at step 2 then leaves and returns at
  // step 4 (0.2 0.01 0.2 0.01), C never (0.3 0.3), D is too short for N = 3 (0.02 0.02, converged at 1).
  std::vector<SwipeSteps> sw{{{0.5, 0.3, 0.04, 0.03}, {0, 1, 2, 3}},
                             {{0.2, 0.01, 0.2, 0.01}, {0, 2, 4, 6}},
                             {{0.3, 0.3}, {0, 1}},
                             {{0.02, 0.02}, {0, 5}}};
  const StepSummary t = summarize_steps(sw, {}, 3, 0.05);
  EXPECT_DOUBLE_EQ(t.swipe_final_mean_error, (0.03 + 0.01 + 0.3 + 0.02) / 4);
  EXPECT_DOUBLE_EQ(t.error_after_steps, (0.04 + 0.2) / 2);
  EXPECT_EQ(t.swipes_with_n_steps, 2u);
  EXPECT_DOUBLE_EQ(t.converged_fraction, 0.75);
  EXPECT_DOUBLE_EQ(t.mean_steps_to_converge, (3.0 + 4.0 + 1.0) / 3);
  EXPECT_DOUBLE_EQ(t.mean_distance_to_converge, (2.0 + 6.0 + 0.0) / 3);
}

TEST(Evaluate, SwipeRangesSplitOnSwipeAndScan) {
  Corpus c;
  c.channels = ChannelLayout({"prop.a"});
  std::vector<LogRow> rows(6);
  const long scans[6] = {0, 0, 0, 1, 1, 1}, swipes[6] = {0, 0, 1, 1, 1, 2};
  for (int i = 0; i < 6; ++i) {
    rows[i].scan = scans[i];
    rows[i].swipe = swipes[i];
    rows[i].z = Measurement::Zero(1);
  }
  c.append(rows);
  const auto r = swipe_ranges(c);
  ASSERT_EQ(r.size(), 4u);
  EXPECT_EQ(r[0], (std::pair<std::size_t, std::size_t>{0, 2}));
  EXPECT_EQ(r[1], (std::pair<std::size_t, std::size_t>{2, 3}));
  EXPECT_EQ(r[2], (std::pair<std::size_t, std::size_t>{3, 5}));
  EXPECT_EQ(r[3], (std::pair<std::size_t, std::size_t>{5, 6}));
}

}  // namespace
}  // namespace hapticloc
