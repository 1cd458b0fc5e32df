// log_likelihood of every registered model on a simulated bump map (sim::simulate(SimConfig{}, 1)),
// at 75, 1,000 and 100,000 particles, with the default lattice (ModelConfig::state_grid = 0.01 in,
// "fast") and with the exact reference path (state_grid = 0, "exact"), so both run in the same process.
// Particles: normal around a training state near the map's centre (std 0.25 in), as a filter's
// cloud after a few steps. Run: bench_models --benchmark_filter=... (items/s = particles scored per s).
#include <benchmark/benchmark.h>

#include <limits>
#include <map>
#include <memory>
#include <random>
#include <string>

#include "hapticloc/map/haptic_map.hpp"
#include "hapticloc/models/model_registry.hpp"
#include "hapticloc/sim/swipe_simulator.hpp"

namespace {
using namespace hapticloc;

struct Fixture {
  std::shared_ptr<const HapticMap> map;
  Measurement z;
  Point2 centre{};
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture out;
    out.map = HapticMap::build(sim::simulate(sim::SimConfig{}, 1).train);
    const Box2 b = out.map->bounds();
    const double cx = 0.5 * (b.x_min + b.x_max), cy = 0.5 * (b.y_min + b.y_max);
    Eigen::Index best = 0;
    double best_d = std::numeric_limits<double>::infinity();
    for (Eigen::Index i = 0; i < out.map->states().rows(); ++i) {
      const double dx = out.map->states()(i, 0) - cx, dy = out.map->states()(i, 1) - cy;
      if (dx * dx + dy * dy < best_d) best_d = dx * dx + dy * dy, best = i;
    }
    out.z = out.map->measurements().row(best).transpose();
    out.centre = {out.map->states()(best, 0), out.map->states()(best, 1)};
    return out;
  }();
  return f;
}

MeasurementModelPtr model_for(const std::string& name, bool exact) {
  static std::map<std::string, MeasurementModelPtr> cache;  // built once per (model, path), outside timing
  const std::string key = name + (exact ? "/exact" : "/fast");
  auto& m = cache[key];
  if (!m) {
    ModelConfig cfg;
    if (exact) cfg.state_grid = 0.0;
    m = make_model(name, fixture().map, cfg);
  }
  return m;
}

void bench(benchmark::State& state, const std::string& name, bool exact) {
  const Fixture& f = fixture();
  const auto model = model_for(name, exact);
  const auto n = static_cast<Eigen::Index>(state.range(0));
  Rng rng(7);
  std::normal_distribution<double> g(0.0, 0.25);
  StateMatrix s(n, 2);
  for (Eigen::Index i = 0; i < n; ++i) s.row(i) << f.centre.x + g(rng), f.centre.y + g(rng);
  Eigen::VectorXd out(n);
  for (auto _ : state) {
    model->log_likelihood(s, f.z, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * n);
}

const bool registered = [] {
  for (const auto& name : model_names())
    for (bool exact : {false, true})
      benchmark::RegisterBenchmark((name + (exact ? "/exact" : "/fast")).c_str(),
                                   [name, exact](benchmark::State& st) { bench(st, name, exact); })
          ->Arg(75)
          ->Arg(1000)
          ->Arg(100000)
          ->Unit(benchmark::kMillisecond);
  return true;
}();
}  // namespace

BENCHMARK_MAIN();
