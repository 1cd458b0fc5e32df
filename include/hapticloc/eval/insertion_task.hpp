#pragma once
// The insertion tasks of Section IV-B in closed loop on the simulator: thumb-in-bump and grommet
// insertion. Each trial places the material at an unknown offset (the feature anywhere in a square of
// side 2 * prior_half_width around its nominal position: the prior), swipes, filters, and acts at the
// estimate as soon as the particle variance (trace of the covariance) falls below a threshold (the
// paper's stopping rule). A swipe that ends without stopping is followed by another whose line is
// chosen to cover where the posterior still puts the feature, up to max_swipes.
// Geometry (feature centre and radius, on-feature disc, hand offsets) comes from the map's sidecar,
// never from the simulator. Units: inches, seconds. Trials run in parallel; each draws only from its
// own seeds (seed, trial), so results do not depend on the job count or order.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "hapticloc/eval/sensor_bias.hpp"
#include "hapticloc/filter/particle_filter.hpp"
#include "hapticloc/map/haptic_map.hpp"
#include "hapticloc/models/model_config.hpp"
#include "hapticloc/sim/swipe_simulator.hpp"

namespace hapticloc {

/// What a task needs to succeed.
struct TaskSpec {
  std::string name;       ///< "thumb-in-bump", "grommet"
  std::string feature;    ///< simulator feature
  double tolerance = 0;   ///< success: error of the state at the act below this (inches)
};

/// The stopping threshold that follows from the tolerance when the covariance is honest: for an
/// isotropic Gaussian posterior of trace T the error's square over T/2 is chi-square(2), so
/// P(|error| < tol) = 1 - exp(-tol^2 / T); acting once that reaches `confidence` means
/// T < tol^2 / ln(1 / (1 - confidence)). ConfigError unless tol > 0 and 0 < confidence < 1.
double stopping_threshold(double tolerance, double confidence);

/// "thumb-in-bump" (bump; success below 0.35 in: the compliant thumb tip, 0.65 in, still enters the
/// 0.85 in recess) or "grommet" (grommet; below 0.2 in, the paper's tolerance). ConfigError listing
/// the names otherwise.
TaskSpec task_by_name(const std::string& name);
std::vector<std::string> task_names();

enum class TrialOutcome { kSuccess, kConfidentWrong, kOutOfSwipes };
const char* outcome_name(TrialOutcome o);

/// The paper's filter (Q, 13 % injection) with more particles: 75 particles over the task's 2 x 2 in
/// prior collapse onto one particle within a few on-feature samples (docs/tasks.md).
FilterConfig task_filter_defaults();

struct TaskConfig {
  TaskSpec task;
  std::size_t trials = 100;
  std::uint64_t seed = 1;
  std::string model = "proprio+tactile-gmm-onoff";
  ModelConfig model_config;                 ///< k is taken from the map unless set by the caller
  FilterConfig filter = task_filter_defaults();  ///< particles, Q, injection; seed is derived per trial
  /// Likelihood power beta (tempered_model.hpp): < 1 corrects the overcounting of correlated samples.
  /// 0.5: a measured value (three derivations from the map failed, docs/tasks.md); with the
  /// threshold from the tolerance it puts coverage95 in 90-98 % on both tasks.
  double likelihood_power = 0.5;
  /// The stopping rule trusts the covariance only from weights with at least this effective sample
  /// size (fraction of the particles): a variance estimated from ESS effective samples has a relative
  /// sd of about sqrt(2 / ESS), 12 % at 5 % of 3000 particles; at a sharp edge the weights collapse
  /// onto a handful of particles for a step or two and their covariance is noise (docs/tasks.md).
  double min_ess_fraction = 0.05;
  /// The primary threshold, if none is given: stopping_threshold(task.tolerance, act_confidence).
  double act_confidence = 0.99;
  /// Stopping thresholds (trace, inches^2). The first is the task's primary one (summary); all of
  /// them form the sweep. A trial runs until every threshold has fired or the swipes run out: the
  /// trajectory before a stop does not depend on the threshold, so one run serves the whole sweep.
  std::vector<double> thresholds;
  double prior_half_width = 1.0;            ///< the feature lies in nominal +- this on each axis
  int max_swipes = 4;
  double margin = 0.1;                      ///< swipe starts/ends this far beyond the prior's reach
  std::size_t jobs = 0;                     ///< 0: all cores
  bool shuffle_measurements = false;        ///< baseline: each swipe's measurements in random order
  /// Drift compensation (sensor_bias.hpp). rezero: before each trial a calibration sample of
  /// `rezero_samples` rows, the hand held still at the first swipe's start (off the feature for every
  /// placement), not counted in the time to act.
  Compensation compensate = Compensation::kNone;
  int rezero_samples = 30;
  /// Called after each trial with (done, total, successes at the primary threshold).
  std::function<void(std::size_t, std::size_t, std::size_t)> progress;
};

/// One trial at one threshold: where it acted and how it ended.
struct TrialAct {
  bool acted = false;
  TrialOutcome outcome = TrialOutcome::kOutOfSwipes;
  int swipes = 0;             ///< swipes used (including the one it acted in)
  std::size_t steps = 0;      ///< filter steps up to the act (or all steps)
  double seconds = 0;         ///< simulated time from the first sample to the act (or the end)
  double error = 0;           ///< |estimate - truth| at the act (or at the end), inches
  double trace = 0;           ///< covariance trace at the act (or at the end)
  double ess = 0;             ///< effective sample size of the weights the estimate was taken from
  double mahalanobis2 = 0;    ///< (truth - mean)' Sigma^-1 (truth - mean) at the act
  bool inside95 = false;      ///< mahalanobis2 <= chi2_2(0.95) = 5.991
  Point2 estimate, truth;
};

struct TrialResult {
  std::size_t index = 0;
  Point2 offset;                  ///< the feature's unknown displacement from nominal
  std::vector<TrialAct> acts;     ///< one per threshold, in config order
};

/// Figures over trials at one threshold.
struct TaskSummary {
  double threshold = 0;
  std::size_t trials = 0, successes = 0, confident_wrong = 0, out_of_swipes = 0, acted = 0;
  double success_rate = 0, ci95_lo = 0, ci95_hi = 0;
  double swipes_median = 0, swipes_p90 = 0;     ///< over all trials
  double steps_median = 0, steps_p90 = 0;       ///< over trials that acted
  double seconds_median = 0, seconds_p90 = 0;   ///< over trials that acted
  double error_median = 0, error_p90 = 0;       ///< over trials that acted
  double coverage95 = 0;                        ///< fraction of acts with the truth inside the 95 % ellipse
};

struct TaskResult {
  TaskConfig config;             ///< as run (thresholds filled in)
  std::vector<TrialResult> trials;
  std::vector<TaskSummary> summaries;  ///< one per threshold
  double wall_s = 0;
};

/// chi-square quantile, 2 degrees of freedom, 95 %: the 95 % ellipse is Mahalanobis^2 <= this.
inline constexpr double kChi2_2_95 = 5.991464547107979;
/// (truth - mean)' Sigma^-1 (truth - mean) under the estimate's covariance; a singular covariance
/// gives 0 at its mean and +inf elsewhere.
double ellipse_mahalanobis2(const Estimate& e, Point2 truth);

/// Wilson score interval (95 %, z = 1.96) of successes out of n; [0, 1] for n = 0.
std::pair<double, double> wilson95(std::size_t successes, std::size_t n);

/// The nominal swipe: thumb start (material frame, the map's units) and length along +x, from the
/// map's feature centre, radius, on-feature disc and hand offsets. ConfigError if the map lacks them.
struct TaskGeometry {
  Point2 center;            ///< nominal feature centre
  Point2 start;             ///< nominal thumb start of the first swipe
  double length = 0;        ///< swipe length, inches
  double band_lo = 0, band_hi = 0;  ///< thumb lines y from which a fingertip's centre crosses the feature
  Region on_feature;        ///< the map's on-feature region (or the disc centre, reach)
  std::vector<Point2> sensor_offsets;  ///< A(x) = x + offset of each tactile sensor (Eq. 11)
  Eigen::VectorXd z_off;    ///< mean measurement over the map's off-feature rows (Eq. 12's mean)
  /// True if no sensor of a thumb at x is on the feature.
  bool off_feature(Point2 x) const;
};
TaskGeometry task_geometry(const HapticMap& map, double prior_half_width, double margin);

/// Runs the trials against `world` (the day the trials happen on) with a filter over `map` (trained
/// on the training day). ConfigError for bad settings (no trial, no threshold, a threshold <= 0, ...).
TaskResult run_trials(const std::shared_ptr<const HapticMap>& map, const sim::SwipeSimulator& world, TaskConfig config);

/// One trial (what run_trials runs in parallel); `model` is built over `map` once and shared.
TrialResult run_trial(const MeasurementModelPtr& model, const TaskGeometry& geometry, const sim::SwipeSimulator& world,
                      const TaskConfig& config, std::size_t index);

/// Summaries per threshold (Wilson interval, medians, p90s, coverage).
std::vector<TaskSummary> summarize_trials(const std::vector<TrialResult>& trials, const TaskConfig& config);

}  // namespace hapticloc
