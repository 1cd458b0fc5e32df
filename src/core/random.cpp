#include "hapticloc/core/random.hpp"

#include <Eigen/Core>
#include <numbers>

namespace hapticloc {

void fill_standard_normal(FastRng& rng, double* out, std::size_t n) {
  // Box-Muller on batches of 64 pairs: uniforms drawn serially (cheap), the transcendental part in
  // Eigen's packet math. Both outputs of a pair are used, so n draws cost n/2 pairs.
  constexpr Eigen::Index kBatch = 64;
  Eigen::Array<double, kBatch, 1> u1, u2, r, a;
  std::size_t done = 0;
  while (done < n) {
    const std::size_t pairs = std::min<std::size_t>(kBatch, (n - done + 1) / 2);
    for (std::size_t i = 0; i < pairs; ++i) {
      u1[static_cast<Eigen::Index>(i)] = rng.uniform_open0();
      u2[static_cast<Eigen::Index>(i)] = rng.uniform();
    }
    r = (-2.0 * u1.log()).sqrt();
    a = (2.0 * std::numbers::pi) * u2;
    const Eigen::Array<double, kBatch, 1> c = r * a.cos(), s = r * a.sin();
    for (std::size_t i = 0; i < pairs && done < n; ++i) {
      out[done++] = c[static_cast<Eigen::Index>(i)];
      if (done < n) out[done++] = s[static_cast<Eigen::Index>(i)];
    }
  }
}

}  // namespace hapticloc
