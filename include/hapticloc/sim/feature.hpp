#pragma once
// The feature library of the simulator: a haptic feature (bump, snap, grommet; Fig. 4) as a height
// field h(p) over the material plane, built from a few analytic radial elements, plus how its
// surface differs from the surrounding material (friction, stiffness, flexibility).
// Units: inches, p in the material frame. Value type; const methods are thread-safe.
#include <string>
#include <vector>

#include "hapticloc/core/types.hpp"

namespace hapticloc::sim {

/// One analytic piece of a height field, centred at the feature centre + `offset`. Profiles are C1
/// (smootherstep / cosine edges), so the gradient is continuous and the tactile slope response smooth.
struct FeatureElement {
  enum class Kind {
    Plateau,  ///< height for r < r0, smooth fall to 0 over [r0, r1]
    Ring,     ///< cos^2 ridge of `height` at radius r0, half-width r1
    Dome,     ///< height * (1 - (r/r0)^2)^2 for r < r0
    Ripples,  ///< concentric ridges: height * (1 - cos(2 pi r / r1)) / 2, tapered to 0 at r0
    Tilt,     ///< planar tilt (slope.x, slope.y) inside r0, tapered to 0 over [r0, r1]
  };
  Kind kind = Kind::Plateau;
  double height = 0.0;   ///< inches (for Tilt: unused)
  double r0 = 0.0;       ///< inches
  double r1 = 0.0;       ///< inches
  Point2 offset;         ///< from the feature centre, inches
  Point2 slope;          ///< Tilt only: dh/dx, dh/dy

  static FeatureElement plateau(double height, double r_top, double r_foot, Point2 offset = {});
  static FeatureElement ring(double height, double radius, double half_width, Point2 offset = {});
  static FeatureElement dome(double height, double radius, Point2 offset = {});
  static FeatureElement ripples(double height, double r_max, double wavelength, Point2 offset = {});
  static FeatureElement tilt(Point2 slope, double r_flat, double r_foot, Point2 offset = {});

  /// Adds this element's height and gradient at `d` (position relative to the feature centre).
  void accumulate(Point2 d, double& h, Point2& grad) const;
};

struct Feature {
  std::string name;
  Point2 center;               ///< material frame, inches (deliberately not a round number)
  double outer_radius = 0.5;   ///< half the outer extent, inches (sidecar feature_radius)
  /// Where a fingertip skirting the feature stochastically stays on or slides off (Section III-A):
  /// fingertip centres within `edge_band` of `edge_radius` are affected.
  double edge_radius = 0.46;
  double edge_band = 0.14;
  double friction_factor = 1.0;   ///< friction on the feature relative to the material
  double stiffness_factor = 1.0;  ///< contact stiffness on the feature relative to the material
  /// How much a harder squeeze flattens the feature: h_eff = h * (1 - flex * (squeeze - 1)).
  double flex = 0.0;
  std::vector<FeatureElement> elements;

  /// Surface height above the material plane (inches) and its gradient at p (material frame).
  double height(Point2 p) const;
  void height_and_gradient(Point2 p, double& h, Point2& grad) const;
  /// Smooth 0..1 weight of being on the feature (1 inside outer_radius, 0 beyond it + 0.05 in).
  double on_weight(Point2 p) const;

  /// Flexible plastic bump (Fig. 4a): ~1.0 in outer diameter, flat top (the recess seen from the
  /// finger side, ~0.85 in across), steep rim between r = 0.42 and 0.5 in.
  static Feature bump();
  /// Snap in fabric (Fig. 4b): ~0.86 in across, informative everywhere inside: tilted cap with
  /// concentric ridges, a central stud, a socket rim.
  static Feature snap();
  /// Grommet in fabric (Fig. 4c): narrow ring ~0.1 in wide at radius ~0.3 in around a hole.
  static Feature grommet();
};

/// "bump", "snap", "grommet".
std::vector<std::string> feature_names();
/// Throws ConfigError listing the valid names.
Feature feature_by_name(const std::string& name);

}  // namespace hapticloc::sim
