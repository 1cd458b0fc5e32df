#pragma once
// `hapticloc evaluate`: localizes every swipe of a test scan with ground truth, with each named
// model, and reduces the steps to aligned error/variance curves and their summary figures.
// Swipes run in parallel; each swipe's filter is seeded from the run seed and the swipe, so the
// result is identical for any thread count.
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "hapticloc/filter/localizer.hpp"
#include "hapticloc/eval/swipe_curve.hpp"
#include "hapticloc/io/corpus.hpp"
#include "hapticloc/map/haptic_map.hpp"
#include "hapticloc/models/model_registry.hpp"

namespace hapticloc {

struct EvaluationConfig {
  std::vector<std::string> models{"proprio"};
  ModelConfig model;
  LocalizerOptions localizer;
  /// Per model: its own configuration (e.g. fitted values from the map) instead of model/localizer.
  std::map<std::string, std::pair<ModelConfig, LocalizerOptions>> per_model;
  double bin_width = 0.05;     ///< inches (position and distance curves)
  std::size_t after_steps = 10;        ///< "error after the first N steps" figure
  double converge_threshold = 0.05;    ///< inches: a swipe has converged once its error stays below this
  std::size_t threads = 0;     ///< 0: one per hardware thread
  /// Called after each (model, swipe) job with (done, total); may be empty.
  std::function<void(std::size_t, std::size_t)> progress;
};

/// Figures that need no feature: from each swipe's own error sequence (docs/evaluation.md).
struct StepSummary {
  double swipe_final_mean_error = 0;     ///< mean over swipes of the last step's error
  double error_after_steps = 0;          ///< mean over swipes with >= N steps of the error after step N
  std::size_t swipes_with_n_steps = 0;   ///< how many swipes entered error_after_steps
  double converged_fraction = 0;         ///< swipes whose error stays below the threshold from some step on
  double mean_steps_to_converge = 0;     ///< over converged swipes: the first step from which it stays below
  double mean_distance_to_converge = 0;  ///< the same as hand travel since the swipe's start, inches
  double step_mean_error = 0;            ///< mean of the step curve (bins weighted equally)
  double step_mean_variance = 0;
};

struct ModelEvaluation {
  std::string model;
  std::vector<CurveBin> curve;           ///< by position along the swipe from the feature centre (empty without a feature)
  std::vector<CurveBin> step_curve;      ///< by step within the swipe: position = step number, 1, 2, ...
  std::vector<CurveBin> distance_curve;  ///< by hand travel since the swipe's start (bin_width bins)
  CurveSummary summary;
  StepSummary step_summary;
  double wall_s = 0;             ///< time spent filtering with this model (summed over threads)
  std::size_t steps = 0;
  std::size_t skipped_rows = 0;
  std::size_t underflow_steps = 0;
};

struct Evaluation {
  /// False when neither sidecar gives a feature centre and radius: then `curve` is empty and the
  /// position figures are absent (summary.json says why); the step and distance figures remain.
  bool has_feature = true;
  std::size_t after_steps = 10;
  double converge_threshold = 0.05;
  std::string feature;
  std::size_t test_swipes = 0;
  double wall_s = 0;
  Point2 feature_center;
  double feature_radius = 0;
  Point2 swipe_direction;
  std::uint64_t seed = 0;
  std::vector<ModelEvaluation> models;
};

/// `test` must have ground-truth states. The feature centre, radius and swipe direction come from
/// the test sidecar, else from the map's; without them only the step and distance figures are made.
Evaluation evaluate(const std::shared_ptr<const HapticMap>& map, const Corpus& test, const EvaluationConfig& config);

/// Bins need this many contributing swipes to enter a figure: half the test swipes, at least 1 (so a
/// ragged swipe end with one sample cannot set the minimum). The one rule for every figure.
std::size_t min_swipes_for(std::size_t test_swipes);

/// Summary figures of one model in one evaluation: CurveSummary's fields under their summary.json
/// names, plus "pre_contact_prior_error" and "window_prior_error" (the prior mean's error over the
/// same bins as pre_contact_mean_error / window_mean_error), "filter_s" and "updates_per_s".
/// Plus the StepSummary fields. Without a feature, final_mean_error is the step curve's last bin.
/// NaN = not computable. The one list of figures (summary.json, docs/results.md, the findings).
std::map<std::string, double> summary_figures(const Evaluation& ev, const ModelEvaluation& m);

/// One swipe's error after each step (steps 1, 2, ...) and the hand travel at each step.
struct SwipeSteps {
  std::vector<double> error, distance;
};
/// The StepSummary of swipes: converged means the error stays below `threshold` from some step to the
/// swipe's end; error_after_steps is the error after step `after_steps` (1-based).
StepSummary summarize_steps(const std::vector<SwipeSteps>& swipes, const std::vector<CurveBin>& step_curve,
                            std::size_t after_steps, double threshold);

/// Row ranges [begin, end) of each swipe of a corpus (a new swipe starts when scan or swipe changes).
std::vector<std::pair<std::size_t, std::size_t>> swipe_ranges(const Corpus& corpus);

}  // namespace hapticloc
