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
  double bin_width = 0.05;     ///< inches
  std::size_t threads = 0;     ///< 0: one per hardware thread
  /// Called after each (model, swipe) job with (done, total); may be empty.
  std::function<void(std::size_t, std::size_t)> progress;
};

struct ModelEvaluation {
  std::string model;
  std::vector<CurveBin> curve;
  CurveSummary summary;
  double wall_s = 0;             ///< time spent filtering with this model (summed over threads)
  std::size_t steps = 0;
  std::size_t skipped_rows = 0;
  std::size_t underflow_steps = 0;
};

struct Evaluation {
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
/// the test sidecar, else from the map's; ConfigError if neither has them.
Evaluation evaluate(const std::shared_ptr<const HapticMap>& map, const Corpus& test, const EvaluationConfig& config);

/// Bins need this many contributing swipes to enter a figure: half the test swipes, at least 1 (so a
/// ragged swipe end with one sample cannot set the minimum). The one rule for every figure.
std::size_t min_swipes_for(std::size_t test_swipes);

/// Summary figures of one model in one evaluation: CurveSummary's fields under their summary.json
/// names, plus "pre_contact_prior_error" and "window_prior_error" (the prior mean's error over the
/// same bins as pre_contact_mean_error / window_mean_error), "filter_s" and "updates_per_s".
/// NaN = not computable. The one list of figures (summary.json, docs/results.md, the findings).
std::map<std::string, double> summary_figures(const Evaluation& ev, const ModelEvaluation& m);

/// Row ranges [begin, end) of each swipe of a corpus (a new swipe starts when scan or swipe changes).
std::vector<std::pair<std::size_t, std::size_t>> swipe_ranges(const Corpus& corpus);

}  // namespace hapticloc
