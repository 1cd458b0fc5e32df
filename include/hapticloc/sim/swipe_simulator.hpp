#pragma once
// The swipe simulator: the project's embedded data source. It reproduces the training protocol of
// Section III-A (scans of parallel swipes over a 2.25 x 2.25 in patch) and the test scan, with the
// noise sources the paper names: iid sensor noise, per-swipe squeeze error, stiction path jitter,
// material shifts during training (recorded states slightly wrong), and fingertips that
// stochastically stay on or slide off feature edges (bimodal measurements, Fig. 10).
// Frames: state = thumb tip in the material frame (inches); hand = state + base_offset (robot base
// frame, no rotation, so per-row hand changes equal state changes). Time t in seconds.
// A SwipeSimulator is immutable after construction and thread-safe for const use; each swipe draws
// from its own RNG, so a swipe is reproducible from (run seed, scan, swipe) alone.
#include <array>
#include <cstdint>
#include <string>

#include "hapticloc/core/channels.hpp"
#include "hapticloc/core/types.hpp"
#include "hapticloc/io/corpus.hpp"
#include "hapticloc/io/log_reader.hpp"
#include "hapticloc/io/sidecar.hpp"
#include "hapticloc/sim/feature.hpp"
#include "hapticloc/sim/hand.hpp"
#include "hapticloc/sim/material.hpp"
#include "hapticloc/sim/sim_config.hpp"

namespace hapticloc::sim {

/// One swipe to simulate. The thumb travels along +x of the material frame.
struct SwipeRequest {
  Point2 start;                 ///< commanded thumb state (material frame) at the first sample
  long scan = 0;
  long swipe = 0;
  double t0 = 0.0;              ///< time of the first sample, s
  int samples = 0;              ///< 0: protocol.samples_per_swipe
  /// True material-frame position minus recorded state during this swipe (Section III-A shifts);
  /// zero for a perfectly fixtured material.
  Point2 material_shift;
  /// Extra shift while a fingertip rides the feature's rim, weighted by edge_drag_weight().
  Point2 edge_drag;
};

/// Latent values of one sample, for tests and analyses (never written to a corpus).
struct SampleTruth {
  Point2 material_position;                  ///< true thumb position on the material
  std::array<Point2, kFingers> contact{};    ///< fingertip contact centres (after edge slip)
  std::array<double, kFingers> height{};     ///< patch-averaged height under each fingertip
  std::array<double, kFingers> squeeze{};    ///< relative squeeze this swipe
  std::array<int, kFingers> edge_state{};    ///< +1 slides off, -1 stays on (this swipe's Bernoulli)
};

class SwipeSimulator;

/// The realized changes of a day B (SimConfig::drift, drawn from drift.seed, scaled by drift.level):
/// identity for level 0. Gauge offsets are in units of the finger's rest gauge rms.
struct DayDrift {
  double squeeze = 1.0;            ///< factor on the squeeze of every finger and swipe
  double feature_size = 1.0;       ///< factor on the feature's radii
  double feature_stiffness = 1.0;  ///< factor on the feature's stiffness_factor
  std::array<std::array<double, kGauges>, kFingers> gauge_gain{};
  std::array<std::array<double, kGauges>, kFingers> gauge_offset{};
  /// Draws the day from config (level 0: identity).
  static DayDrift draw(const DriftConfig& config);
  nlohmann::json to_json() const;
};

/// Streams the samples of one swipe (for closed-loop use, e.g. the insertion tasks of Section IV-B:
/// stop as soon as the filter is confident). Owns its RNG (seeded from the caller's at construction)
/// and holds a pointer to the simulator, which must outlive it.
class SwipeGenerator {
 public:
  SwipeGenerator(const SwipeSimulator& sim, const SwipeRequest& request, Rng& rng);

