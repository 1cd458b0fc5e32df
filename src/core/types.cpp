#include "hapticloc/core/types.hpp"

#include <cmath>

namespace hapticloc {

double norm(Point2 p) { return std::hypot(p.x, p.y); }

Box2 bounding_box(const StateMatrix& states) {
  if (states.rows() == 0) return {};
  return {states.col(0).minCoeff(), states.col(1).minCoeff(), states.col(0).maxCoeff(), states.col(1).maxCoeff()};
}

}  // namespace hapticloc
