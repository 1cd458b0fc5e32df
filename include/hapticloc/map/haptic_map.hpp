#pragma once
// The haptic map of Section III-A: the training corpus (state, measurement pairs) with a neighbour
// index over states and tables the models reuse. Built once, then shared const (thread-safe).
#include <memory>
#include <optional>
#include <string>

#include "hapticloc/core/channels.hpp"
#include "hapticloc/core/material_info.hpp"
#include "hapticloc/core/types.hpp"
#include "hapticloc/io/corpus.hpp"
#include "hapticloc/map/fitted_parameters.hpp"
#include "hapticloc/map/neighbor_index.hpp"

namespace hapticloc {

struct MapConfig {
  MapConfig() = default;
  MapConfig(std::size_t k_) : k(k_) {}  // NOLINT: MapConfig{k} as before the fitted parameters
  std::size_t k = 30;  ///< neighbourhood size of Eq. 4-7 (validated against the corpus size)
  /// Parameters fitted to the corpus (`hapticloc fit`); absent in a map from `train` or format version 1:
  /// then the paper's defaults apply.
  std::optional<FittedParameters> fitted;
};

class HapticMap {
 public:
  /// Validates the corpus (non-empty, has states, finite values, k <= size, states not all
  /// identical) and builds the index. Throws InputError naming corpus.source.
  static std::shared_ptr<const HapticMap> build(const Corpus& corpus, MapConfig config = {});

  const StateMatrix& states() const { return states_; }
  const MeasurementMatrix& measurements() const { return z_; }
  const ChannelLayout& channels() const { return channels_; }
  const NeighborIndex& index() const { return index_; }
  /// The material and hand the corpus describes (from its sidecar).
  const MaterialInfo& meta() const { return meta_; }
  const MapConfig& config() const { return config_; }
  const std::string& source() const { return source_; }
  std::size_t size() const { return static_cast<std::size_t>(states_.rows()); }
  Box2 bounds() const { return bounds_; }
  /// Per-channel standard deviation over the whole corpus (for scale-free covariance floors).
  const Eigen::VectorXd& channel_std() const { return channel_std_; }
  /// Swipe id of each training row (one id per (scan, swipe) pair, 0, 1, ... in order of first
  /// appearance), for analyses per swipe.
  const std::vector<long>& swipe_ids() const { return swipe_ids_; }

  HapticMap(StateMatrix states, MeasurementMatrix z, ChannelLayout channels, MaterialInfo meta, MapConfig config,
            std::string source, std::vector<long> swipe_ids);

 private:
  StateMatrix states_;
  MeasurementMatrix z_;
  ChannelLayout channels_;
  MaterialInfo meta_;
  MapConfig config_;
  std::string source_;
  std::vector<long> swipe_ids_;
  NeighborIndex index_;
  Box2 bounds_;
  Eigen::VectorXd channel_std_;
};

}  // namespace hapticloc
