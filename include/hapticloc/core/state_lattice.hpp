#pragma once
// A square lattice over the state plane: nodes at integer multiples of `spacing`, (ix0 + i, iy0 + j)
// * spacing for 0 <= i < nx, 0 <= j < ny, stored row-major (j * nx + i). Every model that evaluates
// on a lattice uses this one type, so node positions agree between models of the same spacing.
// A value type; lengths in the map's units.
#include <cmath>
#include <cstddef>
#include <optional>

#include "hapticloc/core/types.hpp"

namespace hapticloc {

struct StateLattice {
  double spacing = 0.0;  ///< h > 0 for a valid lattice
  long ix0 = 0, iy0 = 0;
  long nx = 0, ny = 0;

  /// The lattice of spacing h whose nodes cover `box` grown by `margin` on every side. Returns
  /// nullopt if h is not positive and finite, or the box is not finite, or it would have more than
  /// `max_nodes` nodes.
  static std::optional<StateLattice> covering(const Box2& box, double h, double margin, double max_nodes);

  bool valid() const { return spacing > 0.0 && nx > 0 && ny > 0; }
  std::size_t nodes() const { return static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny); }
  std::size_t index(long i, long j) const { return static_cast<std::size_t>(j) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(i); }
  Point2 node(long i, long j) const {
    return {static_cast<double>(ix0 + i) * spacing, static_cast<double>(iy0 + j) * spacing};
  }

  /// Bilinear cell of x: lower-left node (i, j) with 0 <= i < nx - 1, 0 <= j < ny - 1, and the
  /// fractions (fx, fy) in [0, 1] of x within that cell. False if x is not inside the lattice's
  /// hull (or not finite).
  bool locate(Point2 x, long& i, long& j, double& fx, double& fy) const {
    double gx = x.x / spacing - static_cast<double>(ix0);
    double gy = x.y / spacing - static_cast<double>(iy0);
    // Points on the hull's edge may land a rounding error outside it.
    constexpr double kEdge = 1e-9;
    if (gx < 0.0 && gx > -kEdge) gx = 0.0;
    if (gy < 0.0 && gy > -kEdge) gy = 0.0;
    if (gx > static_cast<double>(nx - 1) && gx < static_cast<double>(nx - 1) + kEdge) gx = static_cast<double>(nx - 1);
    if (gy > static_cast<double>(ny - 1) && gy < static_cast<double>(ny - 1) + kEdge) gy = static_cast<double>(ny - 1);
    if (!(gx >= 0.0) || !(gy >= 0.0) || !(gx <= static_cast<double>(nx - 1)) || !(gy <= static_cast<double>(ny - 1)))
      return false;
    const double cx = std::min(std::floor(gx), static_cast<double>(nx - 2));
    const double cy = std::min(std::floor(gy), static_cast<double>(ny - 2));
    i = static_cast<long>(cx);
    j = static_cast<long>(cy);
    fx = gx - cx;
    fy = gy - cy;
    return nx >= 2 && ny >= 2;
  }
};

}  // namespace hapticloc
