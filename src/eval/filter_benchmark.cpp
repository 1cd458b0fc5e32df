#include "hapticloc/eval/filter_benchmark.hpp"

#include <algorithm>
#include <chrono>

#include "hapticloc/core/error.hpp"
#include "hapticloc/models/model_registry.hpp"

namespace hapticloc {

namespace {

// Rows per second of recording: consecutive rows of one swipe, over the time between them.
double sample_rate(const Corpus& log) {
  double span = 0.0;
  std::size_t intervals = 0;
  for (std::size_t i = 1; i < log.size(); ++i)
    if (log.scan[i] == log.scan[i - 1] && log.swipe[i] == log.swipe[i - 1] && log.t[i] > log.t[i - 1]) {
      span += log.t[i] - log.t[i - 1];
      ++intervals;
    }
  return span > 0.0 ? static_cast<double>(intervals) / span : 0.0;
}

FilterBenchRow time_filter(const MeasurementModelPtr& model, const HapticMap& map, const Corpus& log,
                           LocalizerOptions options, std::size_t particles, const FilterBenchConfig& cfg) {
  options.filter.particles = particles;
  FilterBenchRow row;
  row.model = model->name();
  row.particles = particles;
  row.threads = static_cast<std::size_t>(std::max(1, options.filter.threads));
  {
    Localizer loc(model, map.bounds(), options);
    const auto t0 = std::chrono::steady_clock::now();
    double elapsed = 0.0;
    for (std::size_t k = 0; k < cfg.steps; ++k) {
      loc.process(log.row(k % log.size()));
      ++row.steps;
      elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (row.steps >= 3 && elapsed > cfg.max_seconds) break;
    }
    row.seconds = elapsed;
  }
  // Further runs of the same steps while the budget allows: a 100-step run at 75 particles spans
  // 0.4-20 ms (the Eq. 9 models the most), so one run is one draw of the machine's noise (seen here:
  // up to 1.9x between runs of one measurement).
  std::vector<double> seconds{row.seconds};
  double spent = row.seconds;
  while (seconds.size() < std::max<std::size_t>(cfg.repeats, 1) && spent + row.seconds <= cfg.max_seconds) {
    Localizer loc(model, map.bounds(), options);
    const auto t0 = std::chrono::steady_clock::now();
    for (std::size_t k = 0; k < row.steps; ++k) loc.process(log.row(k % log.size()));
    seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    spent += seconds.back();
  }
  for (double t : seconds) row.run_updates_per_s.push_back(t > 0.0 ? static_cast<double>(row.steps) / t : 0.0);
  std::vector<double> sorted = seconds;
  std::sort(sorted.begin(), sorted.end());
  row.seconds = sorted[(sorted.size() - 1) / 2];  // the median run (the faster middle one of an even count)
  // Where the time goes: replay the same steps (same seed, so the same particle sets) and time the
  // model's log_likelihood alone on the set each step weighted (after a step the particles are the
  // predicted ones the model scored). Untimed otherwise; it doubles the measurement's run time.
  Localizer replay(model, map.bounds(), options);
  const auto ws = model->make_workspace();
  Eigen::VectorXd ll(static_cast<Eigen::Index>(particles));
  std::size_t replayed = 0;
  for (std::size_t k = 0; k < row.steps; ++k) {
    const LogRow r = log.row(k % log.size());
    if (replay.process(r).skipped) continue;
    const auto t1 = std::chrono::steady_clock::now();
    model->log_likelihood(replay.filter().particles(), r.z, ll, *ws);
    row.model_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    ++replayed;
  }
  if (replayed > 0)
    row.node_bytes_per_step = static_cast<double>(ws->nodes_evaluated) * model->node_bytes() / static_cast<double>(replayed);
  row.model_seconds = std::min(row.model_seconds, row.seconds);
  const double elapsed = row.seconds;
  row.updates_per_s = elapsed > 0.0 ? static_cast<double>(row.steps) / elapsed : 0.0;
  return row;
}

// One untimed step of a kWarmUpParticles filter over the model (FilterBenchRow::cold_step_seconds).
double warm_up(const MeasurementModelPtr& model, const HapticMap& map, const Corpus& log, LocalizerOptions options) {
  options.filter.particles = kWarmUpParticles;
  Localizer loc(model, map.bounds(), options);
  const LogRow row = log.row(0);
  const auto t0 = std::chrono::steady_clock::now();
  loc.process(row);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

FilterBenchResult bench_filter(std::shared_ptr<const HapticMap> map, const Corpus& log, const FilterBenchConfig& cfg,
                               const std::function<void(std::size_t, std::size_t)>& progress) {
  if (!map) throw ConfigError("bench: no map");
  if (log.size() == 0) throw ConfigError("bench: the log has no rows");
  if (cfg.models.empty()) throw ConfigError("bench: no model named");
  if (cfg.steps == 0) throw ConfigError("bench: steps must be > 0");
  for (std::size_t n : cfg.particles)
    if (n == 0) throw ConfigError("bench: particle counts must be > 0");
  FilterBenchResult out;
  out.log_rows_per_s = sample_rate(log);
  const std::size_t paths = cfg.exact_baseline ? 2 : 1;
  const std::size_t total = cfg.models.size() * cfg.particles.size() * paths;
  for (const auto& name : cfg.models) {
    ModelConfig exact = cfg.model;
    exact.state_grid = 0.0;
    const MeasurementModelPtr fast = make_model(name, map, cfg.model);
    const MeasurementModelPtr reference = cfg.exact_baseline ? make_model(name, map, exact) : nullptr;
    const double cold_fast = warm_up(fast, *map, log, cfg.localizer);
    const double cold_reference = reference ? warm_up(reference, *map, log, cfg.localizer) : 0.0;
    for (std::size_t n : cfg.particles) {
      out.rows.push_back(time_filter(fast, *map, log, cfg.localizer, n, cfg));
      out.rows.back().lattice = cfg.model.state_grid != 0.0;
      if (n == cfg.particles.front()) out.rows.back().cold_step_seconds = cold_fast;
      if (progress) progress(out.rows.size(), total);
      if (reference) {
        out.rows.push_back(time_filter(reference, *map, log, cfg.localizer, n, cfg));
        out.rows.back().lattice = false;
        if (n == cfg.particles.front()) out.rows.back().cold_step_seconds = cold_reference;
        if (progress) progress(out.rows.size(), total);
      }
    }
  }
  return out;
}

}  // namespace hapticloc
