#pragma once
// Gaussian motion model of Eq. 3: x_{t+1} = x_t + u_t + w, w ~ N(0, Q), Q = diag(q) (length^2).
// u_t is the change of hand position between log rows, which for a fixtured or grasped material
// equals the thumb's displacement in the material frame. The default of q lives in FilterConfig.
#include <cstddef>
#include <cstdint>

#include "hapticloc/core/random.hpp"
#include "hapticloc/core/types.hpp"

namespace hapticloc {

struct GaussianMotionModel {
  double q_var = 0.0;  ///< Q = diag(q_var), >= 0

  /// Moves the n states `xy` (interleaved x, y) by u and adds N(0, Q) noise drawn from rng.
  /// `noise` is scratch of at least 2n doubles.
  void predict(double* xy, std::size_t n, Point2 u, FastRng& rng, double* noise) const;

  /// The same for n rows of which the first `gathered` are resampled on the way: row i < gathered
  /// is src's row pick[i] moved (into xy), the others xy's own. The same noise and values as the
  /// copy followed by predict(), with one pass over the states instead of two.
  void predict_gathered(const double* src, const std::uint32_t* pick, std::size_t gathered, double* xy,
                        std::size_t n, Point2 u, FastRng& rng, double* noise) const;
};

}  // namespace hapticloc
