#include "hapticloc/core/log_math.hpp"

#include <cmath>
#include <limits>

namespace hapticloc {

double log_sum_exp(std::span<const double> v) {
  constexpr double kNegInf = -std::numeric_limits<double>::infinity();
  double m = kNegInf;
  for (double x : v)
    if (x > m) m = x;  // NaN compares false: ignored
  if (m == kNegInf) return kNegInf;
  if (std::isinf(m)) return m;  // +inf dominates
  double s = 0.0;
  for (double x : v)
    if (x > kNegInf) s += std::exp(x - m);
  return m + std::log(s);
}

}  // namespace hapticloc
