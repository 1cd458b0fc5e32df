#include "hapticloc/models/gaussian.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <numbers>

namespace hapticloc {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double direct_log_normal(const Eigen::VectorXd& dz, const Eigen::MatrixXd& cov) {
  const double d = static_cast<double>(dz.size());
  return -0.5 * (dz.dot(cov.inverse() * dz) + std::log(cov.determinant()) + d * std::log(2.0 * std::numbers::pi));
}

TEST(LogSumExp, MatchesDirectSumAndHandlesExtremes) {
  const std::vector<double> v{-1.0, 0.5, 2.0, -3.0};
  double s = 0.0;
  for (double x : v) s += std::exp(x);
  EXPECT_NEAR(log_sum_exp(v), std::log(s), 1e-14);
  // Values whose exp underflows: the shift by the max keeps the result exact.
  const std::vector<double> tiny{-2000.0, -2000.0};
  EXPECT_NEAR(log_sum_exp(tiny), -2000.0 + std::log(2.0), 1e-12);
  EXPECT_EQ(log_sum_exp({}), -kInf);
  const std::vector<double> ninf{-kInf, -kInf};
  EXPECT_EQ(log_sum_exp(ninf), -kInf);
  const std::vector<double> mixed{-kInf, 1.0};
  EXPECT_DOUBLE_EQ(log_sum_exp(mixed), 1.0);
}

TEST(SampleMoments, MatchesDirectFormulaWithOneOverN) {
  MeasurementMatrix z(5, 3);
  z << 1, 2, 3, 4, 5, 7, 0, 1, 1, 2, 2, 9, 5, 5, 5;
  const std::vector<std::uint32_t> rows{0, 2, 4};
  const std::vector<std::size_t> cols{2, 0};
  Eigen::VectorXd mean;
  Eigen::MatrixXd cov;
  sample_moments(z, rows, cols, mean, cov);
  Eigen::MatrixXd sub(3, 2);
  sub << 3, 1, 1, 0, 5, 5;
  const Eigen::VectorXd m = sub.colwise().mean().transpose();
  const Eigen::MatrixXd c = (sub.rowwise() - m.transpose()).transpose() * (sub.rowwise() - m.transpose()) / 3.0;
  EXPECT_TRUE(mean.isApprox(m, 1e-14));
  EXPECT_TRUE(cov.isApprox(c, 1e-14));
}

TEST(CholeskyGaussian, MatchesDirectFormula) {
  Eigen::MatrixXd a(3, 3);
  a << 2, 0.3, 0.1, 0.3, 1, -0.2, 0.1, -0.2, 0.5;
  Eigen::VectorXd dz(3);
  dz << 0.3, -1.0, 0.25;
  CholeskyGaussian g;
  ASSERT_TRUE(g.compute(a));
  EXPECT_EQ(g.jitter(), 0.0);
  EXPECT_NEAR(g.log_density(dz), direct_log_normal(dz, a), 1e-12);
  EXPECT_NEAR(g.log_det(), std::log(a.determinant()), 1e-12);
}

TEST(CholeskyGaussian, SingularMatrixFallsBackToJitterAndStaysFinite) {
  Eigen::VectorXd u(3);
  u << 1, 2, 3;
  const Eigen::MatrixXd rank1 = u * u.transpose();  // singular: LLT fails
  CholeskyGaussian g;
  ASSERT_TRUE(g.compute(rank1));
  EXPECT_GT(g.jitter(), 0.0);
  EXPECT_TRUE(std::isfinite(g.log_density(u)));
  // Zero matrix: the jitter scale falls back to a tiny absolute value; result finite or -inf.
  CholeskyGaussian z;
  z.compute(Eigen::MatrixXd::Zero(2, 2));
  const double v = z.log_density(Eigen::VectorXd::Ones(2));
  EXPECT_FALSE(std::isnan(v));
}

TEST(CholeskyGaussian, NonFiniteCovarianceGivesMinusInfinity) {
  Eigen::MatrixXd a = Eigen::MatrixXd::Identity(2, 2);
  a(0, 0) = std::numeric_limits<double>::quiet_NaN();
  CholeskyGaussian g;
  EXPECT_FALSE(g.compute(a));
  EXPECT_EQ(g.log_density(Eigen::VectorXd::Zero(2)), -kInf);
}

TEST(VarianceFloor, ScalesWithChannelStdAndHandlesConstantChannels) {
  Eigen::VectorXd std_dev(3);
  std_dev << 2.0, 0.0, 1000.0;
  const std::vector<std::size_t> cols{0, 1, 2};
  const Eigen::VectorXd f = variance_floor(std_dev, cols, 0.05);
  EXPECT_DOUBLE_EQ(f(0), 0.01);
  EXPECT_DOUBLE_EQ(f(1), 1.0);
  EXPECT_DOUBLE_EQ(f(2), 2500.0);
}

}  // namespace
}  // namespace hapticloc
