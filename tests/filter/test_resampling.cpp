#include "hapticloc/filter/resampling.hpp"

#include "hapticloc/core/random.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace hapticloc {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(LogSumExp, MatchesDirectSumAndIsStableForLargeMagnitudes) {
  Eigen::VectorXd v(3);
  v << std::log(1.0), std::log(2.0), std::log(3.0);
  EXPECT_NEAR(log_sum_exp(v), std::log(6.0), 1e-12);
  v << -1000.0, -1000.0, -1000.0 + std::log(2.0);
  EXPECT_NEAR(log_sum_exp(v), -1000.0 + std::log(4.0), 1e-9);
  v << 1000.0, -kInf, 1000.0;
  EXPECT_NEAR(log_sum_exp(v), 1000.0 + std::log(2.0), 1e-9);
}

TEST(LogSumExp, AllNegativeInfinityAndNaNGiveNegativeInfinity) {
  Eigen::VectorXd v = Eigen::VectorXd::Constant(4, -kInf);
  EXPECT_EQ(log_sum_exp(v), -kInf);
  v[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(log_sum_exp(v), -kInf);
  EXPECT_EQ(log_sum_exp(Eigen::VectorXd()), -kInf);
}

TEST(NormalizeLogWeights, SumsToOneAndReturnsEvidence) {
  Eigen::VectorXd v(4);
  v << -3.0, -1.0, -2.0, -kInf;
  const double expected = std::log(std::exp(-3.0) + std::exp(-1.0) + std::exp(-2.0));
  EXPECT_NEAR(normalize_log_weights(v), expected, 1e-12);
  EXPECT_NEAR(v.array().exp().sum(), 1.0, 1e-12);
  EXPECT_EQ(v[3], -kInf);
}

TEST(NormalizeLogWeights, UnderflowResetsToUniformWithoutNaN) {
  Eigen::VectorXd v = Eigen::VectorXd::Constant(5, -kInf);
  v[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(normalize_log_weights(v), -kInf);
  for (Eigen::Index i = 0; i < v.size(); ++i) EXPECT_NEAR(v[i], -std::log(5.0), 1e-12);
}

TEST(EffectiveSampleSize, UniformIsNAndDegenerateIsOne) {
  Eigen::VectorXd v = Eigen::VectorXd::Constant(10, -std::log(10.0));
  EXPECT_NEAR(effective_sample_size(v), 10.0, 1e-9);
  v.setConstant(-kInf);
  v[3] = 0.0;
  EXPECT_NEAR(effective_sample_size(v), 1.0, 1e-12);
}

TEST(SystematicResample, CountsMatchWeightsWithinOne) {
  // Low-variance resampling: each index appears floor(n w) or ceil(n w) times.
  Rng rng(7);
  Eigen::VectorXd w(5);
  w << 0.1, 0.25, 0.05, 0.4, 0.2;
  Eigen::VectorXd lw = w.array().log();
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<std::size_t> out(1000);
    systematic_resample(lw, rng, out);
    std::vector<int> count(5, 0);
    for (auto i : out) ++count[i];
    for (int i = 0; i < 5; ++i) EXPECT_LE(std::abs(count[i] - 1000.0 * w[i]), 1.0 + 1e-9) << "index " << i;
  }
}

TEST(SystematicResample, NeverSelectsZeroWeightAndGuardsLastBin) {
  Rng rng(11);
  Eigen::VectorXd lw(4);
  // Weights whose sum falls short of 1 by round-off: pointers past the total must land in the last bin.
  lw << std::log(0.3), std::log(0.3), -kInf, std::log(0.4 - 1e-12);
  for (int trial = 0; trial < 1000; ++trial) {
    std::vector<std::size_t> out(7);
    systematic_resample(lw, rng, out);
    for (auto i : out) {
      ASSERT_LT(i, 4u);
      EXPECT_NE(i, 2u);
    }
  }
}

TEST(SystematicResample, IsUnbiasedOverManyDraws) {
  Rng rng(3);
  Eigen::VectorXd w(3);
  w << 0.5, 0.3, 0.2;
  Eigen::VectorXd lw = w.array().log();
  std::vector<double> freq(3, 0.0);
  const int trials = 4000, n = 7;
  for (int t = 0; t < trials; ++t) {
    std::vector<std::size_t> out(n);
    systematic_resample(lw, rng, out);
    for (auto i : out) freq[i] += 1.0 / (trials * n);
  }
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(freq[i], w[i], 0.01);
}

// The filter's fused form picks the same states as the index form, from unnormalized weights.
TEST(SystematicResample, RowsFormCopiesTheStatesTheIndexFormPicks) {
  const std::vector<double> w = {0.5, 0.0, 3.0, 1.5, 0.0, 5.0};  // sum 10, zeros never drawn
  std::vector<double> wn(w.size());
  for (std::size_t i = 0; i < w.size(); ++i) wn[i] = w[i] / 10.0;
  std::vector<double> xy(2 * w.size());
  for (std::size_t i = 0; i < w.size(); ++i) xy[2 * i] = static_cast<double>(i), xy[2 * i + 1] = -static_cast<double>(i);
  for (double u : {0.123, 0.37, 0.999}) {  // off the ties, where the two forms round differently
    std::vector<std::size_t> idx(20);
    systematic_resample(wn, u, idx);
    std::vector<double> dst(2 * idx.size(), -1.0);
    std::vector<std::uint32_t> pick(idx.size());
    systematic_resample_rows(w, 10.0, u, xy.data(), dst.data(), idx.size(), pick);
    for (std::size_t i = 0; i < idx.size(); ++i) {
      EXPECT_EQ(dst[2 * i], static_cast<double>(idx[i])) << "u " << u << " i " << i;
      EXPECT_EQ(dst[2 * i + 1], -static_cast<double>(idx[i]));
      EXPECT_NE(idx[i], 1u);
      EXPECT_NE(idx[i], 4u);
    }
  }
}

// The branch-free form against the merge it replaces (written out here), pointer by pointer, on
// weights that stress it: zeros, one dominant state, ties at the pointers, and a total above or
// below the weights' sum (pointers beyond the sum go to the last state; fewer are drawn otherwise).
TEST(SystematicResample, RowsFormTakesTheMergesStateForEveryPointer) {
  auto merge = [](const std::vector<double>& w, double total, double u, std::size_t count) {
    std::vector<std::uint32_t> out(count);
    const double step = total / static_cast<double>(count);
    std::size_t j = 0;
    double cum = w[0];
    for (std::size_t i = 0; i < count; ++i) {
      const double target = (u + static_cast<double>(i)) * step;
      while (target > cum && j + 1 < w.size()) cum += w[++j];
      out[i] = static_cast<std::uint32_t>(j);
    }
    return out;
  };
  FastRng rng(17);
  int cases = 0;
  for (int trial = 0; trial < 400; ++trial) {
    // Every tenth trial longer than several of the fast path's chunks (256 running sums).
    const std::size_t n = 1 + rng() % (trial % 10 == 0 ? 3000 : 300), count = 1 + rng() % 400;
    std::vector<double> w(n);
    for (auto& v : w) {
      const auto kind = rng() % 4;
      v = kind == 0 ? 0.0 : kind == 1 ? 1.0 : rng.uniform();  // zeros, ties, and the rest
    }
    if (trial % 5 == 0) w[rng() % n] = 1e6;  // one dominant state
    double sum = 0.0;
    for (double v : w) sum += v;
    if (!(sum > 0.0)) continue;
    const double total = sum * (trial % 3 == 0 ? 1.0 : trial % 3 == 1 ? 1.0 + 1e-12 : 1.0 - 1e-3);
    // u at a pointer tie (integer weights with count dividing the total) as well as anywhere.
    for (double u : {0.0, 0.5, rng.uniform()}) {
      std::vector<double> xy(2 * n), dst(2 * count);
      for (std::size_t i = 0; i < n; ++i) xy[2 * i] = static_cast<double>(i), xy[2 * i + 1] = 0.5;
      std::vector<std::uint32_t> pick(count);
      systematic_resample_rows(w, total, u, xy.data(), dst.data(), count, pick);
      const auto want = merge(w, total, u, count);
      for (std::size_t i = 0; i < count; ++i)
        ASSERT_EQ(dst[2 * i], static_cast<double>(want[i])) << "trial " << trial << " u " << u << " pointer " << i;
      ++cases;
    }
  }
  EXPECT_GT(cases, 1000);
  // Running sums that land exactly on pointers, where c / step - u is an integer in exact arithmetic
  // and rounding decides which side the division lands: the merge's comparison must decide it.
  int ties = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const std::size_t count = 2 + rng() % 200;
    const double total = 0.1 + 10.0 * rng.uniform(), u = rng.uniform(), step = total / static_cast<double>(count);
    std::vector<double> w;
    double cum = 0.0;
    for (std::size_t k = 0; k < count; k += 1 + rng() % 3) {
      const double target = (u + static_cast<double>(k)) * step, v = target - cum;
      if (!(v >= 0.0) || cum + v != target) continue;
      w.push_back(v);
      cum += v;
      ++ties;
    }
    w.push_back(total - cum > 0.0 ? total - cum : 0.0);
    std::vector<double> xy(2 * w.size()), dst(2 * count);
    for (std::size_t i = 0; i < w.size(); ++i) xy[2 * i] = static_cast<double>(i);
    std::vector<std::uint32_t> pick(count);
    systematic_resample_rows(w, total, u, xy.data(), dst.data(), count, pick);
    const auto want = merge(w, total, u, count);
    for (std::size_t i = 0; i < count; ++i)
      ASSERT_EQ(dst[2 * i], static_cast<double>(want[i])) << "tie trial " << trial << " pointer " << i;
  }
  EXPECT_GT(ties, 10000);
}

