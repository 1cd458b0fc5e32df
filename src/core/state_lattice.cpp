#include "hapticloc/core/state_lattice.hpp"

namespace hapticloc {

std::optional<StateLattice> StateLattice::covering(const Box2& box, double h, double margin, double max_nodes) {
  if (!(h > 0.0) || !std::isfinite(h) || !(margin >= 0.0) || !std::isfinite(margin)) return std::nullopt;
  const double x0 = std::floor((box.x_min - margin) / h), x1 = std::ceil((box.x_max + margin) / h);
  const double y0 = std::floor((box.y_min - margin) / h), y1 = std::ceil((box.y_max + margin) / h);
  if (!std::isfinite(x0 + x1 + y0 + y1)) return std::nullopt;
  // Index range kept well inside long and the 32-bit node indices the models store.
  constexpr double kMaxIndex = 1e9;
  if (!(std::abs(x0) < kMaxIndex && std::abs(x1) < kMaxIndex && std::abs(y0) < kMaxIndex && std::abs(y1) < kMaxIndex))
    return std::nullopt;
  const double nx = x1 - x0 + 1.0, ny = y1 - y0 + 1.0;
  if (nx < 2.0 || ny < 2.0 || !(nx * ny <= max_nodes)) return std::nullopt;
  StateLattice l;
  l.spacing = h;
  l.ix0 = static_cast<long>(x0);
  l.iy0 = static_cast<long>(y0);
  l.nx = static_cast<long>(nx);
  l.ny = static_cast<long>(ny);
  return l;
}

}  // namespace hapticloc
