// bench_filter: every (model, particle count, path) is measured over the requested steps, the exact
// baseline is the state_grid = 0 model, each model's untimed warm-up step is reported once, and the
// log's sample rate is read from its timestamps.
#include <gtest/gtest.h>

#include "hapticloc/core/error.hpp"
#include "hapticloc/eval/filter_benchmark.hpp"
#include "hapticloc/sim/swipe_simulator.hpp"

namespace hapticloc {
namespace {

TEST(FilterBenchmark, MeasuresEveryModelCountAndPath) {
  sim::SimConfig sc;
  sc.protocol.train_scans = 2;
  sc.protocol.test_swipes = 2;
  const auto data = sim::simulate(sc, 4);
  const auto map = HapticMap::build(data.train);
  FilterBenchConfig cfg;
  cfg.models = {"proprio", "tactile-gmm"};
  cfg.particles = {10, 40};
  cfg.steps = 7;
  const FilterBenchResult r = bench_filter(map, data.test, cfg);
  ASSERT_EQ(r.rows.size(), 8u);
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    const auto& row = r.rows[i];
    EXPECT_EQ(row.lattice, i % 2 == 0);  // each lattice row is followed by its exact baseline
    EXPECT_EQ(row.particles, (i / 2) % 2 == 0 ? 10u : 40u);
    EXPECT_EQ(row.model, i < 4 ? "proprio" : "tactile-gmm");
    EXPECT_EQ(row.steps, 7u);
    EXPECT_GT(row.updates_per_s, 0.0);
    // The untimed warm-up step is reported once per model and path, on its first particle count.
    if (row.particles == 10u)
      EXPECT_GT(row.cold_step_seconds, 0.0) << row.model << " lattice " << row.lattice;
    else
      EXPECT_EQ(row.cold_step_seconds, 0.0) << row.model << " lattice " << row.lattice;
    // The records read: proprio's lattice nodes (3 channels: 10 coefficients, 80 B a node), at most
    // the 4 corners of every particle's cell; none on the exact path or for the mixture.
    if (row.lattice && row.model == "proprio") {
      EXPECT_GE(row.node_bytes_per_step, 4 * 80.0);
      EXPECT_LE(row.node_bytes_per_step, 4 * 80.0 * static_cast<double>(row.particles));
    } else {
      EXPECT_EQ(row.node_bytes_per_step, 0.0);
    }
  }
  EXPECT_NEAR(r.log_rows_per_s, sc.protocol.speed / sc.protocol.sample_spacing, 1e-6);
  cfg.exact_baseline = false;
  EXPECT_EQ(bench_filter(map, data.test, cfg).rows.size(), 4u);
}

// repeats: the same steps timed again while the budget allows; the reported rate is the median run's.
TEST(FilterBenchmark, RepeatsAMeasurementWithinItsBudgetAndReportsTheMedianRun) {
  sim::SimConfig sc;
  sc.protocol.train_scans = 1;
  sc.protocol.test_swipes = 1;
  const auto data = sim::simulate(sc, 6);
  const auto map = HapticMap::build(data.train);
  FilterBenchConfig cfg;
  cfg.models = {"proprio"};
  cfg.particles = {20};
  cfg.steps = 5;
  cfg.exact_baseline = false;
  cfg.repeats = 4;
  cfg.max_seconds = 1e6;  // every run fits
  const FilterBenchRow row = bench_filter(map, data.test, cfg).rows.at(0);
  EXPECT_EQ(row.steps, 5u);
  ASSERT_EQ(row.run_updates_per_s.size(), 4u);
  std::size_t at_least = 0, at_most = 0;
  for (double u : row.run_updates_per_s) {
    EXPECT_GT(u, 0.0);
    at_least += u >= row.updates_per_s ? 1 : 0;
    at_most += u <= row.updates_per_s ? 1 : 0;
  }
  EXPECT_GE(at_least, 2u);
  EXPECT_GE(at_most, 2u);
  EXPECT_DOUBLE_EQ(row.updates_per_s, 5.0 / row.seconds);
  // No budget: the first run stops after 3 steps and is the only one.
  cfg.max_seconds = 0.0;
  const FilterBenchRow once = bench_filter(map, data.test, cfg).rows.at(0);
  EXPECT_EQ(once.steps, 3u);
  EXPECT_EQ(once.run_updates_per_s.size(), 1u);
  EXPECT_DOUBLE_EQ(once.updates_per_s, once.run_updates_per_s[0]);
}

TEST(FilterBenchmark, RejectsAnEmptyLogNoModelAndZeroParticles) {
  sim::SimConfig sc;
  sc.protocol.train_scans = 1;
  sc.protocol.test_swipes = 1;
  const auto data = sim::simulate(sc, 5);
  const auto map = HapticMap::build(data.train);
  FilterBenchConfig cfg;
  cfg.models = {"proprio"};
  cfg.particles = {10};
  EXPECT_THROW(bench_filter(map, Corpus{}, cfg), ConfigError);
  cfg.particles = {0};
  EXPECT_THROW(bench_filter(map, data.test, cfg), ConfigError);
  cfg.particles = {10};
  cfg.models.clear();
  EXPECT_THROW(bench_filter(map, data.test, cfg), ConfigError);
}

}  // namespace
}  // namespace hapticloc
