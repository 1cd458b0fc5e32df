#include "hapticloc/eval/insertion_task.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>

#include "hapticloc/core/error.hpp"
#include "hapticloc/eval/tempered_model.hpp"
#include "hapticloc/models/model_registry.hpp"

namespace hapticloc {

namespace {
// Stream ids of a task's seeds (derive_seed(seed, stream, trial)).
constexpr std::uint64_t kStreamPlacement = 0x7441534b01ULL;
constexpr std::uint64_t kStreamFilter = 0x7441534b02ULL;
constexpr std::uint64_t kStreamSwipe = 0x7441534b03ULL;
constexpr std::uint64_t kStreamCalibration = 0x7441534b04ULL;

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

Box2 box_around(Point2 c, double h) { return {c.x - h, c.y - h, c.x + h, c.y + h}; }

// The filter's state at the act (or, for a trial that never acted, at its end).
void record_state(TrialAct& a, int swipes, std::size_t steps, double seconds, const Estimate& est, Point2 truth) {
  a.swipes = swipes;
  a.steps = steps;
  a.seconds = seconds;
  a.estimate = est.mean;
  a.truth = truth;
  a.error = norm(est.mean - truth);
  a.trace = est.trace();
  a.ess = est.ess;
  a.mahalanobis2 = ellipse_mahalanobis2(est, truth);
  a.inside95 = a.mahalanobis2 <= kChi2_2_95;
}
}  // namespace

double ellipse_mahalanobis2(const Estimate& e, Point2 truth) {
  const double dx = truth.x - e.mean.x, dy = truth.y - e.mean.y;
  const double det = e.cov_xx * e.cov_yy - e.cov_xy * e.cov_xy;
  if (!(det > 0)) return (dx == 0 && dy == 0) ? 0.0 : std::numeric_limits<double>::infinity();
  return (e.cov_yy * dx * dx - 2 * e.cov_xy * dx * dy + e.cov_xx * dy * dy) / det;
}

FilterConfig task_filter_defaults() {
  FilterConfig f;
  f.particles = 3000;
  return f;
}

std::vector<std::string> task_names() { return {"thumb-in-bump", "grommet"}; }

TaskSpec task_by_name(const std::string& name) {
  if (name == "thumb-in-bump") return {name, "bump", 0.35};
  if (name == "grommet") return {name, "grommet", 0.2};
  throw ConfigError("unknown task '" + name + "' (valid: thumb-in-bump, grommet)");
}

double stopping_threshold(double tolerance, double confidence) {
  if (!(tolerance > 0) || !std::isfinite(tolerance)) throw ConfigError("task: the tolerance must be a positive length");
  if (!(confidence > 0 && confidence < 1)) throw ConfigError("task: the act confidence must lie in (0, 1)");
  return tolerance * tolerance / -std::log1p(-confidence);
}

const char* outcome_name(TrialOutcome o) {
  switch (o) {
    case TrialOutcome::kSuccess: return "success";
    case TrialOutcome::kConfidentWrong: return "confident_wrong";
    case TrialOutcome::kOutOfSwipes: return "out_of_swipes";
  }
  return "?";
}

std::pair<double, double> wilson95(std::size_t successes, std::size_t n) {
  if (n == 0) return {0.0, 1.0};
  const double z = 1.959963984540054, nn = static_cast<double>(n), p = static_cast<double>(successes) / nn;
  const double d = 1 + z * z / nn;
  const double c = (p + z * z / (2 * nn)) / d;
  const double h = z / d * std::sqrt(p * (1 - p) / nn + z * z / (4 * nn * nn));
  return {std::max(0.0, c - h), std::min(1.0, c + h)};
}

TaskGeometry task_geometry(const HapticMap& map, double prior_half_width, double margin) {
  const MaterialInfo& m = map.meta();
  if (!m.feature_center || !m.feature_radius)
    throw ConfigError("task: the map's sidecar (" + map.source() + ") gives no feature_center/feature_radius");
  if (!m.hand || m.hand->sensor_offsets.empty())
    throw ConfigError("task: the map's sidecar (" + map.source() + ") gives no hand sensor offsets");
  if (std::abs(m.swipe_direction.x - 1.0) > 1e-9 || std::abs(m.swipe_direction.y) > 1e-9)
    throw ConfigError("task: swipes along +x of the material frame only (the map's swipe_direction differs)");
  const Point2 c = *m.feature_center;
  const double r = *m.feature_radius;
  // How far from the centre a fingertip still touches the feature: the on-feature disc (radius +
  // contact patch) where the sidecar gives one, else the radius.
  double reach = r;
  for (const auto& d : m.on_feature.discs) reach = std::max(reach, norm(d.center - c) + d.radius);
  double ymin = 1e300, ymax = -1e300, xmax = 0;
  for (const auto& [name, o] : m.hand->sensor_offsets) {
    ymin = std::min(ymin, o.y);
    ymax = std::max(ymax, o.y);
    xmax = std::max(xmax, std::abs(o.x));
  }
  TaskGeometry g;
  g.center = c;
  g.band_lo = c.y - ymax - r;
  g.band_hi = c.y - ymin + r;
  // Start so that no placement puts a fingertip on the feature yet; end so that every placement has
  // carried the fingers past its centre and far edge.
  g.start = {c.x - prior_half_width - reach - xmax - margin, 0.5 * (g.band_lo + g.band_hi)};
  g.length = 2 * (prior_half_width + reach + xmax + margin);
  g.on_feature = m.on_feature;
  if (g.on_feature.empty()) g.on_feature.discs.push_back({c, reach});
  for (const auto& [name, o] : m.hand->sensor_offsets) g.sensor_offsets.push_back(o);
  g.z_off = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(map.channels().size()));
  std::size_t n = 0;
  for (std::size_t i = 0; i < map.size(); ++i)
    if (g.off_feature({map.states()(static_cast<Eigen::Index>(i), 0), map.states()(static_cast<Eigen::Index>(i), 1)})) {
      g.z_off += map.measurements().row(static_cast<Eigen::Index>(i)).transpose();
      ++n;
    }
  if (n == 0) throw ConfigError("task: no training row of " + map.source() + " is off the feature");
  g.z_off /= static_cast<double>(n);
  return g;
}

