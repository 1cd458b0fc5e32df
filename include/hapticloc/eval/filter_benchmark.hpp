#pragma once
// Throughput of the whole filter update (resample, inject, predict, Eq. 2 weighting, estimate) over a
// real or simulated log, per model and particle count, on the state lattice and on the exact path
// (the baseline, measured in the same run), plus the log's own sample rate: updates/s over rows/s is
// the real-time factor. Each row also says how much of the step was the measurement model's
// log_likelihood (timed alone on the same particle sets in a replay; the rest is the filter's own work).
// Each model is warmed by one untimed step before its first measurement, as the NumPy baseline's
// models are by its agreement check: the first call after a model is built pays for its memory
// coming into cache once per process, which 100 timed steps would otherwise count. The library side of
// `hapticloc bench`; eval/bench_matrix.hpp runs it over a matrix of corpora; Google Benchmark
// (bench/) covers single model calls.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "hapticloc/filter/localizer.hpp"
#include "hapticloc/io/corpus.hpp"
#include "hapticloc/map/haptic_map.hpp"
#include "hapticloc/models/model_config.hpp"

namespace hapticloc {

struct FilterBenchConfig {
  std::vector<std::string> models{"proprio+tactile-gmm-onoff"};
  std::vector<std::size_t> particles{75, 1000, 100000};
  std::size_t steps = 300;         ///< filter updates per (model, particles, path), rows cycled
  double max_seconds = 5.0;        ///< per measurement: stop early (>= 3 steps) once this is spent
  /// Timed runs per measurement: the first run's steps again from the same seed (the same particle
  /// sets), as long as another run fits in max_seconds; updates_per_s is the median run's.
  std::size_t repeats = 1;
  bool exact_baseline = true;      ///< also time state_grid = 0 (the reference path)
  LocalizerOptions localizer;      ///< particles is overridden per row of the table
  ModelConfig model;
};

struct FilterBenchRow {
  std::string model;
  std::size_t particles = 0;
  bool lattice = true;             ///< false: the exact baseline (state_grid = 0)
  std::size_t threads = 1;         ///< FilterConfig::threads of the run (localizer.filter.threads)
  std::size_t steps = 0;
  double seconds = 0.0;            ///< wall time of the steps (the median run's)
  std::vector<double> run_updates_per_s;  ///< each timed run's updates/s, in run order (FilterBenchConfig::repeats)
  double model_seconds = 0.0;      ///< the model's log_likelihood alone on the same particle sets (<= seconds)
  /// Precomputed model data the lattice nodes of a step read (MeasurementModel::node_bytes times the
  /// nodes evaluated, mean over the replayed steps); 0 where the model has none.
  double node_bytes_per_step = 0.0;
  double updates_per_s = 0.0;
  /// The untimed warm-up before a model's first measurement: one step of a kWarmUpParticles
  /// filter on the log's first row, the first call after the model is built (its memory still
  /// cold). Set on that first row of each model and path, 0 on the others.
  double cold_step_seconds = 0.0;
};

/// Particles of the warm-up step (FilterBenchRow::cold_step_seconds).
inline constexpr std::size_t kWarmUpParticles = 75;

struct FilterBenchResult {
  std::vector<FilterBenchRow> rows;
  double log_rows_per_s = 0.0;     ///< the log's sample rate: rows over the time they span within swipes
};

/// Throws ConfigError on an empty log, no models or a zero particle count. `progress(done, total)`
/// is called after each measurement.
FilterBenchResult bench_filter(std::shared_ptr<const HapticMap> map, const Corpus& log, const FilterBenchConfig& config,
                               const std::function<void(std::size_t, std::size_t)>& progress = {});

}  // namespace hapticloc
