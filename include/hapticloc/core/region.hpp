#pragma once
// The on-feature region of Section IV-A (a manually defined part of the material plane) and the
// hand description used by Eq. 11: where each tactile sensor sits relative to the thumb.
#include <map>
#include <string>
#include <vector>

#include "hapticloc/core/types.hpp"

namespace hapticloc {

/// Union of discs and boxes in the material plane (inches). Empty region contains nothing.
struct Region {
  struct Disc { Point2 center; double radius = 0.0; };
  std::vector<Disc> discs;
  std::vector<Box2> boxes;
  bool empty() const { return discs.empty() && boxes.empty(); }
  bool contains(Point2 p) const;
};

/// Sensor offsets from the thumb tip in the material plane (inches): A(x) = x + offset("index_tip").
/// Keys are the tactile sensor names used in `tact.<sensor>.<k>` columns.
struct HandGeometry {
  std::map<std::string, Point2> sensor_offsets;
  bool has(const std::string& sensor) const { return sensor_offsets.count(sensor) != 0; }
};

}  // namespace hapticloc
