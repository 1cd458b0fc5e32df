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
  const auto& t = m.step_summary;
  const double r = ev.feature_radius, eps = 1e-9, nan = std::numeric_limits<double>::quiet_NaN();
  const std::size_t ms = min_swipes_for(ev.test_swipes);
  auto prior = [](const CurveBin& b) { return b.mean_prior_error; };
  // Without a feature the step curve's last bin (that enough swipes reached) is the final error.
  double step_final = nan;
  for (const auto& b : m.step_curve)
    if (b.swipes >= ms) step_final = b.mean_error;
  const bool f = ev.has_feature;
  std::map<std::string, double> out{
      {"min_mean_error", f ? s.min_mean_error : nan},
      {"min_at", f ? s.min_at : nan},
      {"window_mean_error", f ? s.window_mean_error : nan},
      {"window_mean_variance", f ? s.window_mean_variance : nan},
      {"final_mean_error", f ? s.final_mean_error : step_final},
      {"prior_mean_error", f ? s.prior_mean_error : range_mean(m.step_curve, -1e300, 1e300, 0, prior)},
      {"pre_contact_mean_error", f ? s.pre_contact_mean_error : nan},
      {"pre_contact_mean_variance", f ? s.pre_contact_mean_variance : nan},
      {"post_contact_mean_error", f ? s.post_contact_mean_error : nan},
      // Same bin sets as summarize(): pos < -r (strictly) and |pos| <= r.
      {"pre_contact_prior_error", f ? range_mean(m.curve, -1e300, -r - eps, ms, prior) : nan},
      {"window_prior_error", f ? range_mean(m.curve, -r - eps, r + eps, ms, prior) : nan},
      {"filter_s", m.wall_s},
      {"updates_per_s", m.wall_s > 0 ? static_cast<double>(m.steps) / m.wall_s : nan},
      {"swipe_final_mean_error", t.swipe_final_mean_error},
      {"error_after_steps", t.error_after_steps},
      {"converged_fraction", t.converged_fraction},
      {"mean_steps_to_converge", t.mean_steps_to_converge},
      {"mean_distance_to_converge", t.mean_distance_to_converge},
      {"step_mean_error", t.step_mean_error},
      {"step_mean_variance", t.step_mean_variance},
  };
  return out;
}

StepSummary summarize_steps(const std::vector<SwipeSteps>& swipes, const std::vector<CurveBin>& step_curve,
                            std::size_t after_steps, double threshold) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  StepSummary t;
  double fin = 0, after = 0, conv_steps = 0, conv_dist = 0;
  std::size_t n = 0, n_after = 0, n_conv = 0;
  for (const auto& sw : swipes) {
    if (sw.error.empty()) continue;
    ++n;
    fin += sw.error.back();
    if (after_steps >= 1 && sw.error.size() >= after_steps) after += sw.error[after_steps - 1], ++n_after;
    // Converged from step j on: every error from j to the end is below the threshold.
    std::size_t j = sw.error.size();
    while (j > 0 && sw.error[j - 1] < threshold) --j;
    if (j < sw.error.size()) {
      ++n_conv;
      conv_steps += static_cast<double>(j + 1);
      conv_dist += sw.distance[j];
    }
  }
  t.swipe_final_mean_error = n ? fin / static_cast<double>(n) : nan;
  t.error_after_steps = n_after ? after / static_cast<double>(n_after) : nan;
  t.swipes_with_n_steps = n_after;
  t.converged_fraction = n ? static_cast<double>(n_conv) / static_cast<double>(n) : nan;
  t.mean_steps_to_converge = n_conv ? conv_steps / static_cast<double>(n_conv) : nan;
  t.mean_distance_to_converge = n_conv ? conv_dist / static_cast<double>(n_conv) : nan;
  const std::size_t ms = min_swipes_for(swipes.size());
  t.step_mean_error = range_mean(step_curve, -1e300, 1e300, ms, [](const CurveBin& b) { return b.mean_error; });
  t.step_mean_variance = range_mean(step_curve, -1e300, 1e300, ms, [](const CurveBin& b) { return b.mean_variance; });
  return t;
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
  SwipeCurve curve, step_curve, distance_curve;
  SwipeSteps steps_seen;
  double seconds = 0;
  std::size_t steps = 0, skipped = 0, underflows = 0;
  explicit SwipeResult(double w) : curve(w), step_curve(1.0), distance_curve(w) {}
};