bool TaskGeometry::off_feature(Point2 x) const {
  for (const auto& o : sensor_offsets)
    if (on_feature.contains(x + o)) return false;
  return true;
}

TrialResult run_trial(const MeasurementModelPtr& model, const TaskGeometry& g, const sim::SwipeSimulator& world,
                      const TaskConfig& cfg, std::size_t index) {
  TrialResult res;
  res.index = index;
  const std::size_t nthr = cfg.thresholds.size();
  res.acts.assign(nthr, TrialAct{});
  const double h = cfg.prior_half_width;
  Rng placement(sim::derive_seed(cfg.seed, kStreamPlacement, index));
  std::uniform_real_distribution<double> u01(-h, h);
  // The feature sits at nominal + offset: in the material frame the thumb is at commanded - offset.
  res.offset.x = u01(placement);
  res.offset.y = u01(placement);

  FilterConfig fc = cfg.filter;
  fc.seed = sim::derive_seed(cfg.seed, kStreamFilter, index);
  fc.threads = 1;
  // What the robot knows: its hand, so "the thumb relative to the nominal material" = state + offset.
  ParticleFilter pf(model, box_around(g.start, h), fc);
  const auto& proto = world.config().protocol;
  const double dt = world.sample_period();
  const int samples = std::max(2, static_cast<int>(std::ceil(g.length / proto.sample_spacing)) + 1);
  double line = 0.0;  // commanded lateral offset of this swipe's line from the nominal start
  double t0 = 0.0;
  std::size_t steps = 0, fired = 0;
  Point2 prev_state;
  bool first = true;
  Estimate est;
  Point2 truth;
  double t_first = 0.0, t_now = 0.0;
  std::vector<LogRow> rows;
  std::vector<Point2> truths;
  std::vector<double> swept;  // lines swept so far
  SensorBias bias(g.z_off);
  if (cfg.compensate == Compensation::kRezero) {
    // The paper's calibration before a run: the hand still, off the feature, for a short sample.
    Rng cal(sim::derive_seed(cfg.seed, kStreamCalibration, index));
    sim::SwipeRequest req;
    req.start = g.start - res.offset;
    req.samples = std::max(1, cfg.rezero_samples);
    MeasurementMatrix sample(req.samples, static_cast<Eigen::Index>(world.channels().size()));
    const std::array<double, sim::kFingers> squeeze{world.drift().squeeze, world.drift().squeeze};
    Eigen::VectorXd z(static_cast<Eigen::Index>(world.channels().size()));
    for (int k = 0; k < req.samples; ++k) {
      world.measure(req.start, 0.0, squeeze, {0, 0}, &cal, z.data(), nullptr);
      sample.row(k) = z.transpose();
    }
    bias.rezero(sample);
  }
  for (int s = 0; s < cfg.max_swipes && fired < nthr; ++s) {
    Rng rng(sim::derive_seed(cfg.seed, kStreamSwipe, index, static_cast<std::uint64_t>(s)));
    sim::SwipeRequest req;
    req.start = Point2{g.start.x, g.start.y + line} - res.offset;
    req.scan = 0;
    req.swipe = s;
    req.t0 = t0;
    req.samples = samples;
    auto gen = world.swipe(req, rng);
    rows.clear();
    truths.clear();
    LogRow row;
    sim::SampleTruth st;
    while (gen.next(row, &st)) {
      rows.push_back(row);
      truths.push_back(st.material_position);
    }
    if (cfg.shuffle_measurements)  // the baseline: the same measurements, out of order
      for (std::size_t i = rows.size(); i > 1; --i) {
        std::uniform_int_distribution<std::size_t> pick(0, i - 1);
        std::swap(rows[i - 1].z, rows[pick(rng)].z);
      }
    for (std::size_t i = 0; i < rows.size() && fired < nthr; ++i) {
      const Point2 state = *rows[i].state;
      Point2 u{0, 0};
      if (first) {
        t_first = rows[i].t;
        first = false;
      } else {
        u = state - prev_state;
        // Injection happens before the motion: over the prior as it stood at the previous row.
        pf.set_prior(box_around(prev_state + res.offset, h));
      }
      prev_state = state;
      if (cfg.compensate == Compensation::kOnline) {
        // Off-feature probability of the belief about to be updated (moved by u).
        const auto& lw = pf.log_weights();
        const double mx = lw.maxCoeff();
        double off = 0, all = 0;
        for (Eigen::Index p = 0; p < lw.size(); ++p) {
          const double w = std::exp(lw(p) - mx);
          all += w;
          if (g.off_feature(Point2{pf.particles()(p, 0), pf.particles()(p, 1)} + u)) off += w;
        }
        bias.update(rows[i].z, all > 0 ? off / all : 0.0);
      }
      est = pf.step(u, cfg.compensate == Compensation::kNone ? rows[i].z : bias.apply(rows[i].z));
      ++steps;
      truth = truths[i];
      t_now = rows[i].t;
      for (std::size_t k = 0; k < nthr; ++k) {
        TrialAct& a = res.acts[k];
        if (a.acted || !(est.trace() < cfg.thresholds[k]) ||
            est.ess < cfg.min_ess_fraction * static_cast<double>(cfg.filter.particles))
          continue;
        a.acted = true;
        record_state(a, s + 1, steps, t_now - t_first, est, truth);
        a.outcome = a.error < cfg.task.tolerance ? TrialOutcome::kSuccess : TrialOutcome::kConfidentWrong;
        ++fired;
      }
    }
    if (fired == nthr) break;
    // Next line: the lateral shift that puts the most posterior mass on thumb lines whose fingertips
    // cross the feature (band shrunk by the margin, so a line does not merely graze it). The 13 %
    // injection refills the particle set uniformly once the fingers are past the feature, so the
    // posterior alone forgets that a swept band was empty: mass on lines already swept counts a
    // quarter (the feature may still be there if the filter failed to settle on it).
    swept.push_back(line);
    const auto& lw = pf.log_weights();
    const double mx = lw.maxCoeff();
    const double lo = g.band_lo + cfg.margin, hi = g.band_hi - cfg.margin;
    std::vector<double> ys, ws;
    for (Eigen::Index p = 0; p < lw.size(); ++p) {
      const double y = pf.particles()(p, 1) - line;  // the particle's thumb y on the nominal line
      bool covered = false;
      for (double l : swept) covered = covered || (y + l >= lo && y + l <= hi);
      ys.push_back(y);
      ws.push_back(std::exp(lw(p) - mx) * (covered ? 0.25 : 1.0));
    }
    double best = -1, best_line = line;
    for (int k = -40; k <= 40; ++k) {
      const double cand = 0.05 * k;
      double mass = 0;
      for (std::size_t p = 0; p < ys.size(); ++p)
        if (ys[p] + cand >= lo && ys[p] + cand <= hi) mass += ws[p];
      if (mass > best * (1 + 1e-9) || (mass >= best * (1 - 1e-9) && std::abs(cand) < std::abs(best_line))) {
        best = mass;
        best_line = cand;
      }
    }
    line = best_line;
    t0 = t_now + proto.return_time + dt;
  }
  for (auto& a : res.acts)
    if (!a.acted) {
      a.outcome = TrialOutcome::kOutOfSwipes;
      record_state(a, cfg.max_swipes, steps, t_now - t_first, est, truth);
    }
  return res;
}

