#include "hapticloc/core/region.hpp"

namespace hapticloc {

bool Region::contains(Point2 p) const {
  for (const auto& d : discs)
    if (norm(p - d.center) <= d.radius) return true;
  for (const auto& b : boxes)
    if (b.contains(p)) return true;
  return false;
}

}  // namespace hapticloc