  /// Writes the next sample into `row` (z in SwipeSimulator::channels() order, state = recorded
  /// state); returns false after the last sample. `truth`, if given, receives the latent values.
  bool next(LogRow& row, SampleTruth* truth = nullptr);
  int remaining() const { return samples_ - k_; }

 private:
  const SwipeSimulator* sim_;
  SwipeRequest request_;
  Rng rng_;
  int samples_ = 0;
  int k_ = 0;
  double x_ = 0.0;            // recorded along-swipe position of the current sample
  double start_error_ = 0.0;  // per-swipe start error along the swipe
  double lag_ = 0.0;          // AR(1) stick-slip lag behind the commanded ramp
  double wander_ = 0.0;     // OU lateral wander state
  double lateral_ = 0.0;    // per-swipe line error
  std::array<double, kFingers> squeeze_{};
  std::array<int, kFingers> edge_state_{};
};

class SwipeSimulator {
 public:
  /// Validates `config` (ConfigError) and builds the feature, the material fields (from `seed`) and
  /// the hand (gauge matrices from config.hand.calibration_seed).
  SwipeSimulator(SimConfig config, std::uint64_t seed);

  const SimConfig& config() const { return config_; }
  std::uint64_t seed() const { return seed_; }
  const Feature& feature() const { return material_.feature(); }
  const Material& material() const { return material_; }
  const HandModel& hand() const { return hand_; }
  /// The day-B changes this simulator applies (identity unless config.drift.level > 0).
  const DayDrift& drift() const { return drift_; }
  /// prop.d_index_middle, prop.d_index_thumb, prop.d_middle_thumb, tact.index_tip.0..7, tact.middle_tip.0..7
  const ChannelLayout& channels() const { return channels_; }
  /// Sidecar for a corpus of this run; `scan_kind` is "train" or "test" (goes into extra).
  Sidecar sidecar(const std::string& scan_kind) const;
  /// Time between successive samples, s.
  double sample_period() const;

  /// A generator for one swipe (streaming).
  SwipeGenerator swipe(const SwipeRequest& request, Rng& rng) const { return {*this, request, rng}; }
  /// Simulates one swipe and appends its rows to `out` (channels must match, or `out` be empty).
  void append_swipe(const SwipeRequest& request, Rng& rng, Corpus& out) const;

  /// The training corpus: train_scans scans of swipes_per_scan swipes covering the patch.
  Corpus training_corpus() const;
  /// The test scan: test_swipes swipes laterally centred on the feature, exact ground truth.
  Corpus test_corpus() const;

  /// The noise-free measurement for a thumb at `state` (no shift, nominal squeeze, no edge slip,
  /// rest speed): the "mean map" of the physics, for tests and plots.
  Measurement noise_free(Point2 state) const;

  /// 0..1: how much a fingertip of a thumb at `material_position` rides the feature's rim
  /// (cos^2 window of its distance to edge_radius, half-width edge_band + tip_radius; max over fingers).
  double edge_drag_weight(Point2 material_position) const;

  /// Computes the measurement of one sample (used by SwipeGenerator); adds noise from `rng` unless null.
  void measure(Point2 material_position, double speed, const std::array<double, kFingers>& squeeze,
               const std::array<int, kFingers>& edge_state, Rng* rng, double* z, SampleTruth* truth) const;

 private:
  SimConfig config_;
  std::uint64_t seed_;
  DayDrift drift_;
  Material material_;
  HandModel hand_;
  ChannelLayout channels_;
};

struct SimulatedData {
  Corpus train;
  Corpus test;
};

/// Simulates the training corpus and the test scan of one run. Same (config, seed) -> identical data.
SimulatedData simulate(const SimConfig& config, std::uint64_t seed);

/// The seed of a run's day-B drift draws (DriftConfig::seed) from the run seed.
std::uint64_t drift_seed(std::uint64_t run_seed);

/// Deterministic seed of an independent stream (SplitMix64 of the inputs).
std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0, std::uint64_t c = 0);

}  // namespace hapticloc::sim
