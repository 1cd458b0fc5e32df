#pragma once
// The benchmark matrix of issue 8 (`hapticloc bench --matrix`, docs/performance.md): the simulator's
// bump, snap and grommet at seeds 1-10 plus synthetic corpora from another generator
// (sim/synthetic_corpus.hpp) spanning extents 0.5-6 in, 0-6 proprioceptive and 1-64 tactile
// channels, units in/mm/m and value scales 1e-3-1e3. For every corpus it writes the training corpus
// and the log as files (in the corpus's unit), trains the map from them as a user would (timed), and
// measures whole-filter updates/s for every (model, particle count, path lattice|exact) by
// bench_filter, with the share of the step spent in the model. Optionally the NumPy/SciPy reference
// (bench/baseline.py, eval/python_baseline.hpp) runs on the same files after checking that it
// gives our exact-path log-likelihoods. Also times map building at large pair counts and measures
// the core's memory bandwidth, so the JSON can state a fraction of a hardware bound.
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hapticloc/eval/filter_benchmark.hpp"
#include "hapticloc/eval/lattice_agreement.hpp"
#include "hapticloc/sim/synthetic_corpus.hpp"

namespace hapticloc {

/// One corpus of the matrix: simulated (feature + seed) or synthetic (generator config + seed).
struct MatrixCorpus {
  std::string name;            ///< e.g. "bump-s3", "syn-6in"
  bool simulated = true;
  std::string feature;         ///< simulated: bump, snap, grommet
  std::uint64_t seed = 1;
  sim::SyntheticCorpusConfig synthetic;  ///< synthetic only (its unit is the files' unit)
  std::string description;     ///< what the corpus varies, for the report
};

struct BenchMatrixConfig {
  std::vector<std::string> features{"bump", "snap", "grommet"};
  std::vector<std::uint64_t> seeds{1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  bool synthetic = true;                 ///< include the synthetic corpora
  std::vector<std::string> only;         ///< non-empty: keep only corpora with these names
  /// Shrinks every corpus (simulated: 1 scan of 6 swipes and 2 test swipes; synthetic: 1,500 pairs,
  /// 2 test swipes) for tests and smoke runs. The matrix keeps its shape.
  bool quick = false;
  FilterBenchConfig bench;               ///< models, particle counts, steps, max_seconds, paths
  /// Map-build timings: synthetic corpora of these pair counts (2.25 in, 3 prop + 2 x 8 tactile),
  /// map built and every model of bench.models constructed, timed, with peak memory.
  std::vector<std::size_t> build_pairs{25000, 2500000};
  bool measure_bandwidth = true;
  std::size_t bandwidth_bytes = std::size_t{64} << 20;
  /// Python reference: run `python` on `baseline_script` per corpus (empty python: skip).
  std::string python;
  std::string baseline_script;
  std::vector<std::string> baseline_only;  ///< non-empty: run the baseline on these corpora only
  double baseline_max_seconds = 2.0;     ///< per (model, particles) of the baseline, >= 2 steps
  double baseline_tolerance = 1e-8;      ///< |ours - baseline| <= tol * max(1, |ours|) per checked state (seen: <= 1.1e-10)
  std::string work_dir;                  ///< files of the corpora; empty: a temporary directory, removed
  /// Per corpus and model, the lattice's |lattice - exact| at states that could carry weight
  /// (eval/lattice_agreement.hpp); quick runs cap it at 3 rows of 60 states.
  bool agreement = true;
  LatticeAgreementConfig agreement_config;
};

/// The corpora the config describes, in run order.
std::vector<MatrixCorpus> matrix_corpora(const BenchMatrixConfig& config);

/// Train corpus and test log of one matrix corpus (in inches in memory; the unit is written in the files).
sim::SyntheticData make_matrix_corpus(const MatrixCorpus& corpus, bool quick);

struct MapBuildTiming {
  std::size_t pairs = 0;
  double map_seconds = 0.0;              ///< HapticMap::build (neighbour index, channel statistics)
  std::vector<std::pair<std::string, double>> model_seconds;  ///< make_model per model, lattice config
  std::size_t peak_rss_bytes = 0;        ///< process peak during build + models (VmHWM, reset before)
  bool peak_reset = false;               ///< false: the peak is since process start (an upper bound)
};

/// Times building a map of `pairs` synthetic pairs and the models `models` on it.
MapBuildTiming time_map_build(std::size_t pairs, const std::vector<std::string>& models, const ModelConfig& model);

struct MatrixProgress {
  std::size_t done = 0, total = 0;       ///< measurements (ours and the baseline's)
  std::string what;                      ///< e.g. "snap-s4: proprio+tactile-gmm x 100000 (lattice)"
};

/// Runs the matrix; the result is the JSON documented in docs/performance.md (rows, baseline rows,
/// agreement, worst cases, ratios, map builds, hardware, lattice_agreement and its worst case per
/// model; "complete": true). Throws ConfigError on a
/// bad config; a baseline that cannot run or disagrees is reported in the JSON ("baseline_errors"),
/// not thrown. `checkpoint`, if given, receives the JSON so far ("complete": false, worst cases over
/// the corpora done) after each corpus, so an interrupted long run still leaves its figures.
nlohmann::json bench_matrix(const BenchMatrixConfig& config,
                            const std::function<void(const MatrixProgress&)>& progress = {},
                            const std::function<void(const nlohmann::json&)>& checkpoint = {});

/// The worst case per (model, particles, path) of the rows in `rows_json`: the minimum updates_per_s
/// over corpora, and which corpus it was. Exposed for tests.
nlohmann::json worst_cases(const nlohmann::json& rows_json);

}  // namespace hapticloc
