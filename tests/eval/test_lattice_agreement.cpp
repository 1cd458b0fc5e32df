// lattice_agreement: its figures are those of |lattice - exact| over the states within the window of
// each row's best, on models whose difference is known (a plane, and the plane plus one nat), and in
// order on the registered models; bad arguments are refused.
#include <gtest/gtest.h>

#include <cstdio>
#include <limits>

#include "hapticloc/core/error.hpp"
#include "hapticloc/eval/lattice_agreement.hpp"
#include "hapticloc/models/model_registry.hpp"
#include "hapticloc/sim/synthetic_corpus.hpp"

namespace hapticloc {
namespace {

// log p = 3 x - 2 y (+ offset at the lattice's nodes and off it), whatever the measurement: the
// bilinear blend of a plane is the plane, so the lattice differs from the exact model by the offset.
class Plane final : public MeasurementModel {
 public:
  Plane(std::optional<StateLattice> lattice, double offset) : lattice_(lattice), offset_(offset) {}
  std::string name() const override { return "plane"; }
  const std::vector<std::size_t>& channels() const override { return channels_; }
  const StateLattice* lattice() const override { return lattice_ ? &*lattice_ : nullptr; }
  void prepare(const Measurement&, ModelWorkspace&) const override {}
  void exact_log_likelihood(const double* xy, std::size_t n, double* out, ModelWorkspace&) const override {
    for (std::size_t r = 0; r < n; ++r) out[r] = value(xy[2 * r], xy[2 * r + 1]);
  }
  void node_log_likelihood(std::span<const std::uint32_t> nodes, double* out, ModelWorkspace&) const override {
    for (std::size_t k = 0; k < nodes.size(); ++k) {
      const Point2 p = lattice_->node(static_cast<long>(nodes[k]) % lattice_->nx, static_cast<long>(nodes[k]) / lattice_->nx);
      out[k] = value(p.x, p.y);
    }
  }

 private:
  double value(double x, double y) const { return 3.0 * x - 2.0 * y + offset_; }
  std::optional<StateLattice> lattice_;
  double offset_;
  std::vector<std::size_t> channels_;
};

struct Data {
  std::shared_ptr<const HapticMap> map;
  Corpus log;
};

const Data& data() {
  static const Data d = [] {
    sim::SyntheticCorpusConfig c;
    c.pairs = 1500;
    c.test_swipes = 2;
    auto s = sim::synthetic_corpus(c, 3);
    return Data{HapticMap::build(s.train), std::move(s.test)};
  }();
  return d;
}

std::optional<StateLattice> lattice_over(const HapticMap& map) {
  return StateLattice::covering(map.bounds(), 0.05, 0.25 * map.bounds().width(), 1e6);
}

TEST(LatticeAgreement, MeasuresTheDifferenceAtTheStatesThatCouldCarryWeight) {
  const auto& d = data();
  const Plane exact(std::nullopt, 0.0), same(lattice_over(*d.map), 0.0), shifted(lattice_over(*d.map), 1.0);
  LatticeAgreementConfig cfg;
  cfg.rows = 5;
  cfg.states_per_row = 50;
  const LatticeAgreement a = lattice_agreement(same, exact, *d.map, d.log, cfg);
  EXPECT_EQ(a.model, "plane");
  EXPECT_EQ(a.rows, 5u);
  EXPECT_EQ(a.states, 250u);
  // 3 x - 2 y spans ~11 nats over the 2.25 in map: every state is within 20 of its row's best.
  EXPECT_EQ(a.weighted, 250u);
  EXPECT_EQ(a.lattice_minus_inf, 0u);
  EXPECT_LT(a.max, 1e-12);
  EXPECT_DOUBLE_EQ(a.spacing, 0.05);
  const LatticeAgreement b = lattice_agreement(shifted, exact, *d.map, d.log, cfg);
  EXPECT_NEAR(b.median, 1.0, 1e-12);
  EXPECT_NEAR(b.p95, 1.0, 1e-12);
  EXPECT_NEAR(b.max, 1.0, 1e-12);
  // A narrow window keeps fewer states, and at least each row's best.
  cfg.window_nats = 1.0;
  const LatticeAgreement c = lattice_agreement(shifted, exact, *d.map, d.log, cfg);
  EXPECT_LT(c.weighted, 250u);
  EXPECT_GE(c.weighted, 5u);
  // Reproducible from its seed; another seed samples other states.
  EXPECT_EQ(lattice_agreement(shifted, exact, *d.map, d.log, cfg).weighted, c.weighted);
  cfg.seed = 2;
  cfg.window_nats = 20.0;
  EXPECT_EQ(lattice_agreement(same, exact, *d.map, d.log, cfg).weighted, 250u);
}

TEST(LatticeAgreement, RegisteredModelsGiveOrderedFiguresOfAnInterpolation) {
  const auto& d = data();
  ModelConfig exact_cfg;
  exact_cfg.state_grid = 0.0;
  for (const std::string name : {"proprio", "tactile-gmm"}) {
    const auto fast = make_model(name, d.map), exact = make_model(name, d.map, exact_cfg);
    LatticeAgreementConfig cfg;
    cfg.rows = 4;
    cfg.states_per_row = 100;
    const LatticeAgreement a = lattice_agreement(*fast, *exact, *d.map, d.log, cfg);
    EXPECT_EQ(a.states, 400u) << name;
    EXPECT_GT(a.weighted, 10u) << name;
    EXPECT_LE(a.weighted, a.states) << name;
    EXPECT_LE(a.median, a.p95) << name;
    EXPECT_LE(a.p95, a.max) << name;
    // Eq. 9's kernel is smooth at the lattice's scale: within the engine's 2-nat bound here too
    // (measured 0.34). The local Gaussians' k-NN moments jump between nodes: 2.4 on this sparse map.
    if (name == "tactile-gmm") {
      EXPECT_LT(a.p95, 2.0);
    }
    std::printf("%s: median %.3g, 95th percentile %.3g, max %.3g nats over %zu states\n", name.c_str(), a.median, a.p95,
                a.max, a.weighted);
    EXPECT_GT(a.max, 0.0) << name;  // an interpolation, not the exact model
  }
}

TEST(LatticeAgreement, RefusesBadArguments) {
  const auto& d = data();
  const Plane exact(std::nullopt, 0.0), fast(lattice_over(*d.map), 0.0);
  EXPECT_THROW(lattice_agreement(exact, exact, *d.map, d.log), ConfigError);  // no lattice
  EXPECT_THROW(lattice_agreement(fast, fast, *d.map, d.log), ConfigError);    // a reference with one
  EXPECT_THROW(lattice_agreement(fast, exact, *d.map, Corpus{}), ConfigError);
  LatticeAgreementConfig cfg;
  cfg.rows = 0;
  EXPECT_THROW(lattice_agreement(fast, exact, *d.map, d.log, cfg), ConfigError);
  cfg = {};
  cfg.states_per_row = 1;
  EXPECT_THROW(lattice_agreement(fast, exact, *d.map, d.log, cfg), ConfigError);
  cfg = {};
  cfg.window_nats = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(lattice_agreement(fast, exact, *d.map, d.log, cfg), ConfigError);
}

}  // namespace
}  // namespace hapticloc
