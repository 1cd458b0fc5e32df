#include "hapticloc/sim/swipe_simulator.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "hapticloc/core/error.hpp"

namespace hapticloc::sim {
namespace {

constexpr std::uint64_t kSeed = 20120514;

// One simulated bump run shared by the tests of this file (simulating takes ~0.1 s).
const SimulatedData& bump_run() {
  static const SimulatedData data = simulate(SimConfig{}, kSeed);
  return data;
}

// Row ranges [begin, end) of each (scan, swipe).
std::vector<std::pair<std::size_t, std::size_t>> swipes_of(const Corpus& c) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  std::size_t b = 0;
  for (std::size_t i = 1; i <= c.size(); ++i)
    if (i == c.size() || c.scan[i] != c.scan[b] || c.swipe[i] != c.swipe[b]) out.emplace_back(b, i), b = i;
  return out;
}

double tactile_distance(const Measurement& a, const Measurement& b, int first) {
  return (a.segment(first, kGauges) - b.segment(first, kGauges)).norm();
}

TEST(SwipeSimulator, TrainingCorpusFollowsTheProtocolOfSectionIIIA) {
  const Corpus& c = bump_run().train;
  EXPECT_EQ(c.size(), 6u * 23u * 182u);  // ~25,000 pairs
  ASSERT_TRUE(c.has_state());
  const auto sw = swipes_of(c);
  ASSERT_EQ(sw.size(), 6u * 23u);
  std::vector<double> steps;
  for (const auto& [b, e] : sw) {
    EXPECT_EQ(e - b, 182u);
    for (std::size_t i = b + 1; i < e; ++i) {
      const auto ii = static_cast<Eigen::Index>(i);
      steps.push_back(c.state(ii, 0) - c.state(ii - 1, 0));
      EXPECT_GT(c.t[i], c.t[i - 1]);
    }
  }
  const double mean = std::accumulate(steps.begin(), steps.end(), 0.0) / steps.size();
  double var = 0;
  for (double s : steps) var += (s - mean) * (s - mean);
  const double cv = std::sqrt(var / steps.size()) / mean;
  EXPECT_NEAR(mean, 0.011, 0.001);
  EXPECT_GT(cv, 0.1);  // stiction: irregular spacing (Fig. 5b)
  EXPECT_LT(cv, 0.6);
  EXPECT_GT(*std::min_element(steps.begin(), steps.end()), 0.0);  // never backwards

  // Swipes of a scan are ~0.1 in apart; the thumb travels along +x at ~1.3 in/s.
  for (long scan = 0; scan < 6; ++scan) {
    std::vector<double> ys;
    for (const auto& [b, e] : sw) {
      if (c.scan[b] != scan) continue;
      ys.push_back(c.state.col(1).segment(static_cast<Eigen::Index>(b), static_cast<Eigen::Index>(e - b)).mean());
    }
    ASSERT_EQ(ys.size(), 23u);
    EXPECT_NEAR((ys.back() - ys.front()) / 22.0, 0.1, 0.005);
  }
  const auto [b0, e0] = sw.front();
  const double speed = (c.state(static_cast<Eigen::Index>(e0 - 1), 0) - c.state(static_cast<Eigen::Index>(b0), 0)) /
                       (c.t[e0 - 1] - c.t[b0]);
  EXPECT_NEAR(speed, 1.3, 0.2);
  // The patch is ~2.25 x 2.25 in.
  const Box2 box = bounding_box(c.state);
  EXPECT_NEAR(box.width(), 2.1, 0.2);
  EXPECT_NEAR(box.height(), 2.25, 0.15);
  // Rows carry their CSV line and hand = state + a fixed base-frame offset.
  for (std::size_t i = 0; i < c.size(); i += 997) {
    const auto ii = static_cast<Eigen::Index>(i);
    EXPECT_EQ(c.line[i], i + 2);
    EXPECT_NEAR(c.hand(ii, 0) - c.state(ii, 0), -14.6, 1e-9);
    EXPECT_NEAR(c.hand(ii, 1) - c.state(ii, 1), 3.2, 1e-9);
  }
}

TEST(SwipeSimulator, TestScanIsTwentySwipesCentredOnTheFeature) {
  const Corpus& c = bump_run().test;
  const auto sw = swipes_of(c);
  ASSERT_EQ(sw.size(), 20u);
  std::vector<double> ys;
  for (const auto& [b, e] : sw) {
    EXPECT_EQ(c.scan[b], 6);  // follows the six training scans
    ys.push_back(c.state.col(1).segment(static_cast<Eigen::Index>(b), static_cast<Eigen::Index>(e - b)).mean());
  }
  const Point2 center = *c.sidecar.feature_center;
  EXPECT_NEAR(std::accumulate(ys.begin(), ys.end(), 0.0) / 20.0, center.y, 0.02);
  // Auto spacing spreads the swipes over the lines where a fingertip's centre crosses the feature:
  // 2 R + (middle - index lateral offset), about 0.084 in apart for the bump ("approximately 0.1 in").
  const sim::HandConfig hand;
  const double band = 2.0 * sim::Feature::bump().outer_radius + (hand.middle_offset.y - hand.index_offset.y);
  EXPECT_NEAR((ys.back() - ys.front()) / 19.0, band / 19.0, 0.005);
  EXPECT_NEAR(band / 19.0, 0.1, 0.02);
  EXPECT_EQ(c.sidecar.extra.at("scan_kind"), "test");
  EXPECT_EQ(bump_run().train.sidecar.extra.at("scan_kind"), "train");
}

TEST(SwipeSimulator, ChannelsRangesAndUnitNormTactileVectors) {
  const Corpus& c = bump_run().train;
  const auto& names = c.channels.names();
  ASSERT_EQ(names.size(), 19u);
  EXPECT_EQ(names[0], "prop.d_index_middle");
  EXPECT_EQ(names[1], "prop.d_index_thumb");
  EXPECT_EQ(names[2], "prop.d_middle_thumb");
  EXPECT_EQ(names[3], "tact.index_tip.0");
  EXPECT_EQ(names[18], "tact.middle_tip.7");
  EXPECT_EQ(c.channels.tactile_sensors(), (std::vector<std::string>{"index_tip", "middle_tip"}));
  EXPECT_TRUE(c.z.allFinite());
  for (int k = 0; k < 3; ++k) {
    // Paper's order of magnitude (Fig. 6: 0.01 - 0.97 in), and a real response to the bump.
    EXPECT_GT(c.z.col(k).minCoeff(), 0.01) << names[static_cast<std::size_t>(k)];
    EXPECT_LT(c.z.col(k).maxCoeff(), 0.97) << names[static_cast<std::size_t>(k)];
    EXPECT_GT(c.z.col(k).maxCoeff() - c.z.col(k).minCoeff(), 0.08) << names[static_cast<std::size_t>(k)];
  }
  for (Eigen::Index i = 0; i < c.z.rows(); ++i) {
    ASSERT_NEAR(c.z.row(i).segment(3, 8).norm(), 1.0, 1e-12);
    ASSERT_NEAR(c.z.row(i).segment(11, 8).norm(), 1.0, 1e-12);
  }
}

TEST(SwipeSimulator, SidecarDescribesFeatureHandAndRun) {
  const Sidecar& s = bump_run().train.sidecar;
  EXPECT_EQ(s.unit, "inch");
  EXPECT_EQ(s.feature, "bump");
  ASSERT_TRUE(s.feature_center && s.feature_radius && s.hand);
  EXPECT_EQ(*s.feature_center, Feature::bump().center);
  EXPECT_DOUBLE_EQ(*s.feature_radius, 0.5);
  EXPECT_EQ(s.swipe_direction, (Point2{1.0, 0.0}));
  EXPECT_TRUE(s.on_feature.contains(*s.feature_center));
  EXPECT_TRUE(s.on_feature.contains(*s.feature_center + Point2{0.6, 0.0}));
  EXPECT_FALSE(s.on_feature.contains(*s.feature_center + Point2{0.7, 0.0}));
  EXPECT_TRUE(s.hand->has("index_tip") && s.hand->has("middle_tip"));
  EXPECT_EQ(s.extra.at("seed").get<std::uint64_t>(), kSeed);
  EXPECT_EQ(sim_config_from_json(s.extra.at("simulator")).feature, "bump");
}

TEST(SwipeSimulator, SameSeedIdenticalOtherSeedDifferent) {
  const SimulatedData again = simulate(SimConfig{}, kSeed);
  EXPECT_EQ(again.train.z, bump_run().train.z);
  EXPECT_EQ(again.train.state, bump_run().train.state);
  EXPECT_EQ(again.test.z, bump_run().test.z);
  EXPECT_EQ(again.train.t, bump_run().train.t);
  const SimulatedData other = simulate(SimConfig{}, kSeed + 1);
  EXPECT_NE(other.train.z, bump_run().train.z);
  EXPECT_NE(other.test.state, bump_run().test.state);
}

TEST(SwipeSimulator, TrainingStatesAreSlightlyWrongTestStatesExact) {
  const SwipeSimulator sim(SimConfig{}, kSeed);
  Rng rng(3);
  SwipeRequest req;
  req.start = {0.13, 0.9};
  req.material_shift = {0.015, -0.01};
  SwipeGenerator gen = sim.swipe(req, rng);
  LogRow row;
  SampleTruth truth;
  int n = 0;
  while (gen.next(row, &truth)) {
    ++n;
    EXPECT_NEAR(truth.material_position.x - row.state->x, 0.015, 1e-12);
    EXPECT_NEAR(truth.material_position.y - row.state->y, -0.01, 1e-12);
    EXPECT_EQ(row.z.size(), 19);
  }
  EXPECT_EQ(n, 182);
  EXPECT_FALSE(gen.next(row));
  // Per-swipe shifts in the training corpus: ~0.04 in (config sigma 0.03 per axis); none in the test scan.
  EXPECT_DOUBLE_EQ(SimConfig{}.noise.test_material_shift_sigma, 0.0);
  EXPECT_DOUBLE_EQ(SimConfig{}.noise.test_edge_drag_sigma, 0.0);
  EXPECT_NEAR(SimConfig{}.noise.material_shift_sigma * std::sqrt(2.0), 0.042, 0.005);
}

// Section III-A: shifts are stochastic near feature edges, not elsewhere. The drag reaches the
// physics only while a fingertip rides the rim, in full on it, and never off the feature.
TEST(SwipeSimulator, EdgeDragActsOnlyWhereAFingertipRidesTheRim) {
  const SwipeSimulator sim(SimConfig{}, kSeed);
  const Feature& f = sim.feature();
  const Point2 mo = sim.hand().offset(Finger::Middle);
  EXPECT_DOUBLE_EQ(sim.edge_drag_weight(f.center + Point2{f.edge_radius, 0.0} - mo), 1.0);
  EXPECT_DOUBLE_EQ(sim.edge_drag_weight(f.center + Point2{-1.2, -1.0}), 0.0);
  for (double x = -1.0; x <= 1.0; x += 0.05)
    for (double y = -1.0; y <= 1.0; y += 0.05) {
      const double w = sim.edge_drag_weight(f.center + Point2{x, y});
      EXPECT_GE(w, 0.0);
      EXPECT_LE(w, 1.0);
    }
  Rng rng(4);
  SwipeRequest req;
  req.start = {f.center.x - 1.0, f.center.y + f.edge_radius - mo.y};  // middle tip along the rim
  req.edge_drag = {0.1, -0.05};
  SwipeGenerator gen = sim.swipe(req, rng);
  LogRow row;
  SampleTruth truth;
  int dragged = 0, exact = 0;
  while (gen.next(row, &truth)) {
    const Point2 d = truth.material_position - *row.state;
    const double w = sim.edge_drag_weight(*row.state);
    EXPECT_NEAR(d.x, 0.1 * w, 1e-12);
    EXPECT_NEAR(d.y, -0.05 * w, 1e-12);
    dragged += w > 0.9;
    exact += w == 0.0;
  }
  EXPECT_GT(dragged, 5);
  EXPECT_GT(exact, 20);
}

TEST(SwipeSimulator, AppendSwipeStreamsTheSameRowsAsTheGenerator) {
  const SwipeSimulator sim(SimConfig{}, kSeed);
  SwipeRequest req;
  req.start = {0.13, 1.4};
  req.samples = 50;
  Rng a(5), b(5);
  Corpus c;
  sim.append_swipe(req, a, c);
  sim.append_swipe(req, a, c);  // a second swipe, other random draws
  ASSERT_EQ(c.size(), 100u);
  SwipeGenerator gen = sim.swipe(req, b);
  LogRow row;
  for (std::size_t i = 0; gen.next(row); ++i) {
    EXPECT_EQ(c.z.row(static_cast<Eigen::Index>(i)).transpose(), row.z);
    EXPECT_EQ(c.line[i], i + 2);
  }
  EXPECT_NE(c.z.row(0), c.z.row(50));
}

// Fig. 10: a fingertip skirting the rim stays on or slides off, per swipe. Simulate the same line
// many times with path noise off: the middle finger's peak displacement splits into two clusters
// that match the latent Bernoulli, and disappears when edge slip is turned off.
TEST(SwipeSimulator, FeatureEdgesGiveBimodalMeasurements) {
  auto peaks = [](const SimConfig& cfg, std::vector<int>* states) {
    const SwipeSimulator sim(cfg, kSeed);
    const Point2 c = sim.feature().center;
    std::vector<double> out;
    for (int s = 0; s < 60; ++s) {
      Rng rng(derive_seed(77, static_cast<std::uint64_t>(s)));
      SwipeRequest req;
      // Middle contact line passes 0.47 in from the centre: along the rim.
      req.start = {c.x - 1.0, c.y + 0.47 - cfg.hand.middle_offset.y};
      SwipeGenerator gen = sim.swipe(req, rng);
      LogRow row;
      SampleTruth truth;
      double peak = 0;
      while (gen.next(row, &truth)) peak = std::max(peak, row.z(2));
      out.push_back(peak);
      if (states) states->push_back(truth.edge_state[1]);
    }
    return out;
  };
  SimConfig cfg;
  cfg.noise.wander_sigma = cfg.noise.lateral_offset_sigma = 0.0;
  std::vector<int> states;
  const auto v = peaks(cfg, &states);
  std::vector<double> on, off;
  for (std::size_t i = 0; i < v.size(); ++i) (states[i] < 0 ? on : off).push_back(v[i]);
  ASSERT_GE(on.size(), 15u);
  ASSERT_GE(off.size(), 15u);
  auto mean = [](const std::vector<double>& x) { return std::accumulate(x.begin(), x.end(), 0.0) / x.size(); };
  auto sd = [&](const std::vector<double>& x) {
    double m = mean(x), s = 0;
    for (double y : x) s += (y - m) * (y - m);
    return std::sqrt(s / x.size());
  };
  EXPECT_GT(mean(on) - mean(off), 0.03);  // staying on keeps the finger up
  EXPECT_GT(mean(on) - mean(off), 3.0 * std::max(sd(on), sd(off)));
  // Without edge slip the spread across swipes is only squeeze and sensor noise.
  cfg.noise.edge_slip = 0.0;
  const auto u = peaks(cfg, nullptr);
  EXPECT_LT(sd(u), 0.4 * sd(v));
}

// Section III-A, Fig. 5c/5d: proprioception responds most on top of the feature, tactile on its edges.
TEST(SwipeSimulator, ProprioOnTopTactileOnEdges) {
  const SwipeSimulator sim(SimConfig{}, kSeed);
  const Point2 c = sim.feature().center;
  const Point2 mo = sim.hand().offset(Finger::Middle);
  const Measurement rest = sim.noise_free(c + Point2{-1.0, -0.75} - mo);  // middle tip far from the bump
  double prop_top = 0, prop_edge = 0, tact_top = 0, tact_edge = 0;
  int n_top = 0, n_edge = 0;
  for (double x = -0.6; x <= 0.6; x += 0.02)
    for (double y = -0.6; y <= 0.6; y += 0.02) {
      const double r = std::hypot(x, y);
      const bool top = r < 0.25, edge = r > 0.42 && r < 0.52;
      if (!top && !edge) continue;
      const Measurement z = sim.noise_free(c + Point2{x, y} - mo);  // middle contact at c + (x, y)
      const double dp = std::abs(z(2) - rest(2));
      const double dt = tactile_distance(z, rest, 11);
      if (top) prop_top += dp, tact_top += dt, ++n_top;
      else prop_edge += dp, tact_edge += dt, ++n_edge;
    }
  prop_top /= n_top, prop_edge /= n_edge, tact_top /= n_top, tact_edge /= n_edge;
  EXPECT_GT(prop_top, 1.5 * prop_edge);
  EXPECT_GT(tact_edge, 3.0 * tact_top);
  EXPECT_GT(prop_top, 0.15);
}

// Along the middle finger's centre line through each feature: how long the proprioceptive response
// lasts (grommet narrow) and how much the measurement keeps changing inside (snap informative).
TEST(SwipeSimulator, GrommetResponseIsNarrowSnapIsInformativeThroughout) {
  std::map<std::string, double> extent, interior_change;
  for (const auto& name : feature_names()) {
    SimConfig cfg;
    cfg.feature = name;
    const SwipeSimulator sim(cfg, kSeed);
    const Point2 c = sim.feature().center;
    const Point2 mo = sim.hand().offset(Finger::Middle);
    const Measurement rest = sim.noise_free(c + Point2{-1.0, 0.0} - mo);
    double len = 0, change = 0;
    Measurement prev = sim.noise_free(c + Point2{-0.3, 0.0} - mo);
    for (double x = -0.8; x <= 0.8; x += 0.005) {
      const Measurement z = sim.noise_free(c + Point2{x, 0.0} - mo);
      if (std::abs(z(2) - rest(2)) > 0.01) len += 0.005;
      if (x > -0.3 && x <= 0.3) {
        change += tactile_distance(z, prev, 11) + 10.0 * std::abs(z(2) - prev(2));
        prev = z;
      }
    }
    extent[name] = len;
    interior_change[name] = change;
  }
  EXPECT_LT(extent["grommet"], 0.75 * extent["bump"]);
  EXPECT_LT(extent["grommet"], 0.75 * extent["snap"]);
  EXPECT_GT(interior_change["snap"], 2.0 * interior_change["bump"]);
}

TEST(SwipeSimulator, RejectsBadConfigurations) {
  SimConfig cfg;
  cfg.feature = "button";
  EXPECT_THROW(SwipeSimulator(cfg, 1), ConfigError);
  cfg = SimConfig{};
  cfg.noise.prop_sigma = -1;
  EXPECT_THROW(simulate(cfg, 1), ConfigError);
  cfg = SimConfig{};
  cfg.noise.edge_stay_probability = 1.5;
  EXPECT_THROW(simulate(cfg, 1), ConfigError);
  cfg = SimConfig{};
  cfg.noise.edge_drag_sigma = -0.1;
  EXPECT_THROW(simulate(cfg, 1), ConfigError);
  cfg = SimConfig{};
  cfg.protocol.samples_per_swipe = 0;
  EXPECT_THROW(simulate(cfg, 1), ConfigError);
  cfg = SimConfig{};
  cfg.hand.tip_radius = std::nan("");
  EXPECT_THROW(simulate(cfg, 1), ConfigError);
}

TEST(SwipeSimulator, EveryFeatureSimulates) {
  for (const auto& name : feature_names()) {
    SimConfig cfg;
    cfg.feature = name;
    cfg.protocol.train_scans = 1;
    const SimulatedData d = simulate(cfg, 9);
    EXPECT_EQ(d.train.size(), 23u * 182u);
    EXPECT_TRUE(d.train.z.allFinite());
    EXPECT_EQ(d.test.sidecar.feature, name);
    EXPECT_GT(d.train.z.col(2).maxCoeff() - d.train.z.col(2).minCoeff(), 0.03) << name;
  }
}

}  // namespace
}  // namespace hapticloc::sim
