#pragma once
// The material patch: one feature plus smooth friction/stiffness fields over the whole plane.
// The fields are sums of plane waves drawn once per run (from the run seed), so they are repeatable
// between the training and test scans of one run — the "subtle pre-feature tactile variation" of
// Section IV. Immutable after construction; const methods are thread-safe.
#include <vector>

#include "hapticloc/core/types.hpp"
#include "hapticloc/sim/feature.hpp"
#include "hapticloc/sim/sim_config.hpp"

namespace hapticloc::sim {

/// What a fingertip contact sees at one point (material frame, inches).
struct SurfacePoint {
  double height = 0.0;
  Point2 gradient;
  double friction = 0.0;   ///< Coulomb coefficient
  double stiffness = 1.0;  ///< relative contact stiffness (scales the normal load)
};

class Material {
 public:
  Material(Feature feature, const MaterialConfig& config, Rng& rng);

  const Feature& feature() const { return feature_; }
  SurfacePoint at(Point2 p) const;
  /// Relative variation fields (dimensionless, rms ~1) before scaling: friction, stiffness.
  double friction_field(Point2 p) const;
  double stiffness_field(Point2 p) const;

 private:
  struct Wave {
    double kx, ky, phase, amplitude;
  };
  static double sum_waves(const std::vector<Wave>& waves, Point2 p);

  Feature feature_;
  MaterialConfig config_;
  std::vector<Wave> friction_waves_;
  std::vector<Wave> stiffness_waves_;
};

}  // namespace hapticloc::sim