std::vector<TaskSummary> summarize_trials(const std::vector<TrialResult>& trials, const TaskConfig& cfg) {
  std::vector<TaskSummary> out;
  for (std::size_t k = 0; k < cfg.thresholds.size(); ++k) {
    TaskSummary s;
    s.threshold = cfg.thresholds[k];
    s.trials = trials.size();
    std::vector<double> swipes, steps, secs, errs;
    std::size_t inside = 0;
    for (const auto& t : trials) {
      const TrialAct& a = t.acts.at(k);
      swipes.push_back(a.swipes);
      if (a.outcome == TrialOutcome::kSuccess) ++s.successes;
      if (a.outcome == TrialOutcome::kConfidentWrong) ++s.confident_wrong;
      if (a.outcome == TrialOutcome::kOutOfSwipes) ++s.out_of_swipes;
      if (!a.acted) continue;
      ++s.acted;
      inside += a.inside95;
      steps.push_back(static_cast<double>(a.steps));
      secs.push_back(a.seconds);
      errs.push_back(a.error);
    }
    s.success_rate = s.trials ? static_cast<double>(s.successes) / static_cast<double>(s.trials) : 0.0;
    std::tie(s.ci95_lo, s.ci95_hi) = wilson95(s.successes, s.trials);
    s.swipes_median = quantile(swipes, 0.5);
    s.swipes_p90 = quantile(swipes, 0.9);
    s.steps_median = quantile(steps, 0.5);
    s.steps_p90 = quantile(steps, 0.9);
    s.seconds_median = quantile(secs, 0.5);
    s.seconds_p90 = quantile(secs, 0.9);
    s.error_median = quantile(errs, 0.5);
    s.error_p90 = quantile(errs, 0.9);
    s.coverage95 = s.acted ? static_cast<double>(inside) / static_cast<double>(s.acted)
                           : std::numeric_limits<double>::quiet_NaN();
    out.push_back(s);
  }
  return out;
}

