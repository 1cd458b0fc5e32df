#include "hapticloc/eval/tactile_svd.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cmath>

#include "hapticloc/core/error.hpp"
#include "hapticloc/sim/swipe_simulator.hpp"

namespace hapticloc {
namespace {

// A map whose sensor "s" has 5 channels z = a(x) u + b(x) v: every kNN mean is in span{u, v}, so
// Gamma has rank exactly 2 (Eq. 6 is linear in the measurements).
std::shared_ptr<const HapticMap> rank2_map() {
  Corpus c;
  c.source = "rank2.csv";
  c.channels = ChannelLayout({"prop.p", "tact.s.0", "tact.s.1", "tact.s.2", "tact.s.3", "tact.s.4"});
  Eigen::VectorXd u(5), v(5);
  u << 1, 2, 0, -1, 0.5;
  v << 0, 1, -1, 2, 1;
  std::vector<LogRow> rows;
  for (int i = 0; i <= 40; ++i)
    for (int j = 0; j <= 40; ++j) {
      LogRow r;
      r.swipe = j;
      r.t = 0.01 * i;
      const Point2 x{0.025 * i, 0.025 * j};
      r.hand = x;
      r.state = x;
      Eigen::VectorXd z(6);
      z(0) = x.x;
      z.tail(5) = std::sin(3 * x.x) * u + std::cos(2 * x.y + x.x) * v;
      r.z = z;
      r.line = rows.size() + 2;
      rows.push_back(r);
    }
  c.append(rows);
  return HapticMap::build(c);
}

// The grid the rank-2 map is analysed on (20 x 20 cells of 0.05 in, Eq. 6 over 9 neighbours).
TactileSvdConfig rank2_config() {
  TactileSvdConfig cfg;
  cfg.sensor = "s";
  cfg.grid_step = 0.05;
  cfg.k = 9;
  return cfg;
}

TEST(SvdSpectrum, RanksOfAKnownMatrix) {
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(6, 3);
  m(0, 0) = 4;
  m(1, 1) = 2;
  m(2, 2) = 1e-5;
  const SvdSpectrum s = svd_spectrum(m, 1e-3, 0.99);
  ASSERT_EQ(s.values.size(), 3);
  EXPECT_NEAR(s.values(0), 4, 1e-12);
  EXPECT_NEAR(s.values(1), 2, 1e-12);
  EXPECT_NEAR(s.normalized(1), 0.5, 1e-12);
  EXPECT_EQ(s.rank_tol, 2u);
  EXPECT_EQ(s.rank_energy, 2u);  // 16 / 20 = 0.8 < 0.99 with one value
  EXPECT_EQ(svd_spectrum(m, 1e-3, 0.75).rank_energy, 1u);
  EXPECT_THROW(svd_spectrum(m, 0, 0.99), ConfigError);
  EXPECT_THROW(svd_spectrum(m, 1e-3, 1.5), ConfigError);
}

// Issue 11: a grid of fewer cells than the vectors asked for (analyze --grid 1.5 on a 1 x 1 in map)
// read past U's columns (heap over-read, garbage in singular_vectors.csv). Now it keeps what exists.
TEST(TactileSvd, GridOfFewerCellsThanVectorsKeepsOnlyTheVectorsThatExist) {
  const auto map = rank2_map();
  TactileSvdConfig cfg;
  cfg.sensor = "s";
  cfg.grid_step = 0.6;  // a 1 x 1 in map: a 1 x 1 grid, one cell
  const TactileSvd r = tactile_svd(*map, cfg);
  ASSERT_EQ(r.nx * r.ny, 1u);
  EXPECT_EQ(r.left.rows(), 1);
  EXPECT_EQ(r.left.cols(), 1);  // min(cells, channels, vectors)
  EXPECT_NEAR(std::abs(r.left(0, 0)), 1.0, 1e-12);
  cfg.grid_step = 1e-300;  // the cell count would overflow the integer conversion
  EXPECT_THROW(tactile_svd(*map, cfg), ConfigError);
}

TEST(TactileSvd, SyntheticMapHasItsKnownRank) {
  const auto map = rank2_map();
  const TactileSvdConfig cfg = rank2_config();
  const TactileSvd r = tactile_svd(*map, cfg);
  EXPECT_EQ(r.nx, 20u);
  EXPECT_EQ(r.ny, 20u);
  EXPECT_EQ(r.gamma.rows(), 400);
  EXPECT_EQ(r.gamma.cols(), 5);
  EXPECT_THAT(r.channels, ::testing::ElementsAre("tact.s.0", "tact.s.1", "tact.s.2", "tact.s.3", "tact.s.4"));
  ASSERT_EQ(r.uncentred.values.size(), 5);
  EXPECT_EQ(r.uncentred.rank_tol, 2u);
  EXPECT_LT(r.uncentred.normalized(2), 1e-10);
  EXPECT_GT(r.uncentred.normalized(1), 0.05);
  EXPECT_LE(r.centred.rank_tol, 2u);
  // Left singular vectors: orthonormal grid maps; Gamma's columns lie in their span.
  ASSERT_EQ(r.left.cols(), 4);
  const Eigen::MatrixXd u2 = r.left.leftCols(2);
  EXPECT_NEAR((u2.transpose() * u2 - Eigen::MatrixXd::Identity(2, 2)).norm(), 0, 1e-9);
  EXPECT_NEAR((r.gamma - u2 * (u2.transpose() * r.gamma)).norm() / r.gamma.norm(), 0, 1e-9);
  // Cell centres lie inside the bounds and Gamma is the kNN mean at the first cell.
  EXPECT_GE(r.cells.col(0).minCoeff(), r.bounds.x_min);
  EXPECT_LE(r.cells.col(1).maxCoeff(), r.bounds.y_max);
  std::vector<std::uint32_t> idx;
  std::vector<double> d;
  map->index().knn({r.cells(0, 0), r.cells(0, 1)}, 9, idx, d);
  double s = 0;
  for (auto i : idx) s += map->measurements()(i, 1);
  EXPECT_NEAR(r.gamma(0, 0), s / 9, 1e-12);
}

TEST(TactileSvd, BadInputIsAClearError) {
  const auto map = rank2_map();
  TactileSvdConfig cfg;
  cfg.sensor = "middle_tip";
  try {
    tactile_svd(*map, cfg);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("its sensors: s"));
  }
  cfg.sensor = "s";
  cfg.grid_step = 0;
  EXPECT_THROW(tactile_svd(*map, cfg), ConfigError);
  cfg.grid_step = 0.05;
  cfg.k = map->size() + 1;
  EXPECT_THROW(tactile_svd(*map, cfg), ConfigError);
}

// Issue 12: the paper's form of Gamma, centred with unit-norm columns. By hand: column 0 centred is
// (-1.5, -0.5, 0.5, 1.5) / sqrt(5) once scaled; column 1 = 2 * column 0 + 7 gives the same unit vector;
// column 2 is constant (no information: stays zero); column 3 = (1, -1, -1, 1) / 2 is orthogonal to it.
// So the columns are (u, u, 0, w): singular values sqrt(2), 1, 0, 0, and sum sigma^2 = 3 varying columns.
TEST(TactileSvd, StandardizedFormOfAKnownMatrix) {
  Eigen::MatrixXd g(4, 4);
  g << 1, 9, 5, 1,  //
      2, 11, 5, -1,  //
      3, 13, 5, -1,  //
      4, 15, 5, 1;
  const Eigen::MatrixXd c = standardize_columns(g);
  Eigen::Vector4d u(-1.5, -0.5, 0.5, 1.5);
  u /= std::sqrt(5.0);
  EXPECT_NEAR((c.col(0) - u).norm(), 0, 1e-12);
  EXPECT_NEAR((c.col(1) - u).norm(), 0, 1e-12);
  EXPECT_EQ(c.col(2), Eigen::Vector4d::Zero());  // constant: zero, not 0/0 or blown-up rounding noise
  EXPECT_NEAR((c.col(3) - Eigen::Vector4d(0.5, -0.5, -0.5, 0.5)).norm(), 0, 1e-12);
  const SvdSpectrum s = svd_spectrum(c, 1e-3, 0.99);
  ASSERT_EQ(s.values.size(), 4);
  EXPECT_NEAR(s.values(0), std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(s.values(1), 1.0, 1e-12);
  EXPECT_NEAR(s.values(2), 0.0, 1e-12);
  EXPECT_NEAR(s.values.squaredNorm(), 3.0, 1e-12);
  EXPECT_EQ(s.rank_tol, 2u);
  // Invariant to each channel's unknown gain and offset (the paper's uncalibrated voltages), not to
  // mixing channels: the form depends on how the load cell's gauges couple the loads (docs/simulator.md).
  Eigen::MatrixXd scaled = g;
  scaled.col(0) = -0.5 * g.col(0).array() + 3.0;  // a negative gain flips the column's sign only
  scaled.col(3) *= 40.0;
  const Eigen::MatrixXd cs = standardize_columns(scaled);
  EXPECT_NEAR((cs.col(0) + c.col(0)).norm(), 0, 1e-12);
  EXPECT_NEAR((cs.col(3) - c.col(3)).norm(), 0, 1e-12);
  Eigen::MatrixXd mixed = g;
  mixed.col(0) = 0.8 * g.col(0) + 0.6 * g.col(3);
  mixed.col(3) = -0.6 * g.col(0) + 0.8 * g.col(3);
  const SvdSpectrum sm = svd_spectrum(standardize_columns(mixed), 1e-3, 0.99);
  EXPECT_GT((sm.values - s.values).norm(), 0.05) << sm.values.transpose();
  EXPECT_NEAR(sm.values.squaredNorm(), 3.0, 1e-12);
  // A constant column that is not exactly representable still counts as constant.
  Eigen::MatrixXd h = Eigen::MatrixXd::Constant(5, 1, 0.1);
  EXPECT_EQ(standardize_columns(h), Eigen::MatrixXd::Zero(5, 1));
  EXPECT_EQ(standardize_columns(Eigen::MatrixXd::Zero(3, 2)), Eigen::MatrixXd::Zero(3, 2));
}

TEST(TactileSvd, StandardizedSpectrumIsPartOfTheAnalysis) {
  const auto map = rank2_map();
  const TactileSvdConfig cfg = rank2_config();
  const TactileSvd r = tactile_svd(*map, cfg);
  ASSERT_EQ(r.standardized.values.size(), 5);
  EXPECT_NEAR(r.standardized.values.squaredNorm(), 5.0, 1e-9);  // 5 varying channels, unit norm each
  EXPECT_LE(r.standardized.rank_tol, 2u);                        // scaling columns keeps the rank
  EXPECT_NEAR((r.standardized.values - svd_spectrum(standardize_columns(r.gamma), cfg.rank_rel_tol,
                                                    cfg.rank_energy).values).norm(), 0, 1e-12);
}

TEST(TactileSvd, FourDominantShape) {
  Eigen::VectorXd paper(7);
  paper << 1.9361, 1.2055, 1.0716, 0.7418, 0.2446, 0.1883, 0.0664;
  EXPECT_TRUE(four_dominant(paper / paper(0)));
  Eigen::VectorXd three(5);
  three << 1, 0.9, 0.6, 0.1, 0.05;
  EXPECT_FALSE(four_dominant(three));
  Eigen::VectorXd five(5);
  five << 1, 0.9, 0.6, 0.4, 0.25;
  EXPECT_FALSE(four_dominant(five));
  EXPECT_TRUE(four_dominant(five, {0.3, 0.25}));
  EXPECT_FALSE(four_dominant(Eigen::VectorXd::Ones(4)));  // too short to say
}

Eigen::VectorXd simulated_spectrum(const std::string& feature, std::uint64_t seed, double cap_radius_along) {
  sim::SimConfig cfg;
  cfg.feature = feature;
  cfg.protocol.train_scans = 3;  // a small scan: ~12,500 rows
  cfg.hand.cap_radius_along = cap_radius_along;
  const auto map = HapticMap::build(sim::SwipeSimulator(cfg, seed).training_corpus());
  return tactile_svd(*map).standardized.normalized;
}

// Section III-D: four dominant dimensions (paper 1 : 0.62 : 0.55 : 0.38 : 0.13 ...). The fourth is
// the twist torque of the R2 cap, curved more gently along the finger than across it; a spherical
// cap (equal radii) cannot twist and leaves three.
TEST(TactileSvd, SimulatedBumpHasTheFourDominantDimensionsOfThePaper) {
  for (std::uint64_t seed : {1, 5, 10}) {
    const Eigen::VectorXd s = simulated_spectrum("bump", seed, sim::HandConfig{}.cap_radius_along);
    ASSERT_EQ(s.size(), 8);
    EXPECT_TRUE(four_dominant(s)) << "seed " << seed << ": " << s.transpose();
  }
  const Eigen::VectorXd sphere = simulated_spectrum("bump", 5, sim::HandConfig{}.cap_radius);
  EXPECT_LT(sphere(3), 0.2) << sphere.transpose();
}

}  // namespace
}  // namespace hapticloc