SwipeResult run_swipe(const MeasurementModelPtr& model, const HapticMap& map, const Corpus& test,
                      std::pair<std::size_t, std::size_t> range, const EvaluationConfig& cfg, bool feature,
                      Point2 center, Point2 dir) {
  SwipeResult r(cfg.bin_width);
  Localizer loc(model, map.bounds(), cfg.localizer);
  const Point2 prior_mean = map.bounds().center();
  const auto key = static_cast<long>(range.first);
  double travelled = 0;  // hand path length since the swipe's start: what the robot knows without ground truth
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t i = range.first; i < range.second; ++i) {
    const LogRow row = test.row(i);
    const auto out = loc.process(row);
    const Point2 truth = *row.state;
    if (i > range.first) travelled += norm(Point2{test.hand(i, 0) - test.hand(i - 1, 0), test.hand(i, 1) - test.hand(i - 1, 1)});
    const double err = norm(out.estimate.mean - truth), var = out.estimate.trace(), prior = norm(prior_mean - truth);
    if (feature) r.curve.add(key, position_along_swipe(truth, center, dir), err, var, prior);
    r.step_curve.add(key, static_cast<double>(i - range.first + 1), err, var, prior);
    r.distance_curve.add(key, travelled, err, var, prior);
    r.steps_seen.error.push_back(std::isfinite(err) ? err : std::numeric_limits<double>::infinity());
    r.steps_seen.distance.push_back(travelled);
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
  // No feature (a skin, a surface): the step and distance figures only (docs/evaluation.md).
  ev.has_feature = center && radius;
  ev.feature = !ts.feature.empty() ? ts.feature : ms.feature;
  if (ev.has_feature) {
    ev.feature_center = *center;
    ev.feature_radius = *radius;
  }
  ev.swipe_direction = ts.feature_center ? ts.swipe_direction : ms.swipe_direction;
  ev.seed = cfg.localizer.filter.seed;
  ev.after_steps = cfg.after_steps;
  ev.converge_threshold = cfg.converge_threshold;
  const auto ranges = swipe_ranges(test);
  ev.test_swipes = ranges.size();
  if (!(cfg.bin_width > 0) || !std::isfinite(cfg.bin_width))
    throw ConfigError("the curve bin width must be a positive number of inches");
  if (!(cfg.converge_threshold > 0) || !std::isfinite(cfg.converge_threshold))
    throw ConfigError("the convergence threshold must be a positive length");
  {
    // Bound the number of curve bins before any is made: positions span the test states, distances
    // the longest swipe's hand path, steps the longest swipe.
    double lo = 0, hi = 0, longest = 0;
    std::size_t most_steps = 0;
    for (Eigen::Index i = 0; ev.has_feature && i < test.state.rows(); ++i) {
      const double p = position_along_swipe({test.state(i, 0), test.state(i, 1)}, ev.feature_center, ev.swipe_direction);
      lo = i ? std::min(lo, p) : p;
      hi = i ? std::max(hi, p) : p;
    }
    for (const auto& [b, e] : ranges) {
      double d = 0;
      for (std::size_t i = b + 1; i < e; ++i)
        d += norm(Point2{test.hand(i, 0) - test.hand(i - 1, 0), test.hand(i, 1) - test.hand(i - 1, 1)});
      longest = std::max(longest, d);
      most_steps = std::max(most_steps, e - b);
    }
    if (!((hi - lo) / cfg.bin_width <= limits::kMaxCurveBins) || !(longest / cfg.bin_width <= limits::kMaxCurveBins))
      throw ConfigError("a bin width of " + std::to_string(cfg.bin_width) + " in gives more than the limit of 1e6 bins over the " +
                        std::to_string(std::max(hi - lo, longest)) + " in the test swipes span; use a wider bin");
    (void)most_steps;  // one bin per step: bounded by the log's rows, which are in memory already
  }

  std::vector<MeasurementModelPtr> models;
  std::vector<EvaluationConfig> per;  // each model's own configuration
  for (const auto& name : cfg.models) {
    EvaluationConfig c = cfg;
    if (auto it = cfg.per_model.find(name); it != cfg.per_model.end()) c.model = it->second.first, c.localizer = it->second.second;
    models.push_back(make_model(name, map, c.model));
    per.push_back(std::move(c));
  }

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
            run_swipe(models[m], *map, test, ranges[s], per[m], ev.has_feature, ev.feature_center, ev.swipe_direction));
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
    SwipeCurve curve(cfg.bin_width), step_curve(1.0), distance_curve(cfg.bin_width);
    std::vector<SwipeSteps> swipes;
    for (std::size_t s = 0; s < ranges.size(); ++s) {
      const auto& r = *results[m * ranges.size() + s];
      curve.merge(r.curve);
      step_curve.merge(r.step_curve);
      distance_curve.merge(r.distance_curve);
      swipes.push_back(r.steps_seen);
      me.wall_s += r.seconds;
      me.steps += r.steps;
      me.skipped_rows += r.skipped;
      me.underflow_steps += r.underflows;
    }
    me.curve = curve.bins();
    me.step_curve = step_curve.bins();
    me.distance_curve = distance_curve.bins();
    me.summary = summarize(me.curve, ev.feature_radius, min_swipes);
    me.step_summary = summarize_steps(swipes, me.step_curve, cfg.after_steps, cfg.converge_threshold);
    ev.models.push_back(std::move(me));
  }
  ev.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return ev;
}

}  // namespace hapticloc
