#pragma once
// Runs a particle filter over a log row by row, as on the robot: the action is the change of hand
// position between rows, the filter restarts from the prior when `swipe` (or `scan`) changes (the
// paper's test scans), and a row with a non-finite channel only predicts and is counted.
// The runtime a robot process links: filter layer only (no simulator, no evaluation).
#include <cstdint>
#include <optional>

#include "hapticloc/filter/particle_filter.hpp"
#include "hapticloc/io/log_reader.hpp"

namespace hapticloc {

struct LocalizerOptions {
  FilterConfig filter;
  bool keep_belief_across_swipes = false;  ///< multi-swipe tasks: do not reset at a new swipe
};

/// Seed of one swipe's filter, derived from the run seed (SplitMix64 mixing).
std::uint64_t swipe_seed(std::uint64_t run_seed, long scan, long swipe);

class Localizer {
 public:
  Localizer(MeasurementModelPtr model, Box2 prior, LocalizerOptions options);

  struct Output {
    Estimate estimate;
    bool skipped = false;   ///< the row's measurement was not finite: prediction only
    bool reset = false;     ///< the filter restarted from the prior at this row
  };
  Output process(const LogRow& row);

  std::size_t skipped_rows() const { return skipped_; }
  const ParticleFilter& filter() const { return filter_; }

 private:
  ParticleFilter filter_;
  LocalizerOptions options_;
  std::optional<LogRow> previous_;
  std::size_t skipped_ = 0;
};

}  // namespace hapticloc
