#include "hapticloc/core/random.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace hapticloc {
namespace {

TEST(FastRng, ReproducibleFromItsSeedAndStreamsDiffer) {
  FastRng a(7), b(7), c(8), s0(7, 0), s1(7, 1);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a(), b());
  int same = 0;
  for (int i = 0; i < 100; ++i) same += c() == a();
  EXPECT_EQ(same, 0);
  same = 0;
  for (int i = 0; i < 100; ++i) same += s0() == s1();
  EXPECT_EQ(same, 0);
}

TEST(FastRng, UniformsHaveTheRightMoments) {
  FastRng r(3);
  const int n = 200000;
  double s = 0, s2 = 0, lo = 1, hi = 0;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    s += u;
    s2 += u * u;
    lo = std::min(lo, u);
    hi = std::max(hi, u);
  }
  // Standard errors: mean 1/sqrt(12 n) = 6.5e-4, second moment ~6.7e-4; 5 sigma tolerances.
  EXPECT_NEAR(s / n, 0.5, 0.0033);
  EXPECT_NEAR(s2 / n, 1.0 / 3.0, 0.0034);
  EXPECT_GE(lo, 0.0);
  EXPECT_LT(hi, 1.0);
  EXPECT_GT(r.uniform_open0(), 0.0);
}

TEST(FillStandardNormal, MomentsAndTailsOfAStandardNormal) {
  FastRng r(11);
  const std::size_t n = 200001;  // odd: the last pair is used once
  std::vector<double> x(n);
  fill_standard_normal(r, x.data(), n);
  double s = 0, s2 = 0, s4 = 0;
  int beyond2 = 0;
  for (double v : x) {
    ASSERT_TRUE(std::isfinite(v));
    s += v;
    s2 += v * v;
    s4 += v * v * v * v;
    beyond2 += std::abs(v) > 2.0;
  }
  const double dn = static_cast<double>(n);
  // Standard errors: mean 2.2e-3, variance 3.2e-3, kurtosis ~0.022, P(|x| > 2) = 0.0455 +- 4.7e-4.
  EXPECT_NEAR(s / dn, 0.0, 0.011);
  EXPECT_NEAR(s2 / dn, 1.0, 0.016);
  EXPECT_NEAR(s4 / dn, 3.0, 0.11);
  EXPECT_NEAR(beyond2 / dn, 0.0455, 0.0024);
  // Consecutive draws are uncorrelated (the two outputs of a Box-Muller pair included).
  double c = 0;
  for (std::size_t i = 0; i + 1 < n; ++i) c += x[i] * x[i + 1];
  EXPECT_NEAR(c / dn, 0.0, 0.011);
}

TEST(FillStandardNormal, TailsReachFourSigmaAtTheNormalRateAndStopAtTheStatedCap) {
  // The draws are computed in float from 32-bit uniforms: the tail beyond 4 sigma must still come
  // at its rate, P(|x| > 4) = 6.334e-5 (expected 126.7 of 2e6, sd 11.3), and no draw may pass the
  // radius cap sqrt(2 * 32 ln 2) = 6.66 (u1 >= 2^-32).
  FastRng r(23);
  const std::size_t n = 2000000;
  std::vector<double> x(n);
  fill_standard_normal(r, x.data(), n);
  int beyond4 = 0;
  double largest = 0.0;
  for (double v : x) {
    beyond4 += std::abs(v) > 4.0;
    largest = std::max(largest, std::abs(v));
  }
  EXPECT_GT(beyond4, 80);
  EXPECT_LT(beyond4, 180);
  EXPECT_LE(largest, std::sqrt(2.0 * 32.0 * std::log(2.0)) + 1e-6);
  EXPECT_GT(largest, 4.5);
}

TEST(FillStandardNormal, ReproducibleAndAShorterCallIsAPrefix) {
  // The lanes are seeded from the caller's generator: the same seed gives the same draws, a call
  // for fewer draws gives the first of them (a block's noise does not depend on its length), and
  // the caller's generator moves on, so the next call draws new values.
  FastRng a(5), b(5);
  std::vector<double> x(1001), y(13), z(1001);
  fill_standard_normal(a, x.data(), x.size());
  fill_standard_normal(b, y.data(), y.size());
  for (std::size_t i = 0; i < y.size(); ++i) EXPECT_EQ(x[i], y[i]) << i;
  EXPECT_EQ(a(), b());
  fill_standard_normal(a, z.data(), z.size());
  int same = 0;
  for (std::size_t i = 0; i < z.size(); ++i) same += z[i] == x[i];
  EXPECT_EQ(same, 0);
}

TEST(NormalStream, PiecesOfWholeBatchesGiveTheDrawsOfOnePiece) {
  // What the motion model relies on when it draws a block's noise into an L1 buffer: pieces of
  // kBatch (and a shorter last piece) continue one stream; a piece that is not whole batches drops
  // the rest of its batch, so the next piece starts on a new one. The one long piece is made four
  // batches at a time where that many remain (fill's wide batches), the short pieces one batch at a
  // time: the same draws.
  FastRng a(11), b(11), c(11);
  constexpr std::size_t kB = NormalStream::kBatch;
  std::vector<double> whole(9 * kB + 37), pieces(whole.size()), ragged(2 * kB);
  fill_standard_normal(a, whole.data(), whole.size());
  NormalStream s(b);
  for (std::size_t lo = 0; lo < pieces.size(); lo += kB) s.fill(pieces.data() + lo, std::min(kB, pieces.size() - lo));
  for (std::size_t i = 0; i < whole.size(); ++i) ASSERT_EQ(pieces[i], whole[i]) << i;
  NormalStream t(c);
  t.fill(ragged.data(), 10);
  t.fill(ragged.data() + 10, kB);
  for (std::size_t i = 0; i < 10; ++i) EXPECT_EQ(ragged[i], whole[i]) << i;
  for (std::size_t i = 0; i < kB; ++i) EXPECT_EQ(ragged[10 + i], whole[kB + i]) << i;
}

}  // namespace
}  // namespace hapticloc
