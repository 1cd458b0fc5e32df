// The insertion tasks (Section IV-B) on a small simulated training day (2 scans): the stopping rule,
// the success criterion, independence from the job count, and that the filter's success rate is far
// above the same filter fed the same measurements in random order. Few trials, 75 particles.
#include "hapticloc/eval/insertion_task.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "hapticloc/core/error.hpp"
#include "hapticloc/eval/task_report.hpp"
#include "hapticloc/models/model_registry.hpp"

namespace hapticloc {
namespace {

struct Day {
  std::unique_ptr<sim::SwipeSimulator> world;
  std::shared_ptr<const HapticMap> map;
};

const Day& bump_day() {
  static const Day day = [] {
    sim::SimConfig sc;
    sc.feature = "bump";
    sc.protocol.train_scans = 2;
    Day d;
    d.world = std::make_unique<sim::SwipeSimulator>(sc, 3);
    d.map = HapticMap::build(d.world->training_corpus());
    return d;
  }();
  return day;
}

TaskConfig bump_config(std::size_t trials) {
  TaskConfig c;
  c.task = task_by_name("thumb-in-bump");
  c.trials = trials;
  c.seed = 5;
  c.jobs = 2;
  c.filter.particles = 600;  // quick; the task's 3000 are for the figures
  return c;
}

TEST(InsertionTask, Names) {
  EXPECT_EQ(task_by_name("thumb-in-bump").tolerance, 0.35);
  EXPECT_EQ(task_by_name("grommet").tolerance, 0.2);
  EXPECT_EQ(task_by_name("grommet").feature, "grommet");
  EXPECT_THROW(task_by_name("peg"), ConfigError);
}

TEST(InsertionTask, WilsonInterval) {
  // Reference values (Wilson 1927; e.g. statsmodels proportion_confint(method="wilson")).
  auto [lo, hi] = wilson95(95, 100);
  EXPECT_NEAR(lo, 0.8882, 1e-4);
  EXPECT_NEAR(hi, 0.9785, 1e-4);
  std::tie(lo, hi) = wilson95(0, 10);
  EXPECT_NEAR(lo, 0.0, 1e-12);
  EXPECT_NEAR(hi, 0.2775, 1e-4);
  std::tie(lo, hi) = wilson95(10, 10);
  EXPECT_NEAR(lo, 0.7225, 1e-4);
  EXPECT_NEAR(hi, 1.0, 1e-12);
}

TEST(InsertionTask, MahalanobisOfTheEllipse) {
  Estimate e;
  e.mean = {1.0, 2.0};
  e.cov_xx = 0.04;
  e.cov_yy = 0.01;
  EXPECT_NEAR(ellipse_mahalanobis2(e, {1.2, 2.0}), 1.0, 1e-12);  // one sigma along x
  EXPECT_NEAR(ellipse_mahalanobis2(e, {1.0, 2.3}), 9.0, 1e-12);  // three sigmas along y
  e.cov_xy = 0.01;  // correlated: (dx, dy) = (0.1, 0.1), Sigma^-1 = [0.01 -0.01; -0.01 0.04] / 3e-4
  EXPECT_NEAR(ellipse_mahalanobis2(e, {1.1, 2.1}), (0.01 * 0.01 - 2 * 0.01 * 0.01 + 0.04 * 0.01) / 3e-4, 1e-9);
  Estimate point;  // a collapsed covariance: 0 at its mean, infinite elsewhere
  point.mean = {1, 1};
  EXPECT_EQ(ellipse_mahalanobis2(point, {1, 1}), 0.0);
  EXPECT_TRUE(std::isinf(ellipse_mahalanobis2(point, {1, 1.001})));
}

// coverage95 on a case with a known answer: truths drawn from N(mean, c * Sigma) around estimates
// of covariance Sigma lie inside the 95 % ellipse with probability 1 - exp(-5.991 / (2 c)): 95 % for
// an honest covariance (c = 1), 77.6 % for one that is half the truth's (c = 2).
TEST(InsertionTask, CoverageOfTheEllipseHasTheKnownAnswer) {
  Rng rng(7);
  std::normal_distribution<double> n01;
  TaskConfig cfg;
  cfg.thresholds = {0.01};
  for (double c : {1.0, 2.0}) {
    std::vector<TrialResult> trials(20000);
    for (auto& t : trials) {
      Estimate e;
      e.mean = {0.3, -0.2};
      e.cov_xx = 0.0030;
      e.cov_yy = 0.0012;
      e.cov_xy = 0.0010;
      // truth = mean + sqrt(c) L n with L L' = Sigma (Cholesky).
      const double l11 = std::sqrt(e.cov_xx), l21 = e.cov_xy / l11, l22 = std::sqrt(e.cov_yy - l21 * l21);
      const double a = n01(rng), b = n01(rng), s = std::sqrt(c);
      const Point2 truth{e.mean.x + s * l11 * a, e.mean.y + s * (l21 * a + l22 * b)};
      TrialAct act;
      act.acted = true;
      act.outcome = TrialOutcome::kSuccess;
      act.mahalanobis2 = ellipse_mahalanobis2(e, truth);
      act.inside95 = act.mahalanobis2 <= kChi2_2_95;
      t.acts = {act};
    }
    const auto s = summarize_trials(trials, cfg);
    const double expected = 1 - std::exp(-kChi2_2_95 / (2 * c));
    EXPECT_NEAR(s[0].coverage95, expected, 0.01) << "c = " << c;  // binomial sd <= 0.003
  }
}

// The default threshold: P(|error| < tol) = confidence for an isotropic Gaussian of that trace.
TEST(InsertionTask, ThresholdFromTheToleranceHasTheRequestedConfidence) {
  EXPECT_NEAR(stopping_threshold(0.2, 0.99), 0.04 / std::log(100.0), 1e-15);
  EXPECT_NEAR(stopping_threshold(0.35, 0.99), 0.1225 / std::log(100.0), 1e-15);
  Rng rng(11);
  std::normal_distribution<double> n01;
  for (double conf : {0.9, 0.99}) {
    const double tol = 0.2, sigma = std::sqrt(stopping_threshold(tol, conf) / 2);
    std::size_t within = 0, n = 200000;
    for (std::size_t i = 0; i < n; ++i) within += std::hypot(sigma * n01(rng), sigma * n01(rng)) < tol;
    EXPECT_NEAR(static_cast<double>(within) / static_cast<double>(n), conf, 0.003);
  }
  EXPECT_THROW(stopping_threshold(0.2, 1.0), ConfigError);
  EXPECT_THROW(stopping_threshold(0.2, 0.0), ConfigError);
  EXPECT_THROW(stopping_threshold(0.0, 0.99), ConfigError);
  // run_trials fills the primary threshold from the task's tolerance.
  const auto& d = bump_day();
  TaskConfig c = bump_config(1);
  c.max_swipes = 1;
  const TaskResult r = run_trials(d.map, *d.world, c);
  EXPECT_NEAR(r.config.thresholds.at(0), stopping_threshold(0.35, c.act_confidence), 1e-15);
  EXPECT_EQ(task_result_json(r)["act_confidence"], c.act_confidence);
  EXPECT_EQ(task_result_json(r)["likelihood_power"], c.likelihood_power);
}

TEST(InsertionTask, GeometryFromTheMap) {
  const auto& d = bump_day();
  const TaskGeometry g = task_geometry(*d.map, 1.0, 0.1);
  const auto c = *d.map->meta().feature_center;
  EXPECT_EQ(g.center, c);
  // The band of thumb lines over which a fingertip centre crosses the bump (offsets -0.29, +0.31).
  EXPECT_NEAR(g.band_lo, c.y - 0.31 - 0.5, 1e-9);
  EXPECT_NEAR(g.band_hi, c.y + 0.29 + 0.5, 1e-9);
  // No placement starts with a fingertip on the feature, every one ends past it.
  EXPECT_LT(g.start.x + 1.0 + 0.04 + 0.65, c.x);
  EXPECT_GT(g.start.x - 1.0 + g.length, c.x + 0.65);
}

TEST(InsertionTask, StoppingRuleActsAtTheFirstStepBelowEachThreshold) {
  const auto& d = bump_day();
  TaskConfig c = bump_config(1);
  c.thresholds = {1e6, 0.05, 0.01, 1e-12};
  c.max_swipes = 2;
  const auto model = make_model(c.model, d.map, c.model_config);
  const TaskGeometry g = task_geometry(*d.map, c.prior_half_width, c.margin);
  for (std::size_t i = 0; i < 4; ++i) {
    const TrialResult r = run_trial(model, g, *d.world, c, i);
    ASSERT_EQ(r.acts.size(), 4u);
    // A threshold above any trace acts on the first step, a threshold below any never does.
    EXPECT_TRUE(r.acts[0].acted);
    EXPECT_EQ(r.acts[0].steps, 1u);
    EXPECT_EQ(r.acts[0].swipes, 1);
    EXPECT_FALSE(r.acts[3].acted);
    EXPECT_EQ(r.acts[3].outcome, TrialOutcome::kOutOfSwipes);
    EXPECT_EQ(r.acts[3].swipes, 2);
    for (std::size_t k = 0; k + 1 < 4; ++k) {
      if (r.acts[k].acted) {
        EXPECT_LT(r.acts[k].trace, c.thresholds[k]);
      }
      // A lower threshold never acts earlier; the trajectory before a stop is the same.
      if (r.acts[k + 1].acted) {
        ASSERT_TRUE(r.acts[k].acted);
        EXPECT_LE(r.acts[k].steps, r.acts[k + 1].steps);
      }
    }
    // The single-threshold run acts at the same step as in the sweep.
    TaskConfig one = c;
    one.thresholds = {0.01};
    const TrialResult r1 = run_trial(model, g, *d.world, one, i);
    EXPECT_EQ(r1.acts[0].acted, r.acts[2].acted);
    EXPECT_EQ(r1.acts[0].steps, r.acts[2].steps);
    EXPECT_EQ(r1.acts[0].error, r.acts[2].error);
  }
}

// The ESS guard: no act on a weight set with fewer effective particles than the fraction asks, and
// without the guard the rule acts no later (a covariance from a handful of particles is noise).
TEST(InsertionTask, StoppingRuleWaitsForEnoughEffectiveParticles) {
  const auto& d = bump_day();
  TaskConfig c = bump_config(1);
  c.thresholds = {0.05, 0.0266, 0.01};
  c.max_swipes = 2;
  const auto model = make_model(c.model, d.map, c.model_config);
  const TaskGeometry g = task_geometry(*d.map, c.prior_half_width, c.margin);
  std::size_t acted = 0;
  for (std::size_t i = 0; i < 6; ++i) {
    TaskConfig guarded = c, unguarded = c;
    guarded.min_ess_fraction = 0.2;
    unguarded.min_ess_fraction = 0.0;
    const TrialResult a = run_trial(model, g, *d.world, guarded, i);
    const TrialResult b = run_trial(model, g, *d.world, unguarded, i);
    for (std::size_t k = 0; k < c.thresholds.size(); ++k) {
      if (!a.acts[k].acted) continue;
      ++acted;
      EXPECT_GE(a.acts[k].ess, 0.2 * static_cast<double>(c.filter.particles));
      ASSERT_TRUE(b.acts[k].acted);
      EXPECT_LE(b.acts[k].steps, a.acts[k].steps);
    }
  }
  EXPECT_GT(acted, 0u);
}

TEST(InsertionTask, SuccessIsAnActWithinTheTolerance) {
  const auto& d = bump_day();
  TaskConfig c = bump_config(40);
  // Acting at once is acting at the prior's centre: success iff the unknown offset is within the
  // tolerance (about pi 0.35^2 / 4 = 10 % of placements).
  c.thresholds = {1e6};
  const TaskResult r = run_trials(d.map, *d.world, c);
  std::size_t near = 0;
  for (const auto& t : r.trials) {
    const TrialAct& a = t.acts[0];
    EXPECT_EQ(a.outcome == TrialOutcome::kSuccess, a.error < 0.35);
    EXPECT_EQ(a.outcome == TrialOutcome::kConfidentWrong, a.error >= 0.35);
    near += norm(t.offset) < 0.35 - 0.05;  // the prior mean is off by the offset (plus jitter)
  }
  EXPECT_GE(r.summaries[0].successes, near);
  EXPECT_LE(r.summaries[0].success_rate, 0.35);
  EXPECT_EQ(r.summaries[0].successes + r.summaries[0].confident_wrong + r.summaries[0].out_of_swipes, 40u);
}

TEST(InsertionTask, IdenticalForAnyJobCount) {
  const auto& d = bump_day();
  TaskConfig c = bump_config(6);
  c.jobs = 1;
  const std::string serial = task_trials_csv(run_trials(d.map, *d.world, c));
  c.jobs = 3;
  const std::string parallel = task_trials_csv(run_trials(d.map, *d.world, c));
  EXPECT_EQ(serial, parallel);
}

TEST(InsertionTask, FarAboveShuffledMeasurements) {
  const auto& d = bump_day();
  TaskConfig c = bump_config(16);
  const TaskResult real = run_trials(d.map, *d.world, c);
  c.shuffle_measurements = true;
  const TaskResult shuffled = run_trials(d.map, *d.world, c);
  EXPECT_GE(real.summaries[0].success_rate, 0.75);
  EXPECT_LE(shuffled.summaries[0].success_rate, 0.4);
  const auto j = task_result_json(real);
  EXPECT_EQ(j["task"], "thumb-in-bump");
  EXPECT_EQ(j["trials"], 16);
  EXPECT_EQ(j["ci95"].size(), 2u);
}

TEST(InsertionTask, DriftBreaksTheTaskAndCompensationRestoresIt) {
  const auto& d = bump_day();
  sim::SimConfig b = d.world->config();
  b.drift.level = 1.0;
  b.drift.seed = sim::drift_seed(3);
  const sim::SwipeSimulator day_b(b, 3);
  TaskConfig c = bump_config(8);
  const double none = run_trials(d.map, day_b, c).summaries[0].success_rate;
  c.compensate = Compensation::kRezero;
  const double rezero = run_trials(d.map, day_b, c).summaries[0].success_rate;
  c.compensate = Compensation::kOnline;
  const double online = run_trials(d.map, day_b, c).summaries[0].success_rate;
  EXPECT_LE(none, 0.25);
  EXPECT_GE(rezero, 0.75);
  EXPECT_GE(online, 0.75);
}

TEST(InsertionTask, RejectsBadSettings) {
  const auto& d = bump_day();
  TaskConfig c = bump_config(0);
  EXPECT_THROW(run_trials(d.map, *d.world, c), ConfigError);
  c.trials = 1;
  c.thresholds = {-1.0};
  EXPECT_THROW(run_trials(d.map, *d.world, c), ConfigError);
}

}  // namespace
}  // namespace hapticloc
