#pragma once
// `hapticloc evaluate`: localizes every swipe of a test scan with ground truth, with each named
// model, and reduces the steps to aligned error/variance curves and their summary figures.
// Swipes run in parallel; each swipe's filter is seeded from the run seed and the swipe, so the
// result is identical for any thread count.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "hapticloc/eval/localizer.hpp"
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

/// Row ranges [begin, end) of each swipe of a corpus (a new swipe starts when scan or swipe changes).
std::vector<std::pair<std::size_t, std::size_t>> swipe_ranges(const Corpus& corpus);

}  // namespace hapticloc
