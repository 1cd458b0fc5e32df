#pragma once
// The paper's experiments end to end (`hapticloc results`, the findings tests): for each feature
// and seed, simulate (sim::simulate) -> train (HapticMap::build) -> evaluate every model
// (evaluate()) -> tactile SVD (tactile_svd), in process; then per (feature, model) the curves and
// the summary figures averaged over seeds with their spread. Runs are sequential; each evaluation
// uses EvaluationConfig::threads. Reproducible from the seeds alone.
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "hapticloc/eval/evaluation.hpp"
#include "hapticloc/eval/tactile_svd.hpp"
#include "hapticloc/sim/sim_config.hpp"

namespace hapticloc {

/// The four models of the paper's experiments, in the paper's order.
std::vector<std::string> paper_models();

struct ExperimentConfig {
  std::vector<std::string> features{"bump", "snap", "grommet"};
  std::vector<std::uint64_t> seeds{1, 2, 3};
  sim::SimConfig sim;             ///< feature is set per run
  std::vector<std::string> models = paper_models();
  EvaluationConfig evaluation;    ///< its models are replaced by `models`; the filter seed is the run seed
  bool svd = true;
  TactileSvdConfig svd_config;
  /// Non-empty: each run's train.csv, test.csv (+ sidecars) go to WORK/<feature>/seed<k>/.
  std::string work_dir;
  /// Called before each stage: (feature, seed, stage in {"simulate","train","evaluate","svd"},
  /// runs done, runs total); and during evaluate with evaluate's (done, total) as stage "evaluate %".
  std::function<void(const std::string&, std::uint64_t, const std::string&, std::size_t, std::size_t)> progress;
};

struct ExperimentRun {
  std::string feature;
  std::uint64_t seed = 0;
  std::size_t train_rows = 0;
  Evaluation evaluation;
  SvdSpectrum svd_uncentred, svd_centred;  ///< empty unless config.svd
  SvdSpectrum svd_standardized;            ///< the paper's form (TactileSvd::standardized); empty unless config.svd
  double wall_s = 0;                       ///< simulate + train + evaluate + SVD
};

/// The features of `runs` in order of first appearance (the order of every per-feature table).
std::vector<std::string> features_of(const std::vector<ExperimentRun>& runs);

/// Mean, population standard deviation, min and max of the finite values (n of them; NaN if none).
struct Stat {
  double mean = 0, sd = 0, min = 0, max = 0;
  std::size_t n = 0;
};
Stat stat_of(const std::vector<double>& values);

struct AggregateBin {
  double position = 0;   ///< inches from the feature centre
  Stat error, variance, prior_error;  ///< over the seeds in which the bin had >= half the test swipes
};

struct ModelAggregate {
  std::string feature, model;
  std::vector<AggregateBin> curve;        ///< bins present in at least one seed, increasing position
  std::map<std::string, Stat> figures;    ///< summary_figures over seeds
};

struct ExperimentResult {
  std::vector<ExperimentRun> runs;          ///< feature-major, then seed
  std::vector<ModelAggregate> aggregates;   ///< feature-major, then model in config order
  double wall_s = 0;
  const ModelAggregate* find(const std::string& feature, const std::string& model) const;
};

/// Runs everything. ConfigError for an unknown feature or model, no feature, no seed.
ExperimentResult run_experiment(const ExperimentConfig& config);

/// Aggregates runs (as run_experiment does): per feature (in order of first appearance) and model (in
/// the first run's order), the curve bins that had min_swipes_for(test_swipes) swipes in a run, and
/// summary_figures, each as a Stat over the runs.
std::vector<ModelAggregate> aggregate_runs(const std::vector<ExperimentRun>& runs);

}  // namespace hapticloc
