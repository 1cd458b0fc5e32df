#pragma once
// Gaussian motion model of Eq. 3: x_{t+1} = x_t + u_t + w, w ~ N(0, Q), Q = diag(q) (inches^2).
// u_t is the change of hand position between log rows, which for a fixtured or grasped material
// equals the thumb's displacement in the material frame.
#include "hapticloc/core/types.hpp"

namespace hapticloc {

struct GaussianMotionModel {
  double q_var = 0.0004;  ///< Q = diag(q_var), inches^2 (paper: 0.0004)

  /// Moves every row of `particles` by u and adds N(0, Q) noise drawn from rng.
  void predict(StateMatrix& particles, Point2 u, Rng& rng) const;
};

}  // namespace hapticloc
