#include "hapticloc/filter/motion_model.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

namespace hapticloc {
namespace {

// The filter's fused pass (resampled rows gathered on the way) against the copy followed by
// predict(): the same noise and the same values, bit for bit, on both parts of the block.
TEST(GaussianMotionModel, GatheredPredictEqualsTheCopyThenPredict) {
  const GaussianMotionModel motion{0.0004};
  const std::size_t n_src = 50, n = 37, gathered = 29;
  std::vector<double> src(2 * n_src);
  for (std::size_t i = 0; i < 2 * n_src; ++i) src[i] = 0.01 * static_cast<double>(i) - 0.3;
  std::vector<std::uint32_t> pick(n);
  for (std::size_t i = 0; i < n; ++i) pick[i] = static_cast<std::uint32_t>((7 * i + 3) % n_src);
  std::vector<double> want(2 * n), got(2 * n), noise(2 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const bool copied = i < gathered;
    const double x = copied ? src[2 * pick[i]] : 5.0 + static_cast<double>(i), y = copied ? src[2 * pick[i] + 1] : -1.0;
    want[2 * i] = x, want[2 * i + 1] = y;
    got[2 * i] = copied ? -99.0 : x, got[2 * i + 1] = copied ? -99.0 : y;  // gathered rows are overwritten
  }
  const Point2 u{0.002, -0.001};
  FastRng a(42, 3), b(42, 3);
  motion.predict(want.data(), n, u, a, noise.data());
  motion.predict_gathered(src.data(), pick.data(), gathered, got.data(), n, u, b, noise.data());
  for (std::size_t i = 0; i < 2 * n; ++i) ASSERT_EQ(got[i], want[i]) << "value " << i;
  EXPECT_EQ(a(), b());  // both drew the same amount from their generators
  // A moved row is not its source: the noise is there (sd 0.02).
  EXPECT_NE(got[0], src[2 * pick[0]] + u.x);
}

}  // namespace
}  // namespace hapticloc
