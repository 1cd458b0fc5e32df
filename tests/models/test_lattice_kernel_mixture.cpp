// LatticeKernelMixture against brute force: at every node it equals Eq. 9 summed over the pairs with
// their states rounded to the nearest node and phi truncated to the square window of half-side
// H = ceil(r / h) (the definition of the lattice evaluation), to float precision of psi; and it stays
// within the stated rounding bound of the exact Eq. 9 at the node.
#include "hapticloc/models/lattice_kernel_mixture.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <numeric>
#include <span>
#include <utility>
#include <vector>

#include "hapticloc/core/error.hpp"
#include "hapticloc/core/log_math.hpp"
#include "synthetic.hpp"

namespace hapticloc {
namespace {

struct Fixture {
  std::shared_ptr<const HapticMap> map;
  std::vector<std::size_t> ch;
  KernelMixtureParams p;
  StateLattice lat;
};

// `swipe_dy`: the swipes' spacing (in); wide spacings leave rows of lattice cells without pairs.
Fixture make(std::uint64_t seed, double h, double st, double swipe_dy = 0.1) {
  Fixture f;
  f.map = HapticMap::build(testing::synthetic_corpus(seed, 2, 0.03, swipe_dy));
  f.ch = {3, 4, 5, 6, 7, 8, 9, 10};  // one tactile sensor
  f.p = {0.0075, st, 4.0, 30};
  const double r = f.p.cutoff_sigmas * std::sqrt(f.p.sigma_x);
  f.lat = *StateLattice::covering(f.map->bounds(), h, r, 1e7);
  return f;
}

// |z - z_r|^2 over the fixture's channels.
double pair_dz2(const Fixture& f, Eigen::Index r, const std::vector<double>& z) {
  double dz2 = 0;
  for (std::size_t c = 0; c < f.ch.size(); ++c) dz2 += std::pow(z[c] - f.map->measurements()(r, static_cast<Eigen::Index>(f.ch[c])), 2);
  return dz2;
}

// A simulated measurement at `at`, the fixture's channels only.
std::vector<double> measurement_at(const Fixture& f, Point2 at, Rng& rng) {
  const Eigen::VectorXd full = testing::synthetic_measurement(at, rng);
  std::vector<double> z;
  for (std::size_t c : f.ch) z.push_back(full(static_cast<Eigen::Index>(c)));
  return z;
}

// Every `di`-th node of every `dj`-th lattice row.
std::vector<std::uint32_t> node_grid(const StateLattice& lat, long di, long dj) {
  std::vector<std::uint32_t> nodes;
  for (long j = 0; j < lat.ny; j += dj)
    for (long i = 0; i < lat.nx; i += di) nodes.push_back(static_cast<std::uint32_t>(lat.index(i, j)));
  return nodes;
}

// Node index q's (column, row) on the lattice.
std::pair<long, long> column_row(const StateLattice& lat, std::uint32_t q) {
  const auto nx = static_cast<std::uint32_t>(lat.nx);
  return {static_cast<long>(q % nx), static_cast<long>(q / nx)};
}

// The lattice node (column, row) that pair r's state rounds to.
std::pair<long, long> rounded_node(const Fixture& f, Eigen::Index r) {
  const double h = f.lat.spacing;
  return {std::lround(f.map->states()(r, 0) / h) - f.lat.ix0, std::lround(f.map->states()(r, 1) / h) - f.lat.iy0};
}

// `in`: the map rows of the mixture's pairs, all if null.
double brute_rounded(const Fixture& f, long xn, long yn, const std::vector<double>& z,
                     const std::vector<char>* in = nullptr) {
  const double h = f.lat.spacing;
  const long H = static_cast<long>(std::ceil(f.p.cutoff_sigmas * std::sqrt(f.p.sigma_x) / h));
  std::vector<double> lphi, lterm;
  for (Eigen::Index r = 0; r < static_cast<Eigen::Index>(f.map->size()); ++r) {
    if (in != nullptr && !(*in)[static_cast<std::size_t>(r)]) continue;
    const auto [i, j] = rounded_node(f, r);
    if (std::abs(i - xn) > H || std::abs(j - yn) > H) continue;
    const double dx = static_cast<double>(i - xn) * h, dy = static_cast<double>(j - yn) * h;
    const double lp = -(dx * dx + dy * dy) / (2 * f.p.sigma_x);
    const double dz2 = pair_dz2(f, r, z);
    lphi.push_back(lp);
    lterm.push_back(lp - 0.5 * static_cast<double>(f.ch.size()) * std::log(2 * M_PI * f.p.sigma_t) - dz2 / (2 * f.p.sigma_t));
  }
  return log_sum_exp(lterm) - log_sum_exp(lphi);
}

// The mixture's values at `nodes` asked for together in one call, and at one node asked for alone
// in a fresh call (nothing cached from its neighbours).
std::vector<double> values_together(const LatticeKernelMixture& mix, const std::vector<double>& z,
                                    const std::vector<std::uint32_t>& nodes, LatticeKernelMixture::Scratch& s) {
  mix.prepare(z.data(), s);
  std::vector<double> out(nodes.size());
  mix.at_nodes(nodes, out.data(), s);
  return out;
}
double value_alone(const LatticeKernelMixture& mix, const std::vector<double>& z, std::uint32_t node,
                   LatticeKernelMixture::Scratch& s) {
  mix.prepare(z.data(), s);
  double v = 0.0;
  mix.at_nodes(std::span<const std::uint32_t>(&node, 1), &v, s);
  return v;
}

class LatticeKernelMixtureTest : public ::testing::TestWithParam<std::tuple<double, double>> {};

TEST_P(LatticeKernelMixtureTest, EqualsTheBruteForceSumOnRoundedStatesAtNodes) {
  const auto [h, st] = GetParam();
  const Fixture f = make(41, h, st);
  const LatticeKernelMixture mix(ExactKernelMixture(f.map, f.ch, {}, f.p), f.lat);
  auto s = mix.make_scratch();
  Rng rng(3);
  int compared = 0;
  for (Point2 at : {testing::true_state(), testing::flat_state(), Point2{1.4, 0.6}}) {
    const std::vector<double> z = measurement_at(f, at, rng);
    mix.prepare(z.data(), s);
    const std::vector<std::uint32_t> nodes = node_grid(f.lat, 7, 9);
    std::vector<double> out(nodes.size());
    mix.at_nodes(nodes, out.data(), s);
    const double best = *std::max_element(out.begin(), out.end());
    for (std::size_t k = 0; k < nodes.size(); ++k) {
      const auto [xn, yn] = column_row(f.lat, nodes[k]);
      const double ref = brute_rounded(f, xn, yn, z);
      if (!std::isfinite(ref)) continue;  // no pair in the window: the exact fallback (tested below)
      // psi is accumulated in float: relative error ~1e-6 of the exponent's scale.
      EXPECT_NEAR(out[k], ref, 1e-5 * std::max(1.0, std::abs(ref))) << "node " << xn << ", " << yn;
      ++compared;
    }
    EXPECT_TRUE(std::isfinite(best));
  }
  EXPECT_GT(compared, 100);
}

TEST_P(LatticeKernelMixtureTest, StaysWithinTheRoundingBoundOfExactEq9) {
  const auto [h, st] = GetParam();
  const Fixture f = make(42, h, st);
  const LatticeKernelMixture mix(ExactKernelMixture(f.map, f.ch, {}, f.p), f.lat);
  auto s = mix.make_scratch();
  auto es = mix.exact().make_scratch();
  Rng rng(4);
  const std::vector<double> z = measurement_at(f, testing::true_state(), rng);
  mix.prepare(z.data(), s);
  const std::vector<std::uint32_t> nodes = node_grid(f.lat, 5, 5);
  std::vector<double> out(nodes.size());
  mix.at_nodes(nodes, out.data(), s);
  // Each term's log phi moves by at most the bound, numerator and denominator alike, and the square
  // window adds the corner terms (phi < exp(-cutoff^2 / 2) each): |diff| <= 2 bound + log(1 + 1e-3).
  const double bound = 2.0 * mix.rounding_bound() + 1e-3;
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    const auto [xn, yn] = column_row(f.lat, nodes[k]);
    const Point2 x = f.lat.node(xn, yn);
    const double ref = mix.exact().log_density(x, z.data(), es);
    EXPECT_LE(std::abs(out[k] - ref), bound) << "at " << x.x << ", " << x.y;
  }
}

// Whole lattice rows (the engine's dense box asks for these) take row_band's long-span path: the
// x-blurs with lanes over the row's nodes and the logs on vector lanes. Each value must be the
// node asked for alone (the scattered path's per-node dots) to rounding, and the brute-force sum.
TEST_P(LatticeKernelMixtureTest, WholeRowsEqualTheNodesAskedForOneByOne) {
  const auto [h, st] = GetParam();
  const Fixture f = make(43, h, st);
  const LatticeKernelMixture mix(ExactKernelMixture(f.map, f.ch, {}, f.p), f.lat);
  ASSERT_GE(f.lat.nx, 4 * mix.half_window());  // rows long enough for interior and edge nodes
  auto rows = mix.make_scratch(), one = mix.make_scratch();
  Rng rng(5);
  int compared = 0, brute = 0;
  for (Point2 at : {testing::true_state(), testing::flat_state(), Point2{1.4, 0.6}}) {
    const std::vector<double> z = measurement_at(f, at, rng);
    const std::vector<std::uint32_t> nodes = node_grid(f.lat, 1, 11);
    const std::vector<double> out = values_together(mix, z, nodes, rows);
    for (std::size_t k = 0; k < nodes.size(); ++k) {
      const double v = value_alone(mix, z, nodes[k], one);
      const auto [xn, yn] = column_row(f.lat, nodes[k]);
      if (std::isinf(v)) {
        EXPECT_EQ(out[k], v) << "node " << xn << ", " << yn;
      } else {
        EXPECT_NEAR(out[k], v, 1e-12 * std::max(1.0, std::abs(v))) << "node " << xn << ", " << yn;
        ++compared;
      }
      if (k % 13 == 0) {
        const double ref = brute_rounded(f, xn, yn, z);
        if (!std::isfinite(ref)) continue;
        EXPECT_NEAR(out[k], ref, 1e-5 * std::max(1.0, std::abs(ref))) << "node " << xn << ", " << yn;
        ++brute;
      }
    }
  }
  EXPECT_GT(compared, 1000);
  EXPECT_GT(brute, 50);
}

// Runs of every length from 4 nodes (at_nodes' shortest run) to the lattice's row: the y-blur (and,
// from 32 nodes, the x-blur) in lanes over the run's nodes, chunks of 64, 16 and 4 nodes and a scalar
// tail on AVX-512 (16 and a tail on AVX2). Each value must be the node asked for alone to rounding.
TEST(LatticeKernelMixture, RunsOfEveryLengthEqualTheNodesAskedForOneByOne) {
  const Fixture f = make(44, 0.02, 0.001);
  const LatticeKernelMixture mix(ExactKernelMixture(f.map, f.ch, {}, f.p), f.lat);
  ASSERT_GE(f.lat.nx, 100);
  auto run = mix.make_scratch(), one = mix.make_scratch();
  Rng rng(6);
  const std::vector<double> z = measurement_at(f, testing::true_state(), rng);
  int compared = 0;
  for (long len = 4; len <= f.lat.nx; ++len) {
    const long xa = (len * 7) % (f.lat.nx - len + 1), yn = (len * 5) % f.lat.ny;
    std::vector<std::uint32_t> nodes;
    for (long x = xa; x < xa + len; ++x) nodes.push_back(static_cast<std::uint32_t>(f.lat.index(x, yn)));
    const std::vector<double> out = values_together(mix, z, nodes, run);  // a fresh call per run
    for (std::size_t k = 0; k < nodes.size(); ++k) {
      const double v = value_alone(mix, z, nodes[k], one);
      if (std::isinf(v)) {
        EXPECT_EQ(out[k], v) << "run of " << len << ", node " << k;
      } else {
        EXPECT_NEAR(out[k], v, 1e-12 * std::max(1.0, std::abs(v))) << "run of " << len << ", node " << k;
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 3000);
}

// Consecutive rows of the same columns (the engine's dense box) take row_band: their y-blurs in one
// pass over the union of their windows, kBand rows at a time. Each row's values must be the row asked
// for alone (a band of one row) bit for bit: boxes of 1 to 9 rows (so bands of 4 and what is left), narrow and
// whole-row, at the lattice's edges and across block rows, for measurements near the pairs (shared
// references) and far from all (a reference per block).
TEST(LatticeKernelMixture, ABoxOfRowsEqualsItsRowsAskedForOneByOneBitForBit) {
  const Fixture f = make(45, 0.02, 0.001);
  const LatticeKernelMixture mix(ExactKernelMixture(f.map, f.ch, {}, f.p), f.lat);
  const long nx = f.lat.nx, ny = f.lat.ny, H = mix.half_window();
  ASSERT_GE(ny, 3 * H);
  auto box = mix.make_scratch(), row = mix.make_scratch();
  Rng rng(7);
  int compared = 0;
  for (int far = 0; far < 2; ++far) {
    std::vector<double> z = measurement_at(f, testing::true_state(), rng);
    if (far == 1)
      for (double& v : z) v += 3.0;
    for (long rows = 1; rows <= 9; ++rows)
      for (const long width : {4L, 17L, 40L, nx})
        for (const long y0 : {0L, H - 2, ny / 2 - rows / 2, ny - rows}) {
          const long xa = width == nx ? 0 : (rows * 13) % (nx - width + 1);
          std::vector<std::uint32_t> nodes;
          for (long y = y0; y < y0 + rows; ++y)
            for (long x = xa; x < xa + width; ++x) nodes.push_back(static_cast<std::uint32_t>(f.lat.index(x, y)));
          const std::vector<double> out = values_together(mix, z, nodes, box);
          for (long y = 0; y < rows; ++y) {
            const std::vector<std::uint32_t> one(nodes.begin() + y * width, nodes.begin() + (y + 1) * width);
            const std::vector<double> alone = values_together(mix, z, one, row);
            for (long x = 0; x < width; ++x) {
              ASSERT_EQ(std::bit_cast<std::uint64_t>(out[static_cast<std::size_t>(y * width + x)]),
                        std::bit_cast<std::uint64_t>(alone[static_cast<std::size_t>(x)]))
                  << rows << " rows of " << width << " from row " << y0 << ", node " << x << ", " << y
                  << (far ? ", far measurement" : "");
              ++compared;
            }
          }
        }
  }
  EXPECT_GT(compared, 20000);
}

INSTANTIATE_TEST_SUITE_P(SpacingsAndKernels, LatticeKernelMixtureTest,
                         ::testing::Values(std::make_tuple(0.02, 0.001), std::make_tuple(0.03, 0.001),
                                           std::make_tuple(0.02, 0.01), std::make_tuple(0.05, 0.0002)));

TEST(LatticeKernelMixture, ScatteredNodesTogetherEqualTheNodesAskedForOneByOneBitForBit) {
  // Every 3rd node of every 2nd row: runs of one node, evaluated four at a time (their y-sums
  // interleaved) with the windows of a column overlapping (its x-blurs known over a range of rows),
  // edge rows and columns among them. Each must equal the node asked for alone, bit for bit, for
  // measurements near the pairs (shared references) and far from all (a reference per block).
  const Fixture f = make(43, 0.02, 0.001);
  const LatticeKernelMixture mix(ExactKernelMixture(f.map, f.ch, {}, f.p), f.lat);
  const long H = mix.half_window();
  auto all = mix.make_scratch(), one = mix.make_scratch();
  const std::vector<std::uint32_t> nodes = node_grid(f.lat, 3, 2);
  Rng rng(9);
  int compared = 0, edge = 0, finite = 0;
  for (int far = 0; far < 2; ++far)
    for (Point2 at : {testing::true_state(), testing::flat_state(), Point2{1.4, 0.6}}) {
      std::vector<double> z = measurement_at(f, at, rng);
      if (far == 1)
        for (double& v : z) v += 3.0;
      const std::vector<double> out = values_together(mix, z, nodes, all);
      for (std::size_t k = 0; k < nodes.size(); ++k) {
        const double v = value_alone(mix, z, nodes[k], one);
        const auto [xn, yn] = column_row(f.lat, nodes[k]);
        ASSERT_EQ(std::bit_cast<std::uint64_t>(out[k]), std::bit_cast<std::uint64_t>(v))
            << "node " << xn << ", " << yn << (far ? ", far measurement" : "") << ": " << out[k] << " vs " << v;
        ++compared;
        edge += yn < H || yn + H >= f.lat.ny;
        finite += std::isfinite(v);
      }
    }
  EXPECT_GT(compared, 5000);
  EXPECT_GT(edge, 100);
  EXPECT_GT(finite, compared / 2);
}

TEST(LatticeKernelMixture, RunsAndScatteredNodesInOneCallEqualThemAskedForApart) {
  // Runs (row_band: lanes, and dots near the lattice's edges and in short spans) and scattered nodes
  // (column_blur's dots) keep their x-blurs apart: in one call, scattered nodes whose windows read
  // the rows of a box of runs before or after them, and the box, must each equal the same nodes asked
  // for without the others (fresh scratches), bit for bit.
  const Fixture f = make(50, 0.02, 0.001);
  const LatticeKernelMixture mix(ExactKernelMixture(f.map, f.ch, {}, f.p), f.lat);
  const long nx = f.lat.nx, ny = f.lat.ny, H = mix.half_window(), ym = ny / 2;
  ASSERT_LT(ym + 2 + 2 * H, ny) << "the short runs must lie on the lattice";
  std::vector<std::uint32_t> box, scattered;
  for (long y = ym - 3; y < ym + 3; ++y) {
    for (long x = 0; x < nx; ++x) box.push_back(static_cast<std::uint32_t>(f.lat.index(x, y)));
    for (long x = 5; x + 5 < nx; x += 9)  // and short runs 2H rows above: dots, not lanes
      for (long q = 0; q < 5; ++q) box.push_back(static_cast<std::uint32_t>(f.lat.index(x + q, y + 2 * H)));
  }
  for (long y = std::max(0L, ym - 2 * H); y <= std::min(ny - 1, ym + 2 * H); y += 3)
    for (long x = y % 3; x < nx; x += 3) scattered.push_back(static_cast<std::uint32_t>(f.lat.index(x, y)));
  Rng rng(17);
  int compared = 0, finite = 0;
  for (Point2 at : {testing::true_state(), Point2{1.4, 0.6}})
    for (int far = 0; far < 2; ++far) {
      std::vector<double> z = measurement_at(f, at, rng);
      if (far == 1)
        for (double& v : z) v += 3.0;
      auto fresh = mix.make_scratch();
      const std::vector<double> box_alone = values_together(mix, z, box, fresh);
      std::vector<double> one_alone(scattered.size());
      auto one = mix.make_scratch();  // a new call per node: nothing cached from the others
      for (std::size_t k = 0; k < scattered.size(); ++k) one_alone[k] = value_alone(mix, z, scattered[k], one);
      for (int scattered_first = 0; scattered_first < 2; ++scattered_first) {
        std::vector<std::uint32_t> nodes = scattered_first ? scattered : box;
        const std::vector<std::uint32_t>& second = scattered_first ? box : scattered;
        nodes.insert(nodes.end(), second.begin(), second.end());
        auto s = mix.make_scratch();
        const std::vector<double> out = values_together(mix, z, nodes, s);
        const std::size_t b0 = scattered_first ? scattered.size() : 0, s0 = scattered_first ? 0 : box.size();
        for (std::size_t k = 0; k < box.size(); ++k) {
          const auto [xn, yn] = column_row(f.lat, box[k]);
          ASSERT_EQ(std::bit_cast<std::uint64_t>(out[b0 + k]), std::bit_cast<std::uint64_t>(box_alone[k]))
              << "run node " << xn << ", " << yn << (scattered_first ? " after" : " before") << " the scattered ones"
              << (far ? ", far measurement" : "");
        }
        for (std::size_t k = 0; k < scattered.size(); ++k) {
          const auto [xn, yn] = column_row(f.lat, scattered[k]);
          ASSERT_EQ(std::bit_cast<std::uint64_t>(out[s0 + k]), std::bit_cast<std::uint64_t>(one_alone[k]))
              << "scattered node " << xn << ", " << yn << (scattered_first ? " before" : " after") << " the runs"
              << (far ? ", far measurement" : "");
          ++compared;
          finite += std::isfinite(one_alone[k]);
        }
      }
    }
  EXPECT_GT(compared, 2000);
  EXPECT_GT(finite, compared / 2);
}

TEST(LatticeKernelMixture, RowsWithoutPairsAddNothingWhicheverPathSkipsTheirDots) {
  // Swipes 0.3 in apart: most lattice rows hold no pair, so most window rows take +0 without their
  // x-blur's dot (column_rows, window_dot) or lanes (row_span). Scattered nodes, alone or together,
  // and a box of runs must still give the rounded brute-force sum, and the same values bit for bit
  // however they are asked for.
  const Fixture f = make(48, 0.02, 0.001, 0.3);
  const LatticeKernelMixture mix(ExactKernelMixture(f.map, f.ch, {}, f.p), f.lat);
  std::vector<char> holds(static_cast<std::size_t>(f.lat.ny), 0);
  for (Eigen::Index r = 0; r < static_cast<Eigen::Index>(f.map->size()); ++r)
    holds[static_cast<std::size_t>(rounded_node(f, r).second)] = 1;
  const long empty = std::count(holds.begin(), holds.end(), 0);
  ASSERT_GT(empty, f.lat.ny / 2) << "the fixture must leave most rows empty";
  ASSERT_LT(empty, f.lat.ny);
  auto all = mix.make_scratch(), one = mix.make_scratch();
  const std::vector<std::uint32_t> nodes = node_grid(f.lat, 5, 3);
  const long nx = f.lat.nx, y0 = f.lat.ny / 2 - 3;
  std::vector<std::uint32_t> box;  // six whole rows: runs (row_band, row_span's lanes)
  for (long y = y0; y < y0 + 6; ++y)
    for (long x = 0; x < nx; ++x) box.push_back(static_cast<std::uint32_t>(f.lat.index(x, y)));
  Rng rng(11);
  int compared = 0, brute = 0;
  for (Point2 at : {testing::true_state(), Point2{1.4, 0.6}}) {
    const std::vector<double> z = measurement_at(f, at, rng);
    const std::vector<double> out = values_together(mix, z, nodes, all);
    for (std::size_t k = 0; k < nodes.size(); ++k) {
      const auto [xn, yn] = column_row(f.lat, nodes[k]);
      const double v = value_alone(mix, z, nodes[k], one);
      ASSERT_EQ(std::bit_cast<std::uint64_t>(out[k]), std::bit_cast<std::uint64_t>(v)) << "node " << xn << ", " << yn;
      ++compared;
      const double ref = brute_rounded(f, xn, yn, z);
      if (!std::isfinite(ref)) continue;
      EXPECT_NEAR(v, ref, 1e-5 * std::max(1.0, std::abs(ref))) << "node " << xn << ", " << yn;
      ++brute;
    }
    const std::vector<double> rows = values_together(mix, z, box, all);
    for (std::size_t k = 0; k < box.size(); ++k) {
      const auto [xn, yn] = column_row(f.lat, box[k]);
      const double ref = brute_rounded(f, xn, yn, z);
      if (std::isfinite(ref)) {
        EXPECT_NEAR(rows[k], ref, 1e-5 * std::max(1.0, std::abs(ref))) << "box node " << xn << ", " << yn;
      }
    }
  }
  EXPECT_GT(compared, 1000);
  EXPECT_GT(brute, compared / 2);
}

TEST(LatticeKernelMixture, RunsOverRowsWithoutPairsUnderThemReadNothingLeftFromEarlierCalls) {
  // Pairs left of a slanted edge only (x < 0.5 + 0.3 y), swipes 0.3 in apart: under a run near the
  // edge, some window rows hold no pair while others do, and on the right none does. row_band leaves
  // the rows without pairs under a run out of its y-blurs without writing their x-blurs (only the
  // references of their block rows). In one call per measurement: runs of ten rows across the edge,
  // on the left and on the right, then scattered nodes whose windows read those rows. On a scratch
  // that served the measurements before, every value must be the one a fresh scratch gives, bit for
  // bit, and (near the pairs) the rounded brute-force sum; measurements near the pairs and far from
  // all (a reference per block) alternate.
  const Fixture f = make(49, 0.02, 0.001, 0.3);
  std::vector<std::uint32_t> left;
  std::vector<char> in(f.map->size(), 0);
  long last = -1;  // the last column holding a pair
  for (Eigen::Index r = 0; r < static_cast<Eigen::Index>(f.map->size()); ++r)
    if (f.map->states()(r, 0) < 0.5 + 0.3 * f.map->states()(r, 1)) {
      left.push_back(static_cast<std::uint32_t>(r));
      in[static_cast<std::size_t>(r)] = 1;
      last = std::max(last, rounded_node(f, r).first);
    }
  const LatticeKernelMixture mix(ExactKernelMixture(f.map, f.ch, left, f.p), f.lat);
  const long nx = f.lat.nx, ny = f.lat.ny, H = mix.half_window(), xm = last + H + 3;
  ASSERT_LT(xm + 20, nx) << "the right part must hold runs with no pair under them";
  auto used = mix.make_scratch();
  std::vector<std::uint32_t> nodes;
  auto box = [&](long xa, long xb, long ya) {  // ten rows: runs of four, four and two rows (kBand = 4)
    for (long y = ya; y < ya + 10; ++y)
      for (long x = xa; x < xb; ++x) nodes.push_back(static_cast<std::uint32_t>(f.lat.index(x, y)));
  };
  for (long ya = 0; ya + 10 <= ny; ya += 17) {  // many offsets of a band's first row in its block row
    box(xm, xm + 20, ya);
    box(0, xm / 2, ya);
    for (long xa = xm / 2; xa + 24 <= xm + 12; xa += 13) box(xa, xa + 24, ya);
  }
  const std::size_t runs = nodes.size();
  for (const std::uint32_t q : node_grid(f.lat, 7, 3)) nodes.push_back(q);
  Rng rng(13);
  int compared = 0, brute = 0;
  for (Point2 at : {testing::true_state(), Point2{0.4, 1.1}, Point2{0.2, 0.3}})
    for (int far = 0; far < 2; ++far) {
      std::vector<double> z = measurement_at(f, at, rng);
      if (far == 1)
        for (double& v : z) v += 3.0;
      const std::vector<double> out = values_together(mix, z, nodes, used);
      auto fresh = mix.make_scratch();
      const std::vector<double> ref = values_together(mix, z, nodes, fresh);
      for (std::size_t k = 0; k < nodes.size(); ++k) {
        const auto [xn, yn] = column_row(f.lat, nodes[k]);
        ASSERT_EQ(std::bit_cast<std::uint64_t>(out[k]), std::bit_cast<std::uint64_t>(ref[k]))
            << (k < runs ? "run" : "scattered") << " node " << xn << ", " << yn << (far ? ", far measurement" : "");
        ++compared;
        // Far from all pairs, psi's floor (the header's bound) moves values by hundreds of nats.
        if (far == 1 || (k < runs && k % 11 != 0)) continue;
        const double b = brute_rounded(f, xn, yn, z, &in);
        if (!std::isfinite(b)) continue;
        EXPECT_NEAR(out[k], b, 1e-5 * std::max(1.0, std::abs(b)))
            << (k < runs ? "run" : "scattered") << " node " << xn << ", " << yn << (far ? ", far measurement" : "");
        ++brute;
      }
    }
  EXPECT_GT(compared, 8000);
  EXPECT_GT(brute, 1000);
}

TEST(LatticeKernelMixture, NodesWithoutPairsInTheirWindowTakeTheExactMixtureBitForBit) {
  // A lattice with a wide margin: nodes far outside the map have no pair in their window, and take
  // the exact mixture (its fallback_k nearest pairs there), found once at construction for a mixture
  // over the whole map and by the search per call for a subset: either way log_density's value, bit
  // for bit, whether the node is asked for alone or in a whole row.
  const Fixture f = make(43, 0.02, 0.001);
  const StateLattice wide = *StateLattice::covering(f.map->bounds(), 0.04, 1.0, 1e7);
  std::vector<std::uint32_t> every_other;
  for (std::uint32_t r = 0; r < f.map->size(); r += 2) every_other.push_back(r);
  for (const auto& rows : {std::vector<std::uint32_t>{}, every_other}) {
    const LatticeKernelMixture mix(ExactKernelMixture(f.map, f.ch, rows, f.p), wide);
    const ExactKernelMixture& ex = mix.exact();
    const long H = mix.half_window();
    // The nodes no pair of the mixture rounds within H of (the lattice's den = 0).
    std::vector<char> near(wide.nodes(), 0);
    for (std::size_t m = 0; m < ex.size(); ++m) {
      const Eigen::Index r = ex.row(m);
      const long i = std::lround(f.map->states()(r, 0) / wide.spacing) - wide.ix0;
      const long j = std::lround(f.map->states()(r, 1) / wide.spacing) - wide.iy0;
      for (long y = std::max(0L, j - H); y <= std::min(wide.ny - 1, j + H); ++y)
        for (long x = std::max(0L, i - H); x <= std::min(wide.nx - 1, i + H); ++x) near[wide.index(x, y)] = 1;
    }
    std::vector<std::uint32_t> lone;
    for (std::uint32_t u = 0; u < wide.nodes(); ++u)
      if (!near[u]) lone.push_back(u);
    ASSERT_GT(lone.size(), 1000u) << (rows.empty() ? "whole map" : "subset");
    std::vector<std::uint32_t> all(wide.nodes());
    std::iota(all.begin(), all.end(), 0u);
    auto s = mix.make_scratch();
    auto es = ex.make_scratch();
    std::vector<std::uint32_t> members;
    for (double level : {0.35, 0.8}) {
      const std::vector<double> z(f.ch.size(), level);
      mix.prepare(z.data(), s);
      std::vector<double> alone(lone.size()), rowwise(all.size());
      mix.at_nodes(lone, alone.data(), s);
      mix.at_nodes(all, rowwise.data(), s);
      for (std::size_t q = 0; q < lone.size(); ++q) {
        const auto [x, y] = column_row(wide, lone[q]);
        const double want = ex.log_density(wide.node(x, y), z.data(), es);
        ASSERT_TRUE(std::isfinite(want));
        ASSERT_EQ(alone[q], want) << "node " << x << ", " << y;
        ASSERT_EQ(rowwise[lone[q]], want) << "node " << x << ", " << y;
        ASSERT_TRUE(ex.fallback_members(wide.node(x, y), members, es));
        ASSERT_EQ(members.size(), f.p.fallback_k);
      }
    }
  }
}

// The smallest |z - z_i|^2 / (2 sigma_t) over the pairs rounded within `reach` nodes of (xn, yn).
double best_scaled_dz2(const Fixture& f, long xn, long yn, long reach, const std::vector<double>& z) {
  double best = std::numeric_limits<double>::infinity();
  for (Eigen::Index r = 0; r < static_cast<Eigen::Index>(f.map->size()); ++r) {
    const auto [i, j] = rounded_node(f, r);
    if (std::abs(i - xn) > reach || std::abs(j - yn) > reach) continue;
    best = std::min(best, pair_dz2(f, r, z) / (2 * f.p.sigma_t));
  }
  return best;
}

struct RoundedCheck {
  int compared = 0, floored = 0, off_exact = 0;
};

// The header's bound at every node asked for: the lattice's sum over rounded states (1e-5
// relative), or, where psi's floor raised it, still > 430 nats below the best pair within 2H nodes
// (a superset of its window's blocks); a floor never lowers a value. Counts the nodes the floor
// raised and those where the exact mixture is off the rounded sum by more than the tolerance.
void check_against_rounded(const Fixture& f, const LatticeKernelMixture& mix, const std::vector<std::uint32_t>& nodes,
                           const std::vector<double>& out, const std::vector<double>& z, RoundedCheck& c) {
  auto es = mix.exact().make_scratch();
  const long H = mix.half_window();
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    const auto [xn, yn] = column_row(f.lat, nodes[k]);
    const double ref = brute_rounded(f, xn, yn, z);
    if (!std::isfinite(ref)) continue;
    ASSERT_TRUE(std::isfinite(out[k])) << "node " << xn << ", " << yn;
    const double tol = 1e-5 * std::max(1.0, std::abs(ref));
    EXPECT_GE(out[k], ref - tol) << "node " << xn << ", " << yn;
    if (out[k] > ref + tol) {
      ++c.floored;
      const double ceiling = mix.exact().log_norm() - best_scaled_dz2(f, xn, yn, 2 * H, z) - 430.0;
      EXPECT_LE(out[k], ceiling) << "node " << xn << ", " << yn;
    }
    const double exact = mix.exact().log_density(f.lat.node(xn, yn), z.data(), es);
    c.off_exact += std::abs(exact - ref) > tol;
    ++c.compared;
  }
}

// check_against_rounded for a measurement at each of `at`, on node_grid(lattice, di, dj).
RoundedCheck check_measurements(const Fixture& f, std::initializer_list<Point2> at, std::uint64_t seed, long di, long dj) {
  const LatticeKernelMixture mix(ExactKernelMixture(f.map, f.ch, {}, f.p), f.lat);
  auto s = mix.make_scratch();
  Rng rng(seed);
  RoundedCheck c;
  for (Point2 x : at) {
    const std::vector<double> z = measurement_at(f, x, rng);
    mix.prepare(z.data(), s);
    const std::vector<std::uint32_t> nodes = node_grid(f.lat, di, dj);
    std::vector<double> out(nodes.size());
    mix.at_nodes(nodes, out.data(), s);
    check_against_rounded(f, mix, nodes, out, z, c);
  }
  return c;
}

TEST(LatticeKernelMixture, ANarrowKernelEqualsTheRoundedSumExceptFarBelowTheBestPairNearby) {
  // A narrow Sigma_t spreads psi over ~1e4 nats. The header's bound: a node equals the lattice's sum
  // (rounded states) to float precision, unless psi's floor raised it, which it may only do where it
  // stays > ~430 nats below the best pair of its window's blocks (all within 2H nodes); scaled sums
  // that underflow take the log space path and are exact.
  const RoundedCheck c = check_measurements(make(45, 0.02, 1e-5), {testing::true_state(), Point2{1.4, 0.6}}, 6, 1, 3);
  EXPECT_GT(c.compared, 500);
  EXPECT_LT(c.floored, c.compared / 2);
  EXPECT_GT(c.off_exact, c.compared / 10);  // so a node answered by the exact mixture would fail above
}

TEST(LatticeKernelMixture, NodesWhoseScaledSumUnderflowsTakeTheLogSpaceSum) {
  // Swipes 0.45 in apart and Sigma_t = 1e-6 (psi over ~1e6 nats): between two swipes a node's window
  // holds one swipe's pairs while a block it meets holds the other swipe's, outside the window and
  // thousands of nats better. Relative to that block the node's sum underflows; the log space sum
  // still gives the lattice's value (rounded states), not the exact mixture's.
  const RoundedCheck c =
      check_measurements(make(46, 0.02, 1e-6, 0.45), {testing::true_state(), Point2{1.4, 0.6}, Point2{0.5, 1.5}}, 7, 1, 2);
  EXPECT_GT(c.compared, 1000);
  EXPECT_GT(c.off_exact, c.compared / 10);
}

TEST(LatticeKernelMixture, RejectsALatticeThatDoesNotCoverThePairs) {
  const Fixture f = make(44, 0.02, 0.001);
  const StateLattice small = *StateLattice::covering({0.0, 0.0, 0.5, 0.5}, 0.02, 0.0, 1e7);
  EXPECT_THROW(LatticeKernelMixture(ExactKernelMixture(f.map, f.ch, {}, f.p), small), ConfigError);
  EXPECT_THROW(LatticeKernelMixture(ExactKernelMixture(f.map, f.ch, {}, f.p), f.lat, 2), ConfigError);
}

// compute_block writes only the cells that hold pairs (the others stay at make_scratch's zeros): a
// scratch that served other measurements gives the same values, bit for bit, as a new one, and a
// scratch made by another mixture is refused.
TEST(LatticeKernelMixture, AScratchGivesTheSameValuesAfterOtherMeasurementsAndOnlyForItsMixture) {
  const Fixture f = make(45, 0.02, 0.001);
  const LatticeKernelMixture mix(ExactKernelMixture(f.map, f.ch, {}, f.p), f.lat);
  const std::vector<std::uint32_t> nodes = node_grid(f.lat, 3, 4);
  Rng rng(9);
  const std::vector<double> z1 = measurement_at(f, testing::true_state(), rng);
  const std::vector<double> z2 = measurement_at(f, Point2{1.4, 0.6}, rng);
  auto used = mix.make_scratch();
  std::vector<double> first(nodes.size()), again(nodes.size()), fresh(nodes.size());
  mix.prepare(z1.data(), used);
  mix.at_nodes(nodes, first.data(), used);
  mix.prepare(z2.data(), used);
  mix.at_nodes(nodes, again.data(), used);
  auto s2 = mix.make_scratch();
  mix.prepare(z2.data(), s2);
  mix.at_nodes(nodes, fresh.data(), s2);
  int differ = 0;
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    EXPECT_EQ(again[k], fresh[k]) << "node " << nodes[k];
    differ += first[k] != again[k] ? 1 : 0;
  }
  EXPECT_GT(differ, static_cast<int>(nodes.size() / 2));  // the two measurements differ at most nodes

  const Fixture g = make(46, 0.02, 0.001);
  const LatticeKernelMixture other(ExactKernelMixture(g.map, g.ch, {}, g.p), f.lat);
  auto foreign = other.make_scratch();
  EXPECT_THROW(mix.prepare(z1.data(), foreign), ConfigError);
}

}  // namespace
}  // namespace hapticloc

