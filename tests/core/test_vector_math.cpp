#include "hapticloc/core/vector_math.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

namespace hapticloc {
namespace {

// Distance in units in the last place between two finite values of one type.
template <class T>
double ulps(T a, T b) {
  if (a == b) return 0.0;
  const T scale = std::max(std::abs(a), std::abs(b));
  return std::abs(static_cast<double>(a) - static_cast<double>(b)) /
         (static_cast<double>(scale) * static_cast<double>(std::numeric_limits<T>::epsilon()));
}

// The glibc and Eigen versions both claim a few ulp; 8 leaves room and still catches a wrong lane,
// a swapped function or an unpadded tail (those are off by far more).
constexpr double kMaxUlps = 8.0;

TEST(VectorMath, ExpLogSinCosAgreeWithLibmToAFewUlps) {
  std::vector<float> xf;
  std::vector<double> xd, pos;
  for (int i = 0; i < 4001; ++i) {  // odd length: every tail size is met below
    xf.push_back(-80.0f + 0.02f * static_cast<float>(i));     // the mixture's range, exp(-80) .. exp(0)
    xd.push_back(-745.0 + 0.1862 * static_cast<double>(i));   // the weights' range
    // Box-Muller's u1 in (0, 1] has 52 bits, so log sees [2^-52, 1]; a margin on both sides. Not
    // subnormals: Eigen 3.4's log is wrong there (vector_math.hpp), and nothing here feeds it one.
    pos.push_back(std::ldexp(1.0 + 0.37 * i / 4001.0, -60 + i / 60));
  }
  for (std::size_t n : {std::size_t{1}, std::size_t{7}, std::size_t{8}, std::size_t{9}, xf.size()}) {
    std::vector<float> f(xf.begin(), xf.begin() + static_cast<long>(n));
    exp_inplace(f.data(), n);
    for (std::size_t i = 0; i < n; ++i) ASSERT_LE(ulps(f[i], std::exp(xf[i])), kMaxUlps) << "expf(" << xf[i] << ")";
    std::vector<double> d(xd.begin(), xd.begin() + static_cast<long>(n));
    exp_inplace(d.data(), n);
    for (std::size_t i = 0; i < n; ++i) {
      if (!(std::exp(xd[i]) > std::numeric_limits<double>::min())) continue;  // ulps: normal results only
      ASSERT_LE(ulps(d[i], std::exp(xd[i])), kMaxUlps) << "exp(" << xd[i] << ")";
    }
    std::vector<double> l(pos.begin(), pos.begin() + static_cast<long>(n));
    log_inplace(l.data(), n);
    for (std::size_t i = 0; i < n; ++i) ASSERT_LE(ulps(l[i], std::log(pos[i])), kMaxUlps) << "log(" << pos[i] << ")";
  }
  std::vector<float> a, s, c;
  for (int i = 0; i < 1001; ++i) a.push_back(6.2831853f * static_cast<float>(i) / 1001.0f);  // Box-Muller's angles
  s.resize(a.size());
  c.resize(a.size());
  sin_cos(a.data(), s.data(), c.data(), a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    // Absolute near the zeros of sin and cos, where relative ulps are meaningless.
    ASSERT_NEAR(s[i], std::sin(a[i]), 4e-7f) << "sin(" << a[i] << ")";
    ASSERT_NEAR(c[i], std::cos(a[i]), 4e-7f) << "cos(" << a[i] << ")";
  }
}

TEST(VectorMath, AValueDoesNotDependOnWhereItSitsInTheArray) {
  std::vector<double> base;
  for (int i = 0; i < 37; ++i) base.push_back(-3.0 + 0.173 * i);
  std::vector<double> all = base;
  exp_inplace(all.data(), all.size());
  for (std::size_t off = 0; off < base.size(); ++off) {
    for (std::size_t len = 1; off + len <= base.size(); len += 5) {
      std::vector<double> part(base.begin() + static_cast<long>(off), base.begin() + static_cast<long>(off + len));
      exp_inplace(part.data(), len);
      for (std::size_t i = 0; i < len; ++i)
        ASSERT_EQ(std::memcmp(&part[i], &all[off + i], sizeof(double)), 0) << "offset " << off << " length " << len;
    }
  }
}

}  // namespace
}  // namespace hapticloc
