#include "hapticloc/core/region.hpp"

#include <cmath>

namespace hapticloc {

bool Region::contains(Point2 p) const {
  for (const auto& d : discs) {
    // Squared distances decide all but a thin band around the rim, where hypot (what norm() is)
    // decides as before: the answer is the same, without a libm call per test (the on/off model
    // asks at every node it evaluates).
    // (Only in a range where neither square overflows nor the radius's underflows.)
    const double dx = p.x - d.center.x, dy = p.y - d.center.y;
    const double d2 = dx * dx + dy * dy, r2 = d.radius * d.radius;
    if (d.radius >= 1e-100 && d.radius <= 1e100 && std::abs(dx) <= 1e100 && std::abs(dy) <= 1e100) {
      if (d2 < r2 * (1.0 - 1e-9)) return true;
      if (d2 > r2 * (1.0 + 1e-9)) continue;
    }
    if (norm(p - d.center) <= d.radius) return true;
  }
  for (const auto& b : boxes)
    if (b.contains(p)) return true;
  return false;
}

}  // namespace hapticloc