TaskResult run_trials(const std::shared_ptr<const HapticMap>& map, const sim::SwipeSimulator& world, TaskConfig cfg) {
  if (cfg.trials == 0) throw ConfigError("task: at least one trial");
  if (cfg.max_swipes < 1) throw ConfigError("task: at least one swipe per trial");
  if (!(cfg.prior_half_width > 0) || !std::isfinite(cfg.prior_half_width))
    throw ConfigError("task: the prior half-width must be a positive number of inches");
  if (cfg.thresholds.empty()) cfg.thresholds.push_back(stopping_threshold(cfg.task.tolerance, cfg.act_confidence));
  for (double t : cfg.thresholds)
    if (!(t > 0) || !std::isfinite(t)) throw ConfigError("task: a stopping threshold must be a positive trace (in^2)");
  if (world.channels() != map->channels())
    throw ConfigError("task: the simulated hand's channels do not match the map's");
  const auto t0 = std::chrono::steady_clock::now();
  const TaskGeometry g = task_geometry(*map, cfg.prior_half_width, cfg.margin);
  if (!(cfg.likelihood_power > 0 && cfg.likelihood_power <= 1))
    throw ConfigError("task: the likelihood power must lie in (0, 1]");
  MeasurementModelPtr model = make_model(cfg.model, map, cfg.model_config);
  if (cfg.likelihood_power < 1) model = std::make_shared<TemperedModel>(model, cfg.likelihood_power);
  TaskResult res;
  res.trials.resize(cfg.trials);
  std::atomic<std::size_t> next{0}, done{0}, ok{0};
  std::mutex m;
  std::exception_ptr failure;
  auto worker = [&] {
    for (std::size_t i; (i = next++) < cfg.trials;) {
      try {
        res.trials[i] = run_trial(model, g, world, cfg, i);
        if (res.trials[i].acts[0].outcome == TrialOutcome::kSuccess) ++ok;
      } catch (...) {
        std::lock_guard lock(m);
        if (!failure) failure = std::current_exception();
      }
      const std::size_t d = ++done;
      if (cfg.progress) {
        std::lock_guard lock(m);
        cfg.progress(d, cfg.trials, ok.load());
      }
    }
  };
  std::size_t threads = cfg.jobs ? cfg.jobs : std::max(1u, std::thread::hardware_concurrency());
  threads = std::min(threads, cfg.trials);
  std::vector<std::thread> pool;
  for (std::size_t i = 1; i < threads; ++i) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  res.summaries = summarize_trials(res.trials, cfg);
  res.config = std::move(cfg);
  res.config.progress = nullptr;
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace hapticloc
