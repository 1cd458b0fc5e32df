#pragma once
// The simulated R2 hand (Section II-B, III-C, III-D). State is the thumb-tip position in the
// material frame (inches). The index and middle fingertips press against the thumb through the
// material at fixed in-plane offsets; their torque-controlled proximal joints let them ride over
// the surface, displaced away from the thumb by the height under their contact patch.
// Proprioception: the three pairwise fingertip distances. Tactile: each fingertip load cell maps
// the contact load linearly to 8 strain-gauge signals (fixed gauge matrix and offset from the
// calibration seed), normalized to unit norm every timestep.
// Immutable after construction; const methods are thread-safe.
#include <array>
#include <string>

#include "hapticloc/core/region.hpp"
#include "hapticloc/core/types.hpp"
#include "hapticloc/sim/material.hpp"
#include "hapticloc/sim/sim_config.hpp"

namespace hapticloc::sim {

enum class Finger { Index = 0, Middle = 1 };
inline constexpr int kFingers = 2;
inline constexpr int kGauges = 8;   ///< strain-gauge signals per load cell
inline constexpr int kLoads = 8;    ///< load components the gauges respond to

/// Tactile sensor names, as in `tact.<sensor>.<k>` and the sidecar's HandGeometry.
const char* sensor_name(Finger f);

/// The load on one fingertip: contact force (N) in the material frame (x along the swipe, z away
/// from the thumb), torque about the cap centre (N in), and two second-order terms.
struct ContactLoad {
  std::array<double, kLoads> v{};  ///< Fx, Fy, Fz, Tx, Ty, Tz, Fz^2/F0, F0 |grad h|^2 (scaled)
};

/// Per-swipe, per-finger conditions (drawn by the swipe generator).
struct FingerCondition {
  double squeeze = 1.0;  ///< relative squeeze (torque-controller error)
};

class HandModel {
 public:
  explicit HandModel(const HandConfig& config);

  const HandConfig& config() const { return config_; }
  /// In-plane offset of a fingertip contact point from the thumb tip.
  Point2 offset(Finger f) const;
  /// Sensor offsets keyed by sensor name ("index_tip", "middle_tip").
  HandGeometry geometry() const;

  /// Height, slope, friction and stiffness averaged over the contact patch centred at `tip`
  /// (pressure-weighted quadrature over a disc of radius tip_radius).
  SurfacePoint contact(const Material& material, Point2 tip) const;

  /// 3-D fingertip position relative to the thumb tip (x, y in the material plane, z away from the
  /// thumb) for a contact of height `height` (already flattened by the squeeze).
  std::array<double, 3> fingertip(Finger f, double height, double squeeze) const;
  /// d_index_middle, d_index_thumb, d_middle_thumb from the two fingertips' contact heights.
  std::array<double, 3> distances(const std::array<double, 2>& heights,
                                  const std::array<double, 2>& squeeze) const;

  /// Load on a fingertip sliding along +x at `speed` (in/s) over `surface` (contact-patch average).
  ContactLoad load(const SurfacePoint& surface, double squeeze, double speed) const;
  /// Noise-free raw gauge signals G * load + offset of one load cell.
  std::array<double, kGauges> gauges(Finger f, const ContactLoad& load) const;
  /// rms of the noise-free gauge signals at rest on a flat surface (scale of the gauge noise).
  double gauge_rms(Finger f) const { return gauge_rms_[static_cast<int>(f)]; }
  /// The fixed gauge matrix (row-major 8 x 8) of a finger's load cell.
  const std::array<double, kGauges * kLoads>& gauge_matrix(Finger f) const {
    return gauge_matrix_[static_cast<int>(f)];
  }

 private:
  HandConfig config_;
  std::array<std::array<double, kGauges * kLoads>, kFingers> gauge_matrix_{};
  std::array<std::array<double, kGauges>, kFingers> gauge_offset_{};
  std::array<double, kFingers> gauge_rms_{};
  std::array<Point2, 19> patch_points_{};
  std::array<double, 19> patch_weights_{};
};

/// Normalizes `v` to unit norm in place (as R2 does every timestep); a zero vector stays zero.
void normalize_unit(std::array<double, kGauges>& v);

}  // namespace hapticloc::sim
