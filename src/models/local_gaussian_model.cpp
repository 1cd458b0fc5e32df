#include "hapticloc/models/local_gaussian_model.hpp"

#include <cmath>
#include <limits>

#include "hapticloc/core/error.hpp"
#include "hapticloc/models/gaussian.hpp"
#include "model_common.hpp"

namespace hapticloc {

namespace {
// Per-call workspace: allocated once per log_likelihood call, reused for every particle.
struct Work {
  std::vector<std::uint32_t> idx;
  std::vector<double> dist;
  Eigen::MatrixXd nb;      // k x d neighbour measurements, centred in place
  Eigen::VectorXd mean;
  Eigen::MatrixXd cov;
  CholeskyGaussian gauss;
};

// Eq. 4/5 (6/7): mean and 1/k covariance of the k nearest training measurements, plus the floor.
void local_moments(const HapticMap& map, const MeasurementMatrix& zc, const Eigen::VectorXd& floor, std::size_t k,
                   Point2 x, Work& w) {
  map.index().knn(x, k, w.idx, w.dist);
  const Eigen::Index n = static_cast<Eigen::Index>(w.idx.size());
  const Eigen::Index d = zc.cols();
  w.nb.resize(n, d);
  for (Eigen::Index j = 0; j < n; ++j) w.nb.row(j) = zc.row(w.idx[static_cast<std::size_t>(j)]);
  w.mean = w.nb.colwise().mean().transpose();
  w.nb.rowwise() -= w.mean.transpose();
  w.cov.noalias() = w.nb.transpose() * w.nb;
  w.cov /= static_cast<double>(n);
  w.cov.diagonal() += floor;
}
}  // namespace

LocalGaussianModel::LocalGaussianModel(std::shared_ptr<const HapticMap> map, std::vector<std::size_t> channels,
                                       std::size_t k, double floor_fraction, std::string name)
    : map_(std::move(map)), channels_(std::move(channels)), k_(k), name_(std::move(name)) {
  if (!map_) throw ConfigError("model '" + name_ + "': no map");
  detail::check_channels(*map_, channels_, name_);
  if (k_ == 0 || k_ > map_->size())
    throw ConfigError("model '" + name_ + "': k = " + std::to_string(k_) + " must be between 1 and the map size " +
                      std::to_string(map_->size()));
  if (!(floor_fraction >= 0.0) || !std::isfinite(floor_fraction))
    throw ConfigError("model '" + name_ + "': floor_fraction must be >= 0, got " + std::to_string(floor_fraction));
  zc_ = detail::gather_columns(map_->measurements(), channels_);
  floor_ = variance_floor(map_->channel_std(), channels_, floor_fraction);
}

void LocalGaussianModel::moments(Point2 x, Eigen::VectorXd& mean_out, Eigen::MatrixXd& cov_out) const {
  Work w;
  local_moments(*map_, zc_, floor_, k_, x, w);
  mean_out = w.mean;
  cov_out = w.cov;
}

void LocalGaussianModel::log_likelihood(const StateMatrix& states, const Measurement& z,
                                        Eigen::Ref<Eigen::VectorXd> out) const {
  detail::check_call(*map_, channels_, states, z, out.size(), name_);
  const Eigen::VectorXd zs = detail::gather(z, channels_);  // per-measurement work, once per call
  Work w;
  for (Eigen::Index i = 0; i < states.rows(); ++i) {
    const Point2 x{states(i, 0), states(i, 1)};
    if (!std::isfinite(x.x) || !std::isfinite(x.y)) {
      out(i) = -std::numeric_limits<double>::infinity();
      continue;
    }
    local_moments(*map_, zc_, floor_, k_, x, w);
    w.gauss.compute(w.cov);
    out(i) = w.gauss.log_density(zs - w.mean);
  }
}

}  // namespace hapticloc
