#include "hapticloc/eval/evaluation.hpp"

#include <atomic>
#include <chrono>
#include <limits>
#include <mutex>
#include <thread>

#include "hapticloc/core/error.hpp"
#include "hapticloc/core/limits.hpp"
#include "hapticloc/io/sidecar.hpp"

namespace hapticloc {

std::size_t min_swipes_for(std::size_t test_swipes) { return std::max<std::size_t>(1, test_swipes / 2); }

namespace {
// Mean of a field over the bins in [lo, hi] that enough swipes reached (as summarize() does).
template <class F>
double range_mean(const std::vector<CurveBin>& bins, double lo, double hi, std::size_t min_swipes, F field) {
  double s = 0;
  std::size_t n = 0;
  for (const auto& b : bins)
    if (b.swipes >= min_swipes && b.position >= lo && b.position <= hi) {
      s += field(b);
      ++n;
    }
  return n ? s / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN();
}
}  // namespace

std::map<std::string, double> summary_figures(const Evaluation& ev, const ModelEvaluation& m) {
  const auto& s = m.summary;
  const double r = ev.feature_radius, eps = 1e-9;
  const std::size_t ms = min_swipes_for(ev.test_swipes);
  auto prior = [](const CurveBin& b) { return b.mean_prior_error; };
  return {
      {"min_mean_error", s.min_mean_error},
      {"min_at", s.min_at},
      {"window_mean_error", s.window_mean_error},
      {"window_mean_variance", s.window_mean_variance},
      {"final_mean_error", s.final_mean_error},
      {"prior_mean_error", s.prior_mean_error},
      {"pre_contact_mean_error", s.pre_contact_mean_error},
      {"pre_contact_mean_variance", s.pre_contact_mean_variance},
      {"post_contact_mean_error", s.post_contact_mean_error},
      // Same bin sets as summarize(): pos < -r (strictly) and |pos| <= r.
      {"pre_contact_prior_error", range_mean(m.curve, -1e300, -r - eps, ms, prior)},
      {"window_prior_error", range_mean(m.curve, -r - eps, r + eps, ms, prior)},
      {"filter_s", m.wall_s},
      {"updates_per_s", m.wall_s > 0 ? static_cast<double>(m.steps) / m.wall_s
                                     : std::numeric_limits<double>::quiet_NaN()},
  };
}

std::vector<std::pair<std::size_t, std::size_t>> swipe_ranges(const Corpus& c) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (i == 0 || c.swipe[i] != c.swipe[i - 1] || c.scan[i] != c.scan[i - 1]) out.push_back({i, i});
    out.back().second = i + 1;
  }
  return out;
}

