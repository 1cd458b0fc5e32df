#pragma once
// Gaussian motion model of Eq. 3: x_{t+1} = x_t + u_t + w, w ~ N(0, Q), Q = diag(q) (length^2).
// u_t is the change of hand position between log rows, which for a fixtured or grasped material
// equals the thumb's displacement in the material frame. The default of q lives in FilterConfig.
#include <cstddef>

#include "hapticloc/core/random.hpp"
#include "hapticloc/core/types.hpp"

namespace hapticloc {

struct GaussianMotionModel {
  double q_var = 0.0;  ///< Q = diag(q_var), >= 0

  /// Moves the n states `xy` (interleaved x, y) by u and adds N(0, Q) noise: 2n draws of one
  /// NormalStream from rng, x then y of each state. Allocates nothing.
  void predict(double* xy, std::size_t n, Point2 u, FastRng& rng) const;
};

}  // namespace hapticloc
