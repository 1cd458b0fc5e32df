#pragma once
// Limits that keep every command bounded in time and memory on hostile input (docs/errors.md,
// "Limits"). Each is checked before anything of that size is allocated, with a message naming it.
#include <cstddef>
#include <cstdint>

namespace hapticloc::limits {

/// Largest |coordinate| accepted for a state, hand position or sidecar length, in inches (25 km):
/// far beyond any material, small enough that squares and differences never overflow.
inline constexpr double kMaxCoordinate = 1e6;
/// Largest |scan| and |swipe| id.
inline constexpr long kMaxScanOrSwipe = 1'000'000'000L;
/// Measurement channels in one file (columns prop.* and tact.*).
inline constexpr std::size_t kMaxChannels = 4096;
/// Channels in one channel group of a model (the proprioceptive channels, or one tactile sensor):
/// a local Gaussian costs O(d^2) memory and O(d^3) time per evaluation.
inline constexpr std::size_t kMaxChannelsPerGroup = 128;
/// Neighbours of the local Gaussians (Eq. 4-7) and of the Eq. 6 mean of `analyze`.
inline constexpr std::size_t kMaxK = 1000;
/// Particles of one filter.
inline constexpr std::size_t kMaxParticles = 10'000'000;
// The state lattice's nodes and memory: kMaxLatticeNodes, kMaxLatticeBytes in models/model_registry.hpp.
/// Points of a `query --grid` or cells of an `analyze --grid`.
inline constexpr double kMaxGridPoints = 4e6;
/// Bins of an evaluation curve.
inline constexpr double kMaxCurveBins = 1e6;
/// Nesting depth of a JSON sidecar, simulator config or the sidecar embedded in a map.
inline constexpr int kMaxJsonDepth = 64;

}  // namespace hapticloc::limits