namespace {

struct SwipeResult {
  SwipeCurve curve;
  double seconds = 0;
  std::size_t steps = 0, skipped = 0, underflows = 0;
  explicit SwipeResult(double w) : curve(w) {}
};

SwipeResult run_swipe(const MeasurementModelPtr& model, const HapticMap& map, const Corpus& test,
                      std::pair<std::size_t, std::size_t> range, const EvaluationConfig& cfg, Point2 center, Point2 dir) {
  SwipeResult r(cfg.bin_width);
  Localizer loc(model, map.bounds(), cfg.localizer);
  const Point2 prior_mean = map.bounds().center();
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t i = range.first; i < range.second; ++i) {
    const LogRow row = test.row(i);
    const auto out = loc.process(row);
    const Point2 truth = *row.state;
    r.curve.add(static_cast<long>(range.first), position_along_swipe(truth, center, dir),
                norm(out.estimate.mean - truth), out.estimate.trace(), norm(prior_mean - truth));
    ++r.steps;
    r.underflows += out.estimate.recovered;
  }
  r.skipped = loc.skipped_rows();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace

Evaluation evaluate(const std::shared_ptr<const HapticMap>& map, const Corpus& test, const EvaluationConfig& cfg) {
  if (!test.has_state())
    throw InputError(test.source, 0, "x", "evaluation needs ground-truth state columns 'x' and 'y' in the log");
  if (test.channels != map->channels()) {
    // Logs are read against the map's layout; a corpus built elsewhere must match it exactly.
    throw InputError(test.source, 0, "", "the log's channels do not match the map's (" +
                                             std::to_string(test.channels.size()) + " vs " +
                                             std::to_string(map->channels().size()) + ")");
  }
  const MaterialInfo ts = material_info(test.sidecar);
  const MaterialInfo& ms = map->meta();
  Evaluation ev;
  const auto center = ts.feature_center ? ts.feature_center : ms.feature_center;
  const auto radius = ts.feature_radius ? ts.feature_radius : ms.feature_radius;
  if (!center || !radius)
    throw ConfigError("evaluation needs the feature centre and radius: give 'feature_center' and 'feature_radius' in "
                      "the sidecar of " + test.source + " or of the training corpus");
  ev.feature = !ts.feature.empty() ? ts.feature : ms.feature;
  ev.feature_center = *center;
  ev.feature_radius = *radius;
  ev.swipe_direction = ts.feature_center ? ts.swipe_direction : ms.swipe_direction;
  ev.seed = cfg.localizer.filter.seed;
  const auto ranges = swipe_ranges(test);
  ev.test_swipes = ranges.size();
  if (!(cfg.bin_width > 0) || !std::isfinite(cfg.bin_width))
    throw ConfigError("the curve bin width must be a positive number of inches");
  {
    // Bound the number of curve bins before any is made: positions span the test states.
    double lo = 0, hi = 0;
    for (Eigen::Index i = 0; i < test.state.rows(); ++i) {
      const double p = position_along_swipe({test.state(i, 0), test.state(i, 1)}, ev.feature_center, ev.swipe_direction);
      lo = i ? std::min(lo, p) : p;
      hi = i ? std::max(hi, p) : p;
    }
    if (!((hi - lo) / cfg.bin_width <= limits::kMaxCurveBins))
      throw ConfigError("a bin width of " + std::to_string(cfg.bin_width) + " in gives more than the limit of 1e6 bins over the " +
                        std::to_string(hi - lo) + " in the test states span along the swipe; use a wider bin");
  }

  std::vector<MeasurementModelPtr> models;
  for (const auto& name : cfg.models) models.push_back(make_model(name, map, cfg.model));

  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t jobs = models.size() * ranges.size();
  if (cfg.progress) cfg.progress(0, jobs);  // the models are built: say so before the first swipe ends
  std::vector<std::unique_ptr<SwipeResult>> results(jobs);
  std::atomic<std::size_t> next{0}, done{0};
  std::mutex progress_mutex;
  std::exception_ptr failure;
  auto worker = [&] {
    for (std::size_t j; (j = next++) < jobs;) {
      try {
        const std::size_t m = j / ranges.size(), s = j % ranges.size();
        results[j] = std::make_unique<SwipeResult>(
            run_swipe(models[m], *map, test, ranges[s], cfg, ev.feature_center, ev.swipe_direction));
      } catch (...) {
        std::lock_guard lock(progress_mutex);
        if (!failure) failure = std::current_exception();
      }
      const std::size_t d = ++done;
      if (cfg.progress) {
        std::lock_guard lock(progress_mutex);
        cfg.progress(d, jobs);
      }
    }
  };
  std::size_t threads = cfg.threads ? cfg.threads : std::max(1u, std::thread::hardware_concurrency());
  threads = std::min(threads, std::max<std::size_t>(1, jobs));
  std::vector<std::thread> pool;
  for (std::size_t i = 1; i < threads; ++i) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);

  const std::size_t min_swipes = min_swipes_for(ranges.size());
  for (std::size_t m = 0; m < models.size(); ++m) {
    ModelEvaluation me;
    me.model = cfg.models[m];
    SwipeCurve curve(cfg.bin_width);
    for (std::size_t s = 0; s < ranges.size(); ++s) {
      const auto& r = *results[m * ranges.size() + s];
      curve.merge(r.curve);
      me.wall_s += r.seconds;
      me.steps += r.steps;
      me.skipped_rows += r.skipped;
      me.underflow_steps += r.underflows;
    }
    me.curve = curve.bins();
    me.summary = summarize(me.curve, ev.feature_radius, min_swipes);
    ev.models.push_back(std::move(me));
  }
  ev.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return ev;
}

}  // namespace hapticloc