namespace hapticloc {
namespace {

// bounds_at_cells bounds at_nodes' values at each cell's four nodes, for every cell of the lattice
// (fallback nodes included: +inf), and it is not vacuous: where the balls lie away from the
// measurement it is well below the largest bound.
TEST(LatticeKernelMixture, CellBoundsAreAtLeastTheirNodesValuesAndTightFarAway) {
  for (const double st : {0.001, 0.0002}) {
    const Fixture f = make(47, 0.02, st);
    const StateLattice wide = *StateLattice::covering(f.map->bounds(), 0.02, 0.6, 1e7);
    const LatticeKernelMixture mix(ExactKernelMixture(f.map, f.ch, {}, f.p), wide);
    auto s = mix.make_scratch();
    Rng rng(7);
    const auto nx = static_cast<std::uint32_t>(wide.nx);
    std::size_t most_below = 0;
    for (const Point2 at : {Point2{0.3, 0.1}, Point2{1.1, 0.25}, Point2{-0.4, 0.0}}) {
      const std::vector<double> z = measurement_at(f, at, rng);
      mix.prepare(z.data(), s);
      std::vector<std::uint32_t> cells, nodes;
      for (long j = 0; j + 1 < wide.ny; ++j)
        for (long i = 0; i + 1 < wide.nx; ++i) {
          const auto u = static_cast<std::uint32_t>(wide.index(i, j));
          cells.push_back(u);
          nodes.insert(nodes.end(), {u, u + 1, u + nx, u + nx + 1});
        }
      std::vector<double> bound(cells.size()), value(nodes.size());
      mix.bounds_at_cells(cells, bound.data(), s);
      mix.at_nodes(nodes, value.data(), s);
      double best = -std::numeric_limits<double>::infinity();
      for (double v : value) best = std::max(best, v);
      std::size_t infinite = 0, below = 0;
      double top = -std::numeric_limits<double>::infinity();
      for (std::size_t k = 0; k < cells.size(); ++k)
        if (std::isfinite(bound[k])) top = std::max(top, bound[k]);
      for (std::size_t k = 0; k < cells.size(); ++k) {
        for (int c = 0; c < 4; ++c) ASSERT_LE(value[4 * k + c], bound[k]) << "cell " << k << " node " << c;
        infinite += std::isinf(bound[k]) ? 1 : 0;
        below += bound[k] < top - 20.0 ? 1 : 0;
      }
      EXPECT_GT(infinite, 0u);  // the wide margin's nodes without pairs take the exact fallback
      EXPECT_GE(top, best);
      most_below = std::max(most_below, below);
    }
    // Not vacuous: for the measurement on the fixture's feature (1.1, 0.25), the balls of the flat
    // regions exclude it (an off-feature measurement looks like every flat region: bounds near the top).
    EXPECT_GT(most_below, wide.nodes() / 5) << "sigma_t " << st;
  }
}

}  // namespace
}  // namespace hapticloc
