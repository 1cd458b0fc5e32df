#include "hapticloc/models/on_off_mixture_model.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <numbers>

#include "hapticloc/core/error.hpp"
#include "hapticloc/models/gaussian.hpp"
#include "synthetic.hpp"

namespace hapticloc {
namespace {

using ::testing::HasSubstr;

std::shared_ptr<const HapticMap> small_map(Corpus c = testing::synthetic_corpus(61, 1, 0.05, 0.1)) {
  return HapticMap::build(c);
}

// Brute force Eq. 11-12: product over sensors; on-feature: dense Eq. 9 over the training pairs whose
// own sensor position is on-feature; off-feature: one Gaussian with the 1/n moments of the others.
double brute_onoff(const HapticMap& map, const std::vector<ChannelGroup>& groups, const HandGeometry& hand,
                   const Region& region, const ModelConfig& cfg, Point2 x, const Measurement& z) {
  double total = 0.0;
  const double sx = cfg.gmm_sigma_x, st = cfg.gmm_sigma_t;
  for (const auto& g : groups) {
    const Point2 o = hand.sensor_offsets.at(g.sensor);
    const auto d = static_cast<Eigen::Index>(g.channels.size());
    std::vector<double> lphi, lterm;
    Eigen::MatrixXd off_rows(0, d);
    for (Eigen::Index i = 0; i < map.states().rows(); ++i) {
      const Point2 xi{map.states()(i, 0), map.states()(i, 1)};
      Eigen::VectorXd zi(d);
      for (Eigen::Index c = 0; c < d; ++c) zi(c) = map.measurements()(i, static_cast<Eigen::Index>(g.channels[static_cast<std::size_t>(c)]));
      if (region.contains(xi + o)) {
        const Point2 a = (xi + o) - (x + o);
        const double log_phi = -std::log(2.0 * std::numbers::pi * sx) - (a.x * a.x + a.y * a.y) / (2.0 * sx);
        double dz2 = 0.0;
        for (Eigen::Index c = 0; c < d; ++c) dz2 += std::pow(z(static_cast<Eigen::Index>(g.channels[static_cast<std::size_t>(c)])) - zi(c), 2);
        lphi.push_back(log_phi);
        lterm.push_back(log_phi - 0.5 * static_cast<double>(d) * std::log(2.0 * std::numbers::pi * st) - dz2 / (2.0 * st));
      } else {
        off_rows.conservativeResize(off_rows.rows() + 1, d);
        off_rows.row(off_rows.rows() - 1) = zi.transpose();
      }
    }
    Eigen::VectorXd zs(d);
    for (Eigen::Index c = 0; c < d; ++c) zs(c) = z(static_cast<Eigen::Index>(g.channels[static_cast<std::size_t>(c)]));
    if (region.contains(x + o)) {
      total += log_sum_exp(lterm) - log_sum_exp(lphi);
    } else {
      const Eigen::VectorXd mean = off_rows.colwise().mean().transpose();
      const Eigen::MatrixXd cen = off_rows.rowwise() - mean.transpose();
      Eigen::MatrixXd cov = cen.transpose() * cen / static_cast<double>(off_rows.rows());
      for (Eigen::Index c = 0; c < d; ++c)
        cov(c, c) += std::pow(cfg.floor_fraction * map.channel_std()(static_cast<Eigen::Index>(g.channels[static_cast<std::size_t>(c)])), 2);
      const Eigen::VectorXd dz = zs - mean;
      total += -0.5 * (dz.dot(cov.inverse() * dz) + std::log(cov.determinant()) +
                       static_cast<double>(d) * std::log(2.0 * std::numbers::pi));
    }
  }
  return total;
}

TEST(OnOffMixtureModel, EqualsBruteForceEq11And12) {
  const auto map = small_map();
  ModelConfig cfg;
  cfg.state_grid = 0.0;  // exact reference path
  cfg.gmm_cutoff_sigmas = 100.0;  // visit every on-feature point: exact Eq. 9
  const auto groups = tactile_groups(map->channels(), "tact.*");
  OnOffMixtureModel model(map, groups, cfg);
  ASSERT_EQ(model.sensors().size(), 2u);
  Rng rng(62);
  std::uniform_real_distribution<double> u(-0.3, 2.3);
  StateMatrix s(40, 2);
  for (Eigen::Index i = 0; i < s.rows(); ++i) s.row(i) << u(rng), u(rng);
  const Point2 t = testing::true_state();
  s.row(0) << t.x, t.y;
  const Measurement z = testing::synthetic_measurement(t, rng);
  Eigen::VectorXd out(s.rows());
  model.log_likelihood(s, z, out);
  int on = 0, off = 0;
  for (Eigen::Index i = 0; i < s.rows(); ++i) {
    const Point2 x{s(i, 0), s(i, 1)};
    for (const auto& sensor : model.sensors()) (model.region().contains(x + sensor.offset) ? on : off)++;
    EXPECT_NEAR(out(i), brute_onoff(*map, groups, *map->meta().hand, map->meta().on_feature, cfg, x, z), 1e-7)
        << "state " << i;
  }
  EXPECT_GT(on, 5);  // both branches exercised
  EXPECT_GT(off, 5);
}

TEST(OnOffMixtureModel, AllOffFeatureStatesShareOneLikelihood) {
  // Section IV-A: off-feature hypotheses are lumped into one null hypothesis.
  const auto map = small_map();
  OnOffMixtureModel model(map, tactile_groups(map->channels(), "tact.*"));
  StateMatrix s(3, 2);
  s << 0.05, 0.3, 1.9, 0.1, -40.0, 70.0;
  Rng rng(63);
  const Measurement z = testing::synthetic_measurement(testing::flat_state(), rng);
  Eigen::VectorXd out(3);
  model.log_likelihood(s, z, out);
  ASSERT_TRUE(std::isfinite(out(0)));
  EXPECT_EQ(out(0), out(1));
  EXPECT_EQ(out(0), out(2));
}

// On a lattice each node's branch is precomputed per sensor (on_node_bits): it must be the region's
// answer at the sensor's position A_s(node), for a union of a disc and a box, and the nodes' values
// must follow it (an off node is the off-feature Gaussian, Eq. 12).
TEST(OnOffMixtureModel, OnALatticeEachNodeTakesTheBranchOfItsSensorPosition) {
  const auto map = small_map();
  ModelConfig cfg;
  Region region;
  region.discs.push_back({testing::kBumpCenter, 0.3});
  region.boxes.push_back(Box2{0.2, 0.1, 0.6, 0.4});  // x_min, y_min, x_max, y_max
  cfg.on_feature = region;
  OnOffMixtureModel model(map, tactile_groups(map->channels(), "tact.*"), cfg);
  const StateLattice& lat = *model.lattice();
  std::size_t on = 0, off = 0;
  for (long j = 0; j < lat.ny; ++j)
    for (long i = 0; i < lat.nx; ++i)
      for (const auto& sensor : model.sensors()) {
        const bool expect = region.contains(lat.node(i, j) + sensor.offset);
        ASSERT_EQ(sensor.on_node(static_cast<std::uint32_t>(lat.index(i, j))), expect) << "node " << i << ", " << j;
        (expect ? on : off)++;
      }
  EXPECT_GT(on, 100u);
  EXPECT_GT(off, 100u);
  // Nodes with every sensor off share one value; a node with a sensor on differs from it.
  Rng rng(64);
  const Measurement z = testing::synthetic_measurement(testing::true_state(), rng);
  auto ws = model.make_workspace();
  model.prepare(z, *ws);
  std::vector<std::uint32_t> all_off, some_on;
  for (std::uint32_t q = 0; q < lat.nodes(); ++q) {
    bool any = false;
    for (const auto& sensor : model.sensors()) any = any || sensor.on_node(q);
    (any ? some_on : all_off).push_back(q);
  }
  ASSERT_FALSE(all_off.empty());
  ASSERT_FALSE(some_on.empty());
  std::vector<double> v_off(all_off.size()), v_on(some_on.size());
  model.node_log_likelihood(all_off, v_off.data(), *ws);
  model.node_log_likelihood(some_on, v_on.data(), *ws);
  for (double v : v_off) EXPECT_EQ(v, v_off[0]);
  std::size_t differ = 0;
  for (double v : v_on) differ += v != v_off[0];
  EXPECT_EQ(differ, v_on.size());
}

TEST(OnOffMixtureModel, OverridesTakePrecedenceOverTheSidecar) {
  const auto map = small_map();
  const auto groups = tactile_groups(map->channels(), "tact.*");
  OnOffMixtureModel from_sidecar(map, groups);
  ModelConfig cfg;
  cfg.state_grid = 0.0;  // exact reference path
  Region small;
  small.discs.push_back({testing::kBumpCenter, 0.3});
  cfg.on_feature = small;
  OnOffMixtureModel overridden(map, groups, cfg);
  EXPECT_LT(overridden.sensors()[0].on_count, from_sidecar.sensors()[0].on_count);
  EXPECT_EQ(overridden.sensors()[0].on_count + overridden.sensors()[0].off_count, map->size());
  HandGeometry hand;
  hand.sensor_offsets = {{"index_tip", {0.0, 0.0}}, {"middle_tip", {0.0, 0.0}}};
  cfg.hand = hand;
  OnOffMixtureModel moved(map, groups, cfg);
  EXPECT_EQ(moved.sensors()[1].offset, (Point2{0.0, 0.0}));
}

TEST(OnOffMixtureModel, MissingRegionOrHandIsAConfigErrorSayingWhatToProvide) {
  Corpus c = testing::synthetic_corpus(64, 1, 0.1, 0.2);
  c.sidecar.on_feature = {};
  auto map = HapticMap::build(c);
  const auto groups = tactile_groups(map->channels(), "tact.*");
  try {
    OnOffMixtureModel m(map, groups);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("on-feature region"));
    EXPECT_THAT(e.what(), HasSubstr("on_feature"));
  }
  ModelConfig empty_region;
  empty_region.on_feature = Region{};
  EXPECT_THROW(OnOffMixtureModel(map, groups, empty_region), ConfigError);

  c = testing::synthetic_corpus(64, 1, 0.1, 0.2);
  c.sidecar.hand.reset();
  map = HapticMap::build(c);
  try {
    OnOffMixtureModel m(map, groups);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("hand"));
  }
  ModelConfig partial;
  partial.hand = HandGeometry{{{"index_tip", {0.3, 0.25}}}};
  try {
    OnOffMixtureModel m(map, groups, partial);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("'middle_tip'"));
  }
  // A region no training sensor position reaches: nothing to fit Eq. 9 to.
  ModelConfig far;
  far.on_feature = Region{{{Point2{50.0, 50.0}, 1.0}}, {}};
  far.hand = HandGeometry{{{"index_tip", {0.3, 0.25}}, {"middle_tip", {0.3, -0.25}}}};
  EXPECT_THROW(OnOffMixtureModel(map, groups, far), ConfigError);
}

}  // namespace
}  // namespace hapticloc
