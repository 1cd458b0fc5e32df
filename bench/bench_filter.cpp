// The SIR step alone (resample, inject, predict, weight, estimate) with a measurement model whose
// cost is negligible (a Gaussian bump in state, no lattice), so the filter's own cost per step is
// measured apart from any learned model; and each registered model's log_likelihood with one
// workspace reused across calls, as the filter calls it; and each model's whole filter step along
// the start of a test swipe (swipe_start), the workload of `bench --matrix` at 75 particles, warm
// and repeatable where the matrix's single cold run is not. CPU time per step (items/s =
// particles/s, or steps/s for swipe_start). Run: bench_filter --benchmark_filter=filter_step
#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "hapticloc/filter/localizer.hpp"
#include "hapticloc/filter/particle_filter.hpp"
#include "hapticloc/map/haptic_map.hpp"
#include "hapticloc/models/model_registry.hpp"
#include "hapticloc/sim/swipe_simulator.hpp"

namespace {
using namespace hapticloc;

// log p(z | x) = -|x - c|^2 / (2 s^2): peaked enough that resampling does real work.
class BumpModel final : public MeasurementModel {
 public:
  std::string name() const override { return "bench-bump"; }
  const std::vector<std::size_t>& channels() const override { return channels_; }
  void prepare(const Measurement&, ModelWorkspace&) const override {}
  void exact_log_likelihood(const double* xy, std::size_t n, double* out, ModelWorkspace&) const override {
    for (std::size_t i = 0; i < n; ++i) {
      const double dx = xy[2 * i] - 1.0, dy = xy[2 * i + 1] - 1.0;
      out[i] = -(dx * dx + dy * dy) * 12.5;
    }
  }

 private:
  std::vector<std::size_t> channels_;
};

void filter_step(benchmark::State& state) {
  FilterConfig cfg;
  cfg.particles = static_cast<std::size_t>(state.range(0));
  ParticleFilter pf(std::make_shared<BumpModel>(), Box2{0.0, 0.0, 2.0, 2.0}, cfg);
  const Measurement z = Measurement::Zero(1);
  double sink = 0.0;
  for (auto _ : state) {
    const Estimate e = pf.step({0.001, 0.0}, z);
    sink += e.mean.x;
  }
  benchmark::DoNotOptimize(sink);
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(filter_step)->Arg(75)->Arg(100000)->Unit(benchmark::kMicrosecond);

const sim::SimulatedData& bump_scan() {
  static const auto scan = sim::simulate(sim::SimConfig{}, 1);
  return scan;
}

const std::shared_ptr<const HapticMap>& bump_map() {
  static const auto map = HapticMap::build(bump_scan().train);
  return map;
}

// Each registered model over the bump map, built once for every benchmark that uses it.
const MeasurementModelPtr& bump_model(const std::string& name) {
  static std::map<std::string, MeasurementModelPtr> cache;
  auto& model = cache[name];
  if (!model) model = make_model(name, bump_map(), ModelConfig{});
  return model;
}

// A model's weighting of a filter's particle set after a few steps over the bump map, workspace
// reused (the filter's call pattern).
void model_step(benchmark::State& state, const std::string& name) {
  const auto& map = bump_map();
  const MeasurementModelPtr& model = bump_model(name);
  FilterConfig cfg;
  cfg.particles = static_cast<std::size_t>(state.range(0));
  ParticleFilter pf(model, map->bounds(), cfg);
  const Measurement z = map->measurements().row(map->size() / 2).transpose();
  for (int i = 0; i < 5; ++i) pf.step({0.0, 0.0}, z);
  const StateMatrix s = pf.particles();
  auto ws = model->make_workspace();
  Eigen::VectorXd out(s.rows());
  for (auto _ : state) {
    model->log_likelihood(s, z, out, *ws);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

// A model's whole step (Localizer::process: resample, inject, predict, weight, estimate) over the
// first 100 rows of the bump's test scan, 75 particles, one thread: one iteration is a fresh
// Localizer over those rows, so the particles start spread over the map as in a swipe's first steps.
void swipe_start(benchmark::State& state, const std::string& name) {
  const auto& map = bump_map();
  const MeasurementModelPtr& model = bump_model(name);
  const Corpus& log = bump_scan().test;
  const std::size_t steps = std::min<std::size_t>(100, log.size());
  std::vector<LogRow> rows;
  for (std::size_t k = 0; k < steps; ++k) rows.push_back(log.row(k));
  LocalizerOptions options;
  options.filter.particles = static_cast<std::size_t>(state.range(0));
  double sink = 0.0;
  for (auto _ : state) {
    state.PauseTiming();  // construction (the workspace) is not a step
    Localizer loc(model, map->bounds(), options);
    state.ResumeTiming();
    for (const LogRow& r : rows) sink += loc.process(r).estimate.mean.x;
  }
  benchmark::DoNotOptimize(sink);
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(steps));
}

const bool registered = [] {
  for (const auto& name : model_names())
    benchmark::RegisterBenchmark(("model/" + name).c_str(), [name](benchmark::State& st) { model_step(st, name); })
        ->Arg(75)
        ->Arg(100000)
        ->Unit(benchmark::kMicrosecond);
  for (const auto& name : model_names())
    benchmark::RegisterBenchmark(("swipe_start/" + name).c_str(), [name](benchmark::State& st) { swipe_start(st, name); })
        ->Arg(75)
        ->Unit(benchmark::kMicrosecond);
  return true;
}();
}  // namespace

BENCHMARK_MAIN();
