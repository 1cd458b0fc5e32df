#pragma once
// Corpora "from another generator" for the benchmark matrix (issue 8, docs/performance.md): not the
// swipe simulator's physics, but a training raster and a test log of swipes over a patch of any
// extent, with any number of proprioceptive and tactile channels, any length unit and any value
// scale. Every channel is a smooth random field (a few plane waves per channel, wavelengths in
// inches) plus a disc-shaped feature seen by each tactile sensor at its own offset from the thumb
// (Eq. 11), plus iid Gaussian noise. The sidecar carries the on-feature region and the hand offsets,
// so every registered model, the on/off hybrid (Eq. 10-12) included, can be built on it.
// In memory lengths are inches (as read_corpus returns them); write_synthetic() writes the CSV and
// sidecar in config.unit. Deterministic: same (config, seed) -> identical corpora.
#include <cstdint>
#include <string>

#include "hapticloc/io/corpus.hpp"

namespace hapticloc::sim {

struct SyntheticCorpusConfig {
  double extent_x = 2.25;            ///< training states cover [0, extent_x] x [0, extent_y], inches
  double extent_y = 2.25;
  std::size_t pairs = 25000;         ///< training rows (state-measurement pairs)
  std::size_t proprio_channels = 3;  ///< prop.c0 .. prop.c<n-1>; 0 allowed (tactile models only)
  std::size_t tactile_sensors = 2;   ///< tact.s0 .. tact.s<m-1>
  std::size_t channels_per_sensor = 8;  ///< tact.s<j>.0 .. ; sensors * channels_per_sensor >= 1
  std::string unit = "inch";         ///< length unit of the written files (inch, in, mm, cm, m)
  double value_scale = 1.0;          ///< every channel value is value_offset + value_scale * field
  double value_offset = 0.0;
  double noise = 0.02;               ///< iid noise std, in field units (fields have amplitude ~0.3)
  std::size_t test_swipes = 10;      ///< swipes of the test log, laterally spread over the feature
  double sample_spacing = 0.011;     ///< distance between test samples along a swipe, inches
  double speed = 1.3;                ///< inches per second: t advances by sample_spacing / speed
};

struct SyntheticData {
  Corpus train;  ///< `pairs` rows with states, raster of swipes along +x
  Corpus test;   ///< test_swipes swipes through the feature, with ground-truth states
};

/// Throws ConfigError naming the first invalid field (non-positive extent, pairs < 2, no tactile
/// channel, more than 64 tactile channels, unknown unit, non-finite scale or offset, ...).
void validate(const SyntheticCorpusConfig& config);

/// Generates the training corpus and the test log. Sidecar: unit = config.unit (lengths in memory
/// are inches nonetheless), feature "disc" with centre, radius, on_feature disc and hand offsets.
SyntheticData synthetic_corpus(const SyntheticCorpusConfig& config, std::uint64_t seed);

/// Writes `corpus` to CSV `path` and its sidecar `path.json` with every length (hand_x, hand_y, x, y,
/// feature centre and radius, on-feature region, hand offsets) in `unit`, the sidecar saying so.
void write_synthetic(const std::string& path, const Corpus& corpus, const std::string& unit);

}  // namespace hapticloc::sim
