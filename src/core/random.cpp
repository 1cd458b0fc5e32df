#include "hapticloc/core/random.hpp"

#include <Eigen/Core>
#include <numbers>

namespace hapticloc {

void fill_standard_normal(FastRng& rng, double* out, std::size_t n) {
  // Box-Muller on batches of 64 pairs: uniforms drawn serially (cheap), the transcendental part in
  // Eigen's packet math. Both outputs of a pair are used, so n draws cost n/2 pairs.
  constexpr Eigen::Index kBatch = 64;
  Eigen::Array<double, kBatch, 1> u1, r;
  Eigen::Array<float, kBatch, 1> a;
  std::size_t done = 0;
  while (done < n) {
    const std::size_t pairs = std::min<std::size_t>(kBatch, (n - done + 1) / 2);
    for (std::size_t i = 0; i < pairs; ++i) {
      u1[static_cast<Eigen::Index>(i)] = rng.uniform_open0();
      // The angle in float: Eigen vectorizes float sin/cos (not double); 24 bits of angle are
      // far finer than any use of the draws.
      a[static_cast<Eigen::Index>(i)] = static_cast<float>(2.0 * std::numbers::pi * rng.uniform());
    }
    r = (-2.0 * u1.log()).sqrt();
    // Evaluated in float first (a cast inside the expression would make Eigen fall back to scalar cos).
    const Eigen::Array<float, kBatch, 1> cf = a.cos(), sf = a.sin();
    const Eigen::Array<double, kBatch, 1> c = r * cf.cast<double>(), s = r * sf.cast<double>();
    for (std::size_t i = 0; i < pairs && done < n; ++i) {
      out[done++] = c[static_cast<Eigen::Index>(i)];
      if (done < n) out[done++] = s[static_cast<Eigen::Index>(i)];
    }
  }
}

}  // namespace hapticloc