// What the filter does per block: the starts once, then ranges gathered apart, each from the
// maximum of the starts before it, give the rows of one pass, wherever the ranges split.
TEST(SystematicResample, RangesGatheredApartGiveTheRowsOfOnePass) {
  FastRng rng(23);
  for (int trial = 0; trial < 200; ++trial) {
    const std::size_t n = 1 + rng() % 2000, count = 1 + rng() % 2000;
    std::vector<double> w(n);
    for (auto& v : w) v = rng() % 3 == 0 ? 0.0 : rng.uniform();
    w[rng() % n] += trial % 2 == 0 ? 1e4 : 0.0;  // every other trial one state takes most pointers
    double total = 0.0;
    for (double v : w) total += v;
    if (!(total > 0.0)) continue;
    std::vector<double> xy(2 * n), one(2 * count), apart(2 * count, -1.0);
    for (std::size_t i = 0; i < n; ++i) xy[2 * i] = static_cast<double>(i), xy[2 * i + 1] = -static_cast<double>(i);
    std::vector<std::uint32_t> pick(count);
    const double u = rng.uniform();
    systematic_resample_rows(w, total, u, xy.data(), one.data(), count, pick);
    systematic_resample_starts(w, total, u, count, pick);
    std::size_t lo = 0;
    while (lo < count) {
      const std::size_t hi = std::min(count, lo + 1 + rng() % 300);
      std::uint32_t run = 0;
      for (std::size_t b = 0; b < lo; b += 97) run = std::max(run, max_resampling_start(pick, b, std::min(lo, b + 97)));
      gather_resampled_rows(pick, lo, hi, run, xy.data(), apart.data());
      lo = hi;
    }
    for (std::size_t i = 0; i < 2 * count; ++i) ASSERT_EQ(apart[i], one[i]) << "trial " << trial << " value " << i;
  }
}

}  // namespace
}  // namespace hapticloc
