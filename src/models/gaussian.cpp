#include "hapticloc/models/gaussian.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace hapticloc {

namespace {
constexpr double kNegInf = -std::numeric_limits<double>::infinity();
}

void sample_moments(const MeasurementMatrix& z, std::span<const std::uint32_t> rows,
                    std::span<const std::size_t> cols, Eigen::VectorXd& mean_out, Eigen::MatrixXd& cov_out) {
  const Eigen::Index d = cols.empty() ? z.cols() : static_cast<Eigen::Index>(cols.size());
  mean_out.setZero(d);
  cov_out.setZero(d, d);
  if (rows.empty()) return;
  auto at = [&](std::uint32_t r, Eigen::Index c) {
    return z(static_cast<Eigen::Index>(r), cols.empty() ? c : static_cast<Eigen::Index>(cols[static_cast<std::size_t>(c)]));
  };
  for (std::uint32_t r : rows)
    for (Eigen::Index c = 0; c < d; ++c) mean_out(c) += at(r, c);
  const double inv_n = 1.0 / static_cast<double>(rows.size());
  mean_out *= inv_n;
  // Two-pass (centred) accumulation: exact for identical rows, no cancellation.
  Eigen::VectorXd dz(d);
  for (std::uint32_t r : rows) {
    for (Eigen::Index c = 0; c < d; ++c) dz(c) = at(r, c) - mean_out(c);
    cov_out.noalias() += dz * dz.transpose();
  }
  cov_out *= inv_n;
}

bool CholeskyGaussian::compute(const Eigen::MatrixXd& cov) {
  const Eigen::Index d = cov.rows();
  jitter_ = 0.0;
  ok_ = false;
  llt_.compute(cov);
  if (llt_.info() != Eigen::Success || !llt_.matrixLLT().allFinite()) {
    const double scale = std::max(cov.diagonal().mean(), 1e-300);
    if (!std::isfinite(scale)) return false;
    for (double eps = 1e-12; eps <= 1e-2 * 1.0001; eps *= 100.0) {
      work_ = cov;
      work_.diagonal().array() += eps * scale;
      llt_.compute(work_);
      if (llt_.info() == Eigen::Success && llt_.matrixLLT().allFinite()) {
        jitter_ = eps * scale;
        break;
      }
    }
    if (jitter_ == 0.0) return false;
  }
  log_det_ = 2.0 * llt_.matrixLLT().diagonal().array().log().sum();
  if (!std::isfinite(log_det_)) return false;
  tmp_.resize(d);
  ok_ = true;
  return true;
}

double CholeskyGaussian::log_density(const Eigen::Ref<const Eigen::VectorXd>& dz) {
  if (!ok_) return kNegInf;
  tmp_ = dz;
  llt_.matrixL().solveInPlace(tmp_);
  const double maha = tmp_.squaredNorm();
  const double v = -0.5 * (maha + log_det_ + static_cast<double>(dz.size()) * std::log(2.0 * std::numbers::pi));
  return std::isfinite(v) ? v : kNegInf;
}

Eigen::VectorXd variance_floor(const Eigen::VectorXd& channel_std, std::span<const std::size_t> cols,
                               double floor_fraction) {
  Eigen::VectorXd f(static_cast<Eigen::Index>(cols.size()));
  for (std::size_t j = 0; j < cols.size(); ++j) {
    const double s = channel_std(static_cast<Eigen::Index>(cols[j]));
    f(static_cast<Eigen::Index>(j)) = s > 0.0 ? (floor_fraction * s) * (floor_fraction * s) : 1.0;
  }
  return f;
}

}  // namespace hapticloc
