#pragma once
// What is known about the material and the hand a map was trained on (Section IV-A): the feature,
// its on-feature region (Eq. 10-12), the sensor offsets of Eq. 11 and the swipe direction the curves
// are aligned with. A domain value held by HapticMap; io converts sidecars into it (io/sidecar.hpp),
// so nothing below io knows the file format. Lengths in inches, material frame.
#include <optional>
#include <string>

#include "hapticloc/core/region.hpp"
#include "hapticloc/core/types.hpp"

namespace hapticloc {

struct MaterialInfo {
  std::string feature;                   ///< feature name (informational), e.g. "bump"
  std::optional<Point2> feature_center;  ///< inches
  std::optional<double> feature_radius;  ///< inches; half the feature's outer extent
  Point2 swipe_direction{1.0, 0.0};      ///< unit vector of thumb travel
  Region on_feature;                     ///< empty if not given
  std::optional<HandGeometry> hand;      ///< sensor offsets from the thumb
  /// Unit the source data was recorded in (informational: every length above is in inches).
  std::string unit = "inch";
  /// Provenance the library does not interpret (e.g. simulator parameters, seed), as serialized
  /// text, so that a map saved from this value carries it unchanged. Empty if none.
  std::string provenance;
};

}  // namespace hapticloc
