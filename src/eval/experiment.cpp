#include "hapticloc/eval/experiment.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <algorithm>
#include <array>

#include "hapticloc/core/error.hpp"
#include "hapticloc/sim/swipe_simulator.hpp"

namespace hapticloc {

std::vector<std::string> paper_models() {
  return {"proprio", "proprio+tactile", "proprio+tactile-gmm", "proprio+tactile-gmm-onoff"};
}

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

long bin_key(double position, double width) { return std::lround(position / width); }
}  // namespace

std::vector<std::string> features_of(const std::vector<ExperimentRun>& runs) {
  std::vector<std::string> features;
  for (const auto& r : runs)
    if (std::find(features.begin(), features.end(), r.feature) == features.end()) features.push_back(r.feature);
  return features;
}

Stat stat_of(const std::vector<double>& values) {
  Stat st;
  double s = 0, s2 = 0;
  st.min = std::numeric_limits<double>::infinity();
  st.max = -st.min;
  for (double v : values)
    if (std::isfinite(v)) {
      ++st.n;
      s += v;
      s2 += v * v;
      st.min = std::min(st.min, v);
      st.max = std::max(st.max, v);
    }
  if (st.n == 0) return {kNaN, kNaN, kNaN, kNaN, 0};
  st.mean = s / static_cast<double>(st.n);
  st.sd = std::sqrt(std::max(0.0, s2 / static_cast<double>(st.n) - st.mean * st.mean));
  return st;
}

const ModelAggregate* ExperimentResult::find(const std::string& feature, const std::string& model) const {
  for (const auto& a : aggregates)
    if (a.feature == feature && a.model == model) return &a;
  return nullptr;
}

std::vector<ModelAggregate> aggregate_runs(const std::vector<ExperimentRun>& runs) {
  std::vector<ModelAggregate> out;
  for (const auto& f : features_of(runs)) {
    std::vector<const ExperimentRun*> fr;
    for (const auto& r : runs)
      if (r.feature == f) fr.push_back(&r);
    for (const auto& me0 : fr.front()->evaluation.models) {
      ModelAggregate a;
      a.feature = f;
      a.model = me0.model;
      std::map<long, std::array<std::vector<double>, 3>> bins;
      std::map<std::string, std::vector<double>> figs;
      double width = 0.05;
      for (const auto* r : fr) {
        const ModelEvaluation* me = nullptr;
        for (const auto& m : r->evaluation.models)
          if (m.model == a.model) me = &m;
        if (!me) continue;
        if (me->curve.size() >= 2) width = me->curve[1].position - me->curve[0].position;
        for (const auto& b : me->curve) {
          if (b.swipes < min_swipes_for(r->evaluation.test_swipes)) continue;
          auto& v = bins[bin_key(b.position, width)];
          v[0].push_back(b.mean_error);
          v[1].push_back(b.mean_variance);
          v[2].push_back(b.mean_prior_error);
        }
        for (const auto& [k, v] : summary_figures(r->evaluation, *me)) figs[k].push_back(v);
      }
      for (const auto& [k, v] : bins)
        a.curve.push_back({static_cast<double>(k) * width, stat_of(v[0]), stat_of(v[1]), stat_of(v[2])});
      for (const auto& [k, v] : figs) a.figures[k] = stat_of(v);
      out.push_back(std::move(a));
    }
  }
  return out;
}

ExperimentResult run_experiment(const ExperimentConfig& config) {
  if (config.features.empty()) throw ConfigError("experiment: no feature");
  if (config.seeds.empty()) throw ConfigError("experiment: no seed");
  const auto t0 = std::chrono::steady_clock::now();
  ExperimentResult res;
  EvaluationConfig ecfg = config.evaluation;
  ecfg.models = config.models;
  if (ecfg.models.empty()) throw ConfigError("experiment: no model");
  const std::size_t total = config.features.size() * config.seeds.size();
  std::size_t done = 0;
  for (const auto& feature : config.features)
    for (const auto seed : config.seeds) {
      const auto r0 = std::chrono::steady_clock::now();
      auto stage = [&](const std::string& s) {
        if (config.progress) config.progress(feature, seed, s, done, total);
      };
      ExperimentRun run;
      run.feature = feature;
      run.seed = seed;
      stage("simulate");
      sim::SimConfig sc = config.sim;
      sc.feature = feature;
      const sim::SimulatedData data = sim::simulate(sc, seed);
      if (!config.work_dir.empty()) {
        const auto dir = std::filesystem::path(config.work_dir) / feature / ("seed" + std::to_string(seed));
        std::filesystem::create_directories(dir);
        write_corpus((dir / "train.csv").string(), data.train);
        write_corpus((dir / "test.csv").string(), data.test);
      }
      stage("train");
      const auto map = HapticMap::build(data.train, MapConfig{ecfg.model.k});
      run.train_rows = map->size();
      stage("evaluate");
      EvaluationConfig e = ecfg;
      e.localizer.filter.seed = seed;
      if (config.progress)
        e.progress = [&](std::size_t d, std::size_t t) {
          config.progress(feature, seed, "evaluate " + std::to_string(100 * d / std::max<std::size_t>(1, t)) + "%",
                          done, total);
        };
      run.evaluation = evaluate(map, data.test, e);
      if (config.svd) {
        stage("svd");
        const TactileSvd svd = tactile_svd(*map, config.svd_config);
        run.svd_uncentred = svd.uncentred;
        run.svd_centred = svd.centred;
        run.svd_standardized = svd.standardized;
      }
      run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count();
      res.runs.push_back(std::move(run));
      ++done;
    }
  res.aggregates = aggregate_runs(res.runs);
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace hapticloc
