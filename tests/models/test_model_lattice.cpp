// The engine's lattice path (ModelConfig::state_grid != 0) against the exact path (state_grid = 0),
// the tests' reference: (1) at a lattice node the local Gaussians equal the exact model there;
// (2) at any state inside the lattice the value is the bilinear interpolation of the four node
// values; (3) at arbitrary states the difference stays within the tolerances of docs/models.md;
// (4) states off the lattice are evaluated exactly.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>
#include <span>
#include <utility>
#include <vector>

#include "hapticloc/core/error.hpp"
#include "hapticloc/models/local_gaussian_model.hpp"
#include "hapticloc/models/model_registry.hpp"
#include "synthetic.hpp"

namespace hapticloc {
namespace {

StateMatrix random_states(Rng& rng, int n, double lo = 0.0, double hi = 2.0) {
  std::uniform_real_distribution<double> u(lo, hi);
  StateMatrix s(n, 2);
  for (int i = 0; i < n; ++i) s.row(i) << u(rng), u(rng);
  return s;
}

class ModelLattice : public ::testing::TestWithParam<std::string> {
 protected:
  static std::shared_ptr<const HapticMap> map() {
    static const auto m = HapticMap::build(testing::synthetic_corpus(31));
    return m;
  }
};

TEST_P(ModelLattice, DefaultModelHasOneSharedLattice) {
  const auto m = make_model(GetParam(), map());
  ASSERT_NE(m->lattice(), nullptr) << "the default (auto) spacing gives a lattice";
  EXPECT_GT(m->lattice()->spacing, 0.0);
  ModelConfig exact;
  exact.state_grid = 0.0;
  EXPECT_EQ(make_model(GetParam(), map(), exact)->lattice(), nullptr);
}

// The engine counts the nodes it evaluates (the benchmarks' memory-traffic bound): one state's call
// evaluates its cell's four nodes, every call again (values depend on z); a model with node records
// says their size.
TEST_P(ModelLattice, CountsTheNodesItEvaluates) {
  const auto m = make_model(GetParam(), map());
  const auto ws = m->make_workspace();
  Rng rng(2);
  const Measurement z = testing::synthetic_measurement(testing::true_state(), rng);
  StateMatrix s(1, 2);
  s << 1.01, 0.99;
  Eigen::VectorXd out(1);
  m->log_likelihood(s, z, out, *ws);
  EXPECT_EQ(ws->nodes_evaluated, 4u);
  m->log_likelihood(s, z, out, *ws);
  EXPECT_EQ(ws->nodes_evaluated, 8u);
  const bool records = GetParam() != "tactile-gmm";  // every other model has a local Gaussian part
  EXPECT_EQ(m->node_bytes() > 0.0, records) << GetParam();
}

TEST_P(ModelLattice, StatesInsideACellAreTheBilinearBlendOfItsNodes) {
  const auto m = make_model(GetParam(), map());
  const StateLattice& lat = *m->lattice();
  Rng rng(4);
  const Measurement z = testing::synthetic_measurement(testing::true_state(), rng);
  const StateMatrix s = random_states(rng, 200, 0.1, 1.9);
  Eigen::VectorXd out(s.rows());
  m->log_likelihood(s, z, out);
  int checked = 0;
  for (Eigen::Index r = 0; r < s.rows(); ++r) {
    long i = 0, j = 0;
    double fx = 0, fy = 0;
    ASSERT_TRUE(lat.locate({s(r, 0), s(r, 1)}, i, j, fx, fy));
    StateMatrix corners(4, 2);
    const Point2 c00 = lat.node(i, j), c11 = lat.node(i + 1, j + 1);
    corners << c00.x, c00.y, c11.x, c00.y, c00.x, c11.y, c11.x, c11.y;
    Eigen::VectorXd v(4);
    m->log_likelihood(corners, z, v);
    if (!v.allFinite()) continue;
    const double blend = (1 - fx) * (1 - fy) * v(0) + fx * (1 - fy) * v(1) + (1 - fx) * fy * v(2) + fx * fy * v(3);
    EXPECT_NEAR(out(r), blend, 1e-9 * std::max(1.0, std::abs(blend)));
    ++checked;
  }
  EXPECT_GT(checked, 150);
}

TEST_P(ModelLattice, AgreesWithTheExactModelAtArbitraryStates) {
  ModelConfig exact;
  exact.state_grid = 0.0;
  const auto mf = make_model(GetParam(), map()), me = make_model(GetParam(), map(), exact);
  Rng rng(6);
  std::vector<double> diff;
  for (int rep = 0; rep < 4; ++rep) {
    const Measurement z = testing::synthetic_measurement(rep % 2 ? testing::true_state() : testing::flat_state(), rng);
    const StateMatrix s = random_states(rng, 250);
    Eigen::VectorXd of(s.rows()), oe(s.rows());
    mf->log_likelihood(s, z, of);
    me->log_likelihood(s, z, oe);
    // Only states that could carry posterior weight: within 20 nats of the best state.
    const double best = oe.maxCoeff();
    for (Eigen::Index i = 0; i < s.rows(); ++i)
      if (oe(i) > best - 20.0) diff.push_back(std::abs(of(i) - oe(i)));
  }
  ASSERT_GT(diff.size(), 50u);
  std::sort(diff.begin(), diff.end());
  const double median = diff[diff.size() / 2], p95 = diff[diff.size() * 95 / 100];
  std::printf("%s: %zu states, |lattice - exact| median %.3g, 95th pct %.3g, max %.3g nats\n", GetParam().c_str(),
              diff.size(), median, p95, diff.back());
  EXPECT_LT(median, 0.5);
  EXPECT_LT(p95, 2.0);
}

TEST_P(ModelLattice, StatesBeyondTheLatticeTakeTheNearestLatticePointsValue) {
  const auto m = make_model(GetParam(), map());
  const StateLattice& lat = *m->lattice();
  Rng rng(8);
  const Measurement z = testing::synthetic_measurement(testing::true_state(), rng);
  const Point2 lo = lat.node(0, 0), hi = lat.node(lat.nx - 1, lat.ny - 1);
  StateMatrix s(6, 2);
  s << 40.0, 1.0, hi.x, 1.0, -30.0, -30.0, lo.x, lo.y, 1.0, 55.0, 1.0, hi.y;  // (far, nearest lattice point) pairs
  Eigen::VectorXd out(6);
  m->log_likelihood(s, z, out);
  for (int i = 0; i < 6; i += 2) {
    EXPECT_TRUE(std::isfinite(out(i)));
    EXPECT_DOUBLE_EQ(out(i), out(i + 1));
  }
  StateMatrix bad(2, 2);
  bad << std::nan(""), 1.0, 1.0, std::numeric_limits<double>::infinity();
  Eigen::VectorXd b(2);
  m->log_likelihood(bad, z, b);
  EXPECT_EQ(b(0), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(b(1), -std::numeric_limits<double>::infinity());
}

// Many states in a small box take the engine's dense path (every node of their cells' box), a
// single state the sparse one (stamped nodes): the same values, whichever path ran.
TEST_P(ModelLattice, DenseAndSparseEvaluationAgree) {
  const auto m = make_model(GetParam(), map());
  const double h = m->lattice()->spacing;
  Rng rng(12);
  const Measurement z = testing::synthetic_measurement(testing::true_state(), rng);
  // 403 states over a box of ~6 x 6 cells: particles outnumber the box's nodes, and the count is not
  // a multiple of the SIMD paths' four lanes; a NaN state rides along (off the lattice: -inf).
  StateMatrix s = random_states(rng, 403, 1.0, 1.0 + 6.0 * h);
  s.row(9) << std::nan(""), 1.0;
  auto ws = m->make_workspace();
  Eigen::VectorXd dense(s.rows());
  m->log_likelihood(s, z, dense, *ws);
  for (Eigen::Index r = 0; r < s.rows(); ++r) {
    StateMatrix one = s.row(r);
    Eigen::VectorXd v(1);
    m->log_likelihood(one, z, v, *ws);
    if (std::isinf(v(0)))
      EXPECT_EQ(dense(r), v(0)) << "state " << r;
    else
      EXPECT_NEAR(dense(r), v(0), 1e-12 * std::max(1.0, std::abs(v(0)))) << "state " << r;
  }
  EXPECT_EQ(dense(9), -std::numeric_limits<double>::infinity());
}

// A node whose model failed (-inf) poisons exactly the cells where it has weight: the engine's SIMD
// interpolation cannot tell -inf x 0 from -inf, so it redoes those states by the scalar rule. A
// lattice model with known node values (i + 10 j, node (2, 2) at -inf), on both paths.
class KnownNodes final : public MeasurementModel {
 public:
  explicit KnownNodes(double cost = std::numeric_limits<double>::infinity()) : cost_(cost) {
    lattice_.spacing = 1.0, lattice_.nx = 5, lattice_.ny = 5;
  }
  double node_cost() const override { return cost_; }
  std::string name() const override { return "known-nodes"; }
  const std::vector<std::size_t>& channels() const override { return channels_; }
  const StateLattice* lattice() const override { return &lattice_; }
  void prepare(const Measurement&, ModelWorkspace&) const override {}
  void exact_log_likelihood(const double*, std::size_t n, double* out, ModelWorkspace&) const override {
    std::fill_n(out, n, -std::numeric_limits<double>::infinity());
  }
  void node_log_likelihood(std::span<const std::uint32_t> nodes, double* out, ModelWorkspace&) const override {
    for (std::size_t k = 0; k < nodes.size(); ++k) {
      const long i = static_cast<long>(nodes[k]) % lattice_.nx, j = static_cast<long>(nodes[k]) / lattice_.nx;
      out[k] = i == 2 && j == 2 ? -std::numeric_limits<double>::infinity() : static_cast<double>(i + 10 * j);
    }
  }

 private:
  double cost_;
  StateLattice lattice_;
  std::vector<std::size_t> channels_;
};

// The sparse path lists nodes once each for a costly node, and each occupied cell's four nodes for
// a cheap one (node_cost() <= kCellListingCost): the same values either way, a shared node listed
// once or twice. Two states in each of three cells, two of the cells side by side (sharing two
// nodes), one of them next to the failed node.
TEST(ModelLatticeEngine, CheapNodesAreListedPerCellWithTheSameValues) {
  const Measurement z(0);
  StateMatrix s(6, 2);
  s << 0.25, 0.5, 0.75, 0.25, 1.5, 0.5, 1.25, 0.75, 3.5, 3.5, 3.25, 3.75;
  const KnownNodes costly, cheap(MeasurementModel::kCellListingCost);
  auto wc = costly.make_workspace(), wq = cheap.make_workspace();
  Eigen::VectorXd a(s.rows()), b(s.rows());
  costly.log_likelihood(s, z, a, *wc);
  cheap.log_likelihood(s, z, b, *wq);
  EXPECT_EQ(wc->nodes_evaluated, 10u);  // cells (0, 0) and (1, 0) share two nodes
  EXPECT_EQ(wq->nodes_evaluated, 12u);  // four per cell
  for (Eigen::Index r = 0; r < s.rows(); ++r) {
    const double want = s(r, 0) + 10.0 * s(r, 1);  // the bilinear blend of i + 10 j is exact
    EXPECT_EQ(a(r), want) << "state " << r;
    EXPECT_EQ(b(r), want) << "state " << r;
  }
  StateMatrix failed(1, 2);
  failed << 1.5, 1.5;  // the failed node (2, 2) has weight 1/4
  Eigen::VectorXd v(1);
  cheap.log_likelihood(failed, z, v, *wq);
  EXPECT_EQ(v(0), -std::numeric_limits<double>::infinity());
}

TEST(ModelLatticeEngine, AFailedNodeGivesMinusInfinityOnlyWhereItHasWeight) {
  const KnownNodes m;
  const Measurement z(0);
  // (state, value): the failed node with weight 1/4, with weight 0 on a cell edge (x = 1 and y = 3:
  // the lerp alone would give NaN there), and a cell away from it.
  const std::vector<std::array<double, 3>> cases = {{1.5, 1.5, -std::numeric_limits<double>::infinity()},
                                                    {1.0, 1.5, 16.0},
                                                    {2.5, 3.0, 32.5},
                                                    {0.25, 0.5, 5.25}};
  StateMatrix many(400, 2);  // 400 states in a 5 x 5 box: the dense path
  for (Eigen::Index r = 0; r < many.rows(); ++r) {
    const auto& c = cases[static_cast<std::size_t>(r) % cases.size()];
    many.row(r) << c[0], c[1];
  }
  auto ws = m.make_workspace();
  Eigen::VectorXd out(many.rows());
  m.log_likelihood(many, z, out, *ws);
  for (Eigen::Index r = 0; r < many.rows(); ++r) {
    const auto& c = cases[static_cast<std::size_t>(r) % cases.size()];
    EXPECT_EQ(out(r), c[2]) << "dense, state " << r;
    StateMatrix one = many.row(r);
    Eigen::VectorXd v(1);
    m.log_likelihood(one, z, v, *ws);  // one state: the sparse path
    EXPECT_EQ(v(0), c[2]) << "sparse, state " << r;
  }
}

std::string test_name(const ::testing::TestParamInfo<std::string>& info) {
  std::string s = info.param;
  std::replace_if(s.begin(), s.end(), [](char c) { return !std::isalnum(static_cast<unsigned char>(c)); }, '_');
  return s;
}
INSTANTIATE_TEST_SUITE_P(AllModels, ModelLattice, ::testing::ValuesIn(model_names()), test_name);

// Every 5th x 7th node of a lattice over the test map (0.03 in), as states.
StateMatrix sampled_nodes(const StateLattice& lat) {
  StateMatrix nodes(0, 2);
  for (long j = 0; j < lat.ny; j += 7)
    for (long i = 0; i < lat.nx; i += 5) {
      nodes.conservativeResize(nodes.rows() + 1, 2);
      nodes.row(nodes.rows() - 1) << lat.node(i, j).x, lat.node(i, j).y;
    }
  return nodes;
}

// Worst error (relative, or absolute below 1 nat) of `fast` (a lattice) against `exact` at the
// states `nodes` (lattice nodes), for a measurement, one far outside the corpus, and z = the local
// mean at three of the nodes (maha = 0, where the records' terms cancel most).
double worst_error_at_nodes(const LocalGaussianModel& fast, const LocalGaussianModel& exact, const StateMatrix& nodes,
                            const std::vector<std::size_t>& channels) {
  Rng rng(5);
  std::vector<Measurement> zs{testing::synthetic_measurement(testing::true_state(), rng)};
  Measurement far = zs.front();
  for (const std::size_t c : channels) far(static_cast<Eigen::Index>(c)) = 50.0 * far(static_cast<Eigen::Index>(c)) + 3.0;
  zs.push_back(far);
  for (const Eigen::Index r : {Eigen::Index{0}, nodes.rows() / 2, nodes.rows() - 1}) {
    Eigen::VectorXd mean;
    Eigen::MatrixXd cov;
    exact.moments({nodes(r, 0), nodes(r, 1)}, mean, cov);
    Measurement at_mean = zs.front();
    for (std::size_t j = 0; j < channels.size(); ++j)
      at_mean(static_cast<Eigen::Index>(channels[j])) = mean(static_cast<Eigen::Index>(j));
    zs.push_back(at_mean);
  }
  double worst = 0.0;
  for (const Measurement& z : zs) {
    Eigen::VectorXd of(nodes.rows()), oe(nodes.rows());
    fast.log_likelihood(nodes, z, of);
    exact.log_likelihood(nodes, z, oe);
    for (Eigen::Index r = 0; r < nodes.rows(); ++r) {
      EXPECT_TRUE(std::isfinite(oe(r)));
      worst = std::max(worst, std::abs(of(r) - oe(r)) / std::max(1.0, std::abs(oe(r))));
    }
  }
  return worst;
}

std::vector<std::size_t> all_channels(const HapticMap& m) {
  std::vector<std::size_t> all(m.channels().size());
  for (std::size_t c = 0; c < all.size(); ++c) all[c] = c;
  return all;
}

// The local Gaussians (Eq. 4-7) at a lattice node are the exact model at the node. The lattice form
// is a dot product of the node's coefficients with the measurement's quadratic features, whose terms
// cancel where z is near the node's mean: so also z = the node's own local mean (maha = 0, the worst
// cancellation) and z far outside the corpus, at the default floor and without one (Eq. 5 as the
// paper writes it), on 1, 3 and all 19 channels.
TEST(LocalGaussianLattice, EqualsTheExactModelAtNodes) {
  const auto m = HapticMap::build(testing::synthetic_corpus(31));
  const auto lat = StateLattice::covering(m->bounds(), 0.03, 0.1, 1e6);
  ASSERT_TRUE(lat);
  const std::vector<std::size_t> all = all_channels(*m);
  ASSERT_GT(all.size(), 8u);
  const StateMatrix nodes = sampled_nodes(*lat);
  double worst_floor = 0.0, worst_none = 0.0;
  for (const double floor : {0.05, 0.0})
    for (const std::vector<std::size_t>& channels :
         {std::vector<std::size_t>{0, 1, 2}, std::vector<std::size_t>{4}, all}) {
      const LocalGaussianModel fast(m, channels, {12, floor}, lat), exact(m, channels, {12, floor});
      EXPECT_FALSE(fast.low_rank()) << channels.size() << " channels, k 12";  // d < 2k: the quadratic form
      // The floor keeps every node in the dot-product form; without it, 19 channels from 12
      // neighbours are rank-deficient and keep the direct form.
      if (floor > 0.0) {
        EXPECT_EQ(fast.direct_form_nodes(), 0u) << channels.size() << " channels";
      } else if (channels.size() > 12) {
        EXPECT_GT(fast.direct_form_nodes(), 0u);
      }
      double& worst = floor > 0.0 ? worst_floor : worst_none;
      worst = std::max(worst, worst_error_at_nodes(fast, exact, nodes, channels));
    }
  // Measured: ~1e-13 with the floor, ~1e-12 without (relative, or absolute below 1 nat).
  EXPECT_LT(worst_floor, 1e-10);
  EXPECT_LT(worst_none, 1e-8);
  std::printf("lattice form vs exact at nodes, worst relative error: floor %.2g, no floor %.2g\n", worst_floor,
              worst_none);
}

// The low-rank (Woodbury) records, used where the k neighbours span at most half the channels and
// there is a floor, are the exact model at the nodes too: one tactile sensor's 8 channels with k = 4,
// and all 19 channels with k = 6 and 9. Without a floor, or with d < 2k, the quadratic form is kept.
TEST(LocalGaussianLattice, LowRankFormEqualsTheExactModelAtNodes) {
  const auto m = HapticMap::build(testing::synthetic_corpus(31));
  const auto lat = StateLattice::covering(m->bounds(), 0.03, 0.1, 1e6);
  ASSERT_TRUE(lat);
  const std::vector<std::size_t> all = all_channels(*m), one_sensor{3, 4, 5, 6, 7, 8, 9, 10};
  const StateMatrix nodes = sampled_nodes(*lat);
  double worst = 0.0;
  for (const auto& [k, channels] : std::vector<std::pair<std::size_t, std::vector<std::size_t>>>{
           {4, one_sensor}, {6, all}, {9, all}}) {
    const LocalGaussianModel fast(m, channels, {k, 0.05}, lat), exact(m, channels, {k, 0.05});
    ASSERT_TRUE(fast.low_rank()) << channels.size() << " channels, k " << k;
    EXPECT_EQ(fast.direct_form_nodes(), 0u);
    // Record: k(k+1)/2 + k + 2 doubles and k indices, against d(d+1)/2 + d + 1 doubles (the
    // lattice's memory budget, which the form does not change).
    const double kd = static_cast<double>(k);
    EXPECT_DOUBLE_EQ(fast.node_bytes(), 8.0 * (kd * (kd + 1) / 2 + kd + 2) + 4.0 * kd);
    EXPECT_DOUBLE_EQ(fast.node_bytes(), LocalGaussianModel::low_rank_node_bytes(k));
    EXPECT_LT(fast.node_bytes(), 8.0 * LocalGaussianModel::doubles_per_node(channels.size()));
    worst = std::max(worst, worst_error_at_nodes(fast, exact, nodes, channels));
  }
  EXPECT_LT(worst, 1e-10);
  std::printf("low-rank form vs exact at nodes, worst relative error %.2g\n", worst);
  EXPECT_FALSE(LocalGaussianModel(m, one_sensor, {5, 0.05}, lat).low_rank());  // 8 < 2 x 5
  EXPECT_FALSE(LocalGaussianModel(m, one_sensor, {4, 0.0}, lat).low_rank());   // no floor: no Woodbury
}

// The low-rank form computes each training pair's g = y_i . y where a node first needs it (one
// thread, few nodes), or for all pairs first (many nodes, or threads). Every way gives bitwise the
// same node values, and a new measurement invalidates the last one's g.
TEST(LocalGaussianLattice, LowRankPassesAgreeBitwise) {
  const auto m = HapticMap::build(testing::synthetic_corpus(31));
  const auto lat = StateLattice::covering(m->bounds(), 0.03, 0.1, 1e6);
  ASSERT_TRUE(lat);
  const LocalGaussianModel model(m, all_channels(*m), {6, 0.05}, lat);
  ASSERT_TRUE(model.low_rank());
  std::vector<std::uint32_t> nodes(lat->nodes());
  for (std::size_t c = 0; c < nodes.size(); ++c) nodes[c] = static_cast<std::uint32_t>((c * 7919) % nodes.size());
  ASSERT_GE(nodes.size(), 2048u);             // threaded calls need 2048 nodes
  ASSERT_GE(nodes.size() * 6, m->size());     // all pairs at once
  ASSERT_LT(40u * 6u, m->size());             // 40 nodes: pair by pair
  Rng rng(8);
  const Measurement z1 = testing::synthetic_measurement({0.7, 1.1}, rng);
  const Measurement z2 = testing::synthetic_measurement({1.4, 0.6}, rng);
  auto all_at_once = [&](const Measurement& z, int threads) {
    auto ws = model.make_workspace();
    ws->set_threads(threads);
    std::vector<double> out(nodes.size());
    model.prepare(z, *ws);
    model.node_log_likelihood(nodes, out.data(), *ws);
    return out;
  };
  auto lazy = model.make_workspace();
  for (const Measurement* z : {&z1, &z2}) {
    const std::vector<double> dense = all_at_once(*z, 1), threaded = all_at_once(*z, 2);
    std::vector<double> chunked(nodes.size());
    model.prepare(*z, *lazy);
    for (std::size_t lo = 0; lo < nodes.size(); lo += 40) {
      const std::size_t n = std::min<std::size_t>(40, nodes.size() - lo);
      model.node_log_likelihood(std::span(nodes).subspan(lo, n), chunked.data() + lo, *lazy);
    }
    std::size_t finite = 0;
    for (std::size_t c = 0; c < nodes.size(); ++c) {
      ASSERT_EQ(dense[c], threaded[c]) << "node " << nodes[c];
      ASSERT_EQ(dense[c], chunked[c]) << "node " << nodes[c];
      finite += std::isfinite(dense[c]) ? 1 : 0;
    }
    EXPECT_EQ(finite, nodes.size());
  }
}

// Short quadratic-form records (3 channels: 10 terms) are stored in groups of four nodes and
// evaluated in a group's lanes: a node's value is the same whether its group is listed whole (rows
// of the dense box, runs of one to four groups), alone, out of order, twice, or split across calls.
TEST(LocalGaussianLattice, GroupedRecordsGiveOneValuePerNodeWhateverTheListing) {
  const auto m = HapticMap::build(testing::synthetic_corpus(31));
  const auto lat = StateLattice::covering(m->bounds(), 0.03, 0.1, 1e6);
  ASSERT_TRUE(lat);
  const LocalGaussianModel model(m, {0, 1, 2}, {12, 0.05}, lat);
  ASSERT_FALSE(model.low_rank());
  Rng rng(8);
  const Measurement z = testing::synthetic_measurement({0.7, 1.1}, rng);
  auto ws = model.make_workspace();
  model.prepare(z, *ws);
  std::vector<std::uint32_t> rows(lat->nodes());
  for (std::size_t c = 0; c < rows.size(); ++c) rows[c] = static_cast<std::uint32_t>(c);
  std::vector<double> whole(rows.size());
  model.node_log_likelihood(rows, whole.data(), *ws);
  // Scattered, each node twice, in chunks of 7 that split groups.
  std::vector<std::uint32_t> scattered;
  for (std::size_t c = 0; c < rows.size(); ++c) scattered.push_back(static_cast<std::uint32_t>((c * 7919) % rows.size()));
  scattered.insert(scattered.end(), scattered.begin(), scattered.end());
  std::vector<double> out(scattered.size());
  for (std::size_t lo = 0; lo < scattered.size(); lo += 7) {
    const std::size_t n = std::min<std::size_t>(7, scattered.size() - lo);
    model.node_log_likelihood(std::span(scattered).subspan(lo, n), out.data() + lo, *ws);
  }
  for (std::size_t k = 0; k < scattered.size(); ++k) ASSERT_EQ(out[k], whole[scattered[k]]) << "node " << scattered[k];
  // One node at a time, and runs starting off a group boundary.
  for (std::size_t c = 0; c < rows.size(); c += 13) {
    double v;
    model.node_log_likelihood(std::span(rows).subspan(c, 1), &v, *ws);
    ASSERT_EQ(v, whole[c]) << "node " << c;
  }
  for (std::size_t lo = 1; lo + 40 < rows.size(); lo += 37) {
    std::vector<double> run(40);
    model.node_log_likelihood(std::span(rows).subspan(lo, 40), run.data(), *ws);
    for (std::size_t k = 0; k < 40; ++k) ASSERT_EQ(run[k], whole[lo + k]) << "node " << lo + k;
  }
  std::size_t finite = 0;
  for (const double v : whole) finite += std::isfinite(v) ? 1 : 0;
  EXPECT_EQ(finite, whole.size());
}

TEST(ModelLatticeConfig, SpacingAndLimits) {
  const auto map = HapticMap::build(testing::synthetic_corpus(31));
  ModelConfig cfg;
  cfg.state_grid = std::nan("");
  EXPECT_THROW(make_model("tactile-gmm", map, cfg), ConfigError);
  cfg.state_grid = 1e-6;  // explicit and too fine: refused, not coarsened silently
  EXPECT_THROW(make_model("proprio", map, cfg), ConfigError);
  cfg.state_grid = 0.05;
  const auto m = make_model("proprio+tactile-gmm", map, cfg);
  ASSERT_NE(m->lattice(), nullptr);
  EXPECT_DOUBLE_EQ(m->lattice()->spacing, 0.05);
  // Auto: the mixture's rule sqrt(sigma_x) / 4 bounds the spacing.
  cfg.state_grid = -1.0;
  const auto a = make_model("tactile-gmm", map, cfg);
  EXPECT_LE(a->lattice()->spacing, 0.25 * std::sqrt(cfg.gmm_sigma_x) + 1e-12);
}

}  // namespace
}  // namespace hapticloc

namespace hapticloc {
namespace {

// The engine's cull (ModelWorkspace::negligible, the filter's negligible_nats): with 75 states over
// the map and a measurement on the feature, a state kept has the value it has without the cull; a
// culled state gets an upper bound of its value that is still more than the margin below the best
// state's. Eq. 9 culls states here; a model without bounds none.
TEST(ModelLatticeEngine, CulledStatesGetAnUpperBoundBelowTheBestByTheMarginOthersTheirValue) {
  const auto map = HapticMap::build(testing::synthetic_corpus(32));
  std::size_t models_with_bounds = 0;
  for (const std::string& name : model_names()) {
    const auto m = make_model(name, map);
    if (name.find("onoff") == std::string::npos && name.find("gmm") != std::string::npos) {
      EXPECT_TRUE(m->has_cell_bound()) << name;
    }
    const auto exact_ws = m->make_workspace(), cull_ws = m->make_workspace();
    cull_ws->negligible = 10.0;  // the filter's 60 nats, scaled to this small map's spread of values
    Rng rng(9);
    std::uint64_t culled = 0;
    for (int call = 0; call < 4; ++call) {
      const Measurement z = testing::synthetic_measurement(testing::true_state(), rng);
      const StateMatrix s = random_states(rng, 75);
      Eigen::VectorXd exact(75), cull(75);
      m->log_likelihood(s, z, exact, *exact_ws);
      const std::uint64_t before = cull_ws->states_culled;
      m->log_likelihood(s, z, cull, *cull_ws);
      culled += cull_ws->states_culled - before;
      const double best = exact.maxCoeff();
      for (int r = 0; r < 75; ++r) {
        ASSERT_FALSE(std::isnan(cull(r))) << name;
        if (cull(r) == exact(r)) continue;
        // Kept states' values do not depend on which nodes were evaluated with them, up to the
        // summation order of the mixture's runs of nodes.
        if (std::abs(cull(r) - exact(r)) <= 1e-9 * std::max(1.0, std::abs(exact(r)))) continue;
        EXPECT_GT(cull(r), exact(r)) << name << " state " << r;
        EXPECT_LT(cull(r), best - 10.0) << name << " state " << r;
      }
      cull_ws->cull_pause = 0;  // every call culls here (the pause is a speed choice)
    }
    if (!m->has_cell_bound()) {
      EXPECT_EQ(culled, 0u) << name;
    }
    // Eq. 9's bounds exclude the flat regions for this on-feature measurement (with the proprioceptive
    // part, whose bound is its Gaussians' normalizer, this small map's values are too close).
    if (name == "tactile-gmm") {
      ++models_with_bounds;
      EXPECT_GT(culled, 20u) << name;
    }
  }
  EXPECT_EQ(models_with_bounds, 1u);
}

}  // namespace
}  // namespace hapticloc
