#pragma once
// `hapticloc fit-results`: the paper's findings with parameters fitted to the data (issue 10: "Don't
// tune the simulator to make a finding hold"). For each (feature, seed): the same simulated corpora,
// map and test scan as `hapticloc results` (run_experiment), evaluated once with the paper's defaults
// and once with the values fit_parameters chooses on the training corpus (as `hapticloc fit`), each
// model with its own. Optionally real recordings (train + test corpora given by the caller) with
// their own models. Written as the "Findings with fitted parameters" section of docs/results.md,
// between its markers, by the same findings and summary code as the defaults' section.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "hapticloc/eval/experiment.hpp"
#include "hapticloc/eval/parameter_fit.hpp"
#include "hapticloc/io/corpus.hpp"

namespace hapticloc {

/// A real recording: a training corpus to fit and build the map on, a test log with ground truth.
struct RealRecording {
  std::string label;  ///< what the report calls it (the caller's words; the library knows no sensor)
  Corpus train, test;
  std::vector<std::string> models{"tactile", "tactile-gmm"};
};

struct FittedExperimentConfig {
  /// Features, seeds, simulator, models, evaluation and SVD: as `hapticloc results`.
  ExperimentConfig experiment;
  /// The fit (as `hapticloc fit`); its models are replaced by experiment.models (or a recording's),
  /// its filter seed by the run's seed (a recording: the first seed).
  FitConfig fit;
  std::vector<RealRecording> recordings;
  /// (steps done, steps total, what runs now); a step is one (feature, seed) run or one recording.
  std::function<void(std::size_t, std::size_t, const std::string&)> progress;
};

/// The values fitted on one training corpus.
struct FitRecord {
  std::string feature;  ///< or the recording's label
  std::uint64_t seed = 0;
  FittedParameters fitted;
  double fit_s = 0;
};

/// One recording's evaluations: per filter seed, with the defaults and with the fitted values.
struct RealRecordingResult {
  std::string label, unit;  ///< unit: the corpora's length unit (figures are converted to it)
  double inches_per_unit = 1;
  std::size_t train_rows = 0, test_swipes = 0;
  std::vector<std::string> models;
  std::vector<std::uint64_t> seeds;
  FitRecord fit;
  std::vector<Evaluation> defaults, fitted;  ///< one per seed
};

struct FittedExperimentResult {
  ExperimentResult defaults, fitted;  ///< same runs (feature, seed), same SVD, different parameters
  std::vector<FitRecord> fits;        ///< one per (feature, seed), in run order
  std::vector<RealRecordingResult> recordings;
  double wall_s = 0;
};

/// Runs everything. ConfigError as run_experiment (and for a recording without a model).
FittedExperimentResult run_fitted_experiment(const FittedExperimentConfig& config);

/// The EvaluationConfig::per_model entries for `models` with the values in `fitted` overlaid on
/// `base` (apply_fitted); models with no fitted value are left to base.
void apply_fitted_per_model(const FittedParameters& fitted, const std::vector<std::string>& models,
                            EvaluationConfig& base);

/// The section (markdown between the markers below): findings defaults vs fitted, which findings do
/// not reproduce with fitted parameters, summary figures side by side, every fitted value per model
/// and sensor group, the recordings' final mean error, the runs.
std::string render_fitted_section(const FittedExperimentResult& result, const FittedExperimentConfig& config,
                                  const std::string& command, const std::string& date, const std::string& machine);
inline constexpr const char* kFittedSectionBegin = "<!-- hapticloc fit-results: begin -->";
inline constexpr const char* kFittedSectionEnd = "<!-- hapticloc fit-results: end -->";

}  // namespace hapticloc
