#pragma once
// Small numerical pieces shared by the models, kept as free functions and a reusable workspace so
// they can be tested alone: log-sum-exp, sample moments (1/n normalization, Eq. 4-7, 12) and the
// log of a multivariate normal density through a Cholesky factor with a jitter fallback.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "hapticloc/core/log_math.hpp"
#include "hapticloc/core/types.hpp"

namespace hapticloc {


/// Mean and covariance (1/n, as Eq. 4-7 and 12) of rows `rows` of `z`, restricted to columns
/// `cols` of `z` (all columns if `cols` is empty). mean_out: d, cov_out: d x d. n = 0 gives zeros.
void sample_moments(const MeasurementMatrix& z, std::span<const std::uint32_t> rows,
                    std::span<const std::size_t> cols, Eigen::VectorXd& mean_out, Eigen::MatrixXd& cov_out);

/// A workspace that factors a covariance once and evaluates log N(dz; 0, Sigma). Reusing one
/// instance for matrices of the same size does not allocate. Not thread-safe (it is scratch).
class CholeskyGaussian {
 public:
  /// Factors `cov` (symmetric, d x d) by LLT. If that fails (not positive definite, e.g. a rank-
  /// deficient neighbourhood without floor), retries with jitter (1e-12, 1e-10, ..., 1e-2) * max(mean
  /// diagonal, 1e-300) added to the diagonal. Returns false if every attempt fails (non-finite input);
  /// log_density then returns -inf.
  bool compute(const Eigen::MatrixXd& cov);

  /// log N(dz; 0, Sigma) for the factored Sigma; -inf if compute failed or the result is not finite.
  double log_density(const Eigen::Ref<const Eigen::VectorXd>& dz);

  bool ok() const { return ok_; }
  double log_det() const { return log_det_; }   ///< log |Sigma + jitter I|
  double jitter() const { return jitter_; }     ///< jitter added by the fallback (0 if none)
  /// The lower Cholesky factor L (Sigma + jitter I = L L^T); valid if ok().
  Eigen::MatrixXd lower() const { return llt_.matrixL(); }
  /// The factorization's storage: its lower triangle is L (no copy).
  const Eigen::MatrixXd& factor() const { return llt_.matrixLLT(); }

 private:
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::MatrixXd work_;
  Eigen::VectorXd tmp_;
  double log_det_ = 0.0;
  double jitter_ = 0.0;
  bool ok_ = false;
};

/// Per-channel variance floor (floor_fraction * channel_std(c))^2 for the channels `cols`; a channel
/// that is constant over the corpus (std 0) gets variance 1: it is constant in every neighbourhood
/// too, so any positive value only shifts all states' log-likelihoods by the same amount.
Eigen::VectorXd variance_floor(const Eigen::VectorXd& channel_std, std::span<const std::size_t> cols,
                               double floor_fraction);

}  // namespace hapticloc
