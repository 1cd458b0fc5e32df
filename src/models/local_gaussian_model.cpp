#include "hapticloc/models/local_gaussian_model.hpp"

#include <cmath>
#include <limits>
#include <numbers>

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
// log N(z; mean, L L^T) with log_c = -(log|L L^T| + d log 2 pi) / 2; y is d scratch values.
double node_log_density(const double* z, const double* mean, const double* L, std::size_t d, double log_c,
                        std::vector<double>& y) {
  double maha = 0.0;
  for (std::size_t r = 0; r < d; ++r) {
    double v = z[r] - mean[r];
    for (std::size_t q = 0; q < r; ++q) v -= L[r * d + q] * y[q];
    y[r] = v / L[r * d + r];
    maha += y[r] * y[r];
  }
  const double v = log_c - 0.5 * maha;
  return std::isfinite(v) ? v : -std::numeric_limits<double>::infinity();
}
}  // namespace

LocalGaussianModel::LocalGaussianModel(std::shared_ptr<const HapticMap> map, std::vector<std::size_t> channels,
                                       std::size_t k, double floor_fraction, std::string name, double grid_cell)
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
  if (!(grid_cell >= 0.0) || !std::isfinite(grid_cell))
    throw ConfigError("model '" + name_ + "': state_grid must be >= 0 (inches), got " + std::to_string(grid_cell));
  if (grid_cell == 0.0) return;

  // Lattice over the map plus a margin; nodes at integer multiples of h, so every model shares them.
  constexpr double kMargin = 0.1;         // inches beyond the training states
  constexpr double kMaxNodes = 2097152.0;  // 2^21: beyond, stay exact (memory)
  const Box2 b = map_->bounds();
  const double ix0 = std::floor((b.x_min - kMargin) / grid_cell), ix1 = std::ceil((b.x_max + kMargin) / grid_cell);
  const double iy0 = std::floor((b.y_min - kMargin) / grid_cell), iy1 = std::ceil((b.y_max + kMargin) / grid_cell);
  if (!((ix1 - ix0 + 1) * (iy1 - iy0 + 1) <= kMaxNodes)) return;
  h_ = grid_cell;
  ix0_ = static_cast<long>(ix0);
  iy0_ = static_cast<long>(iy0);
  nx_ = static_cast<long>(ix1 - ix0) + 1;
  ny_ = static_cast<long>(iy1 - iy0) + 1;
  const auto d = static_cast<std::size_t>(channels_.size());
  const auto nodes = static_cast<std::size_t>(nx_ * ny_);
  grid_.resize(nodes);
  mean_.assign(nodes * d, 0.0);
  lower_.assign(nodes * d * d, 0.0);
  const double log2pi = std::log(2.0 * std::numbers::pi);
  Work w;
  for (long j = 0; j < ny_; ++j)
    for (long i = 0; i < nx_; ++i) {
      const auto c = static_cast<std::size_t>(j * nx_ + i);
      local_moments(*map_, zc_, floor_, k_, Point2{static_cast<double>(ix0_ + i) * h_, static_cast<double>(iy0_ + j) * h_}, w);
      if (!w.gauss.compute(w.cov)) {
        grid_[c].log_c = -std::numeric_limits<double>::infinity();
        continue;
      }
      grid_[c].log_c = -0.5 * (w.gauss.log_det() + static_cast<double>(d) * log2pi);
      const Eigen::MatrixXd L = w.gauss.lower();
      for (std::size_t r = 0; r < d; ++r) {
        mean_[c * d + r] = w.mean(static_cast<Eigen::Index>(r));
        for (std::size_t q = 0; q <= r; ++q)
          lower_[c * d * d + r * d + q] = L(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(q));
      }
    }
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
  const auto d = channels_.size();
  std::vector<double> y(d);
  Work w;
  for (Eigen::Index i = 0; i < states.rows(); ++i) {
    const Point2 x{states(i, 0), states(i, 1)};
    if (!std::isfinite(x.x) || !std::isfinite(x.y)) {
      out(i) = -std::numeric_limits<double>::infinity();
      continue;
    }
    if (!grid_.empty()) {
      // Nearest lattice node: precomputed mean and factor, forward substitution only.
      const double fx = std::round(x.x / h_) - static_cast<double>(ix0_);
      const double fy = std::round(x.y / h_) - static_cast<double>(iy0_);
      if (fx >= 0.0 && fy >= 0.0 && fx < static_cast<double>(nx_) && fy < static_cast<double>(ny_)) {
        const auto c = static_cast<std::size_t>(static_cast<long>(fy) * nx_ + static_cast<long>(fx));
        out(i) = grid_[c].log_c > -std::numeric_limits<double>::infinity()
                     ? node_log_density(zs.data(), mean_.data() + c * d, lower_.data() + c * d * d, d, grid_[c].log_c, y)
                     : -std::numeric_limits<double>::infinity();
        continue;
      }
    }
    local_moments(*map_, zc_, floor_, k_, x, w);
    w.gauss.compute(w.cov);
    out(i) = w.gauss.log_density(zs - w.mean);
  }
}

}  // namespace hapticloc
