#include "hapticloc/models/local_gaussian_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

#include "hapticloc/core/error.hpp"
#include "hapticloc/core/parallel.hpp"
#include "hapticloc/models/gaussian.hpp"
#include "model_common.hpp"

namespace hapticloc {

namespace {
constexpr double kNegInf = -std::numeric_limits<double>::infinity();

// Scratch of the exact path and of the node precomputation; sized once.
struct Work {
  std::vector<std::uint32_t> idx;
  std::vector<double> dist;
  Eigen::MatrixXd nb;  // k x d neighbour measurements, centred in place
  Eigen::VectorXd mean, dz;
  Eigen::MatrixXd cov;
  CholeskyGaussian gauss;
  void size_for(std::size_t k, Eigen::Index d) {
    idx.reserve(k);
    dist.reserve(k);
    nb.resize(static_cast<Eigen::Index>(k), d);
    mean.resize(d);
    dz.resize(d);
    cov.resize(d, d);
  }
};

struct Workspace final : ModelWorkspace {
  Eigen::VectorXd zs;  // z gathered to the model's channels
  std::vector<double> y;
  Work work;
};

// Eq. 4/5 (6/7): mean and 1/k covariance of the k nearest training measurements, plus the floor.
void knn_moments(const HapticMap& map, const MeasurementMatrix& zc, const Eigen::VectorXd& floor, std::size_t k,
                   Point2 x, Work& w) {
  map.index().knn(x, k, w.idx, w.dist);
  const auto n = static_cast<Eigen::Index>(w.idx.size());
  const Eigen::Index d = zc.cols();
  if (w.nb.rows() != n || w.nb.cols() != d) w.nb.resize(n, d);
  for (Eigen::Index j = 0; j < n; ++j) w.nb.row(j) = zc.row(w.idx[static_cast<std::size_t>(j)]);
  w.mean.noalias() = w.nb.colwise().mean().transpose();
  w.nb.rowwise() -= w.mean.transpose();
  w.cov.noalias() = w.nb.transpose() * w.nb;
  w.cov /= static_cast<double>(n);
  w.cov.diagonal() += floor;
}

// log N(z; mean, Sigma) with W = L^-1 (Sigma = L L^T) packed row by row and log_c = -(log|Sigma| +
// d log 2 pi) / 2: maha = |W (z - mean)|^2. Each row of W (z - mean) is an independent dot product
// (no division, no chain through earlier rows as in a triangular solve), so the rows overlap. `Dim`
// is std::size_t, or std::integral_constant for a channel count known at compile time: then the
// loops unroll and the rows' short dot products overlap instead of each waiting on its loop.
template <class Dim>
constexpr std::size_t kFixedSize = 0;  // a run-time channel count: the caller's scratch
template <std::size_t D>
constexpr std::size_t kFixedSize<std::integral_constant<std::size_t, D>> = D;

template <class Dim>
double packed_log_density(const double* z, const double* mean, const double* W, Dim dim, double log_c,
                          double* scratch) {
  const std::size_t d = dim;
  double local[std::max<std::size_t>(kFixedSize<Dim>, 1)];  // a fixed count: in registers
  double* dz = kFixedSize<Dim> > 0 ? local : scratch;
  for (std::size_t r = 0; r < d; ++r) dz[r] = z[r] - mean[r];
  double maha = 0.0;
  for (std::size_t r = 0; r < d; ++r) {
    const double* Wr = W + r * (r + 1) / 2;
    double y = 0.0;
    for (std::size_t q = 0; q <= r; ++q) y += Wr[q] * dz[q];
    maha += y * y;
  }
  const double v = log_c - 0.5 * maha;
  return std::isfinite(v) ? v : kNegInf;
}

// Node records (log_c, mean, W) at nodes[k] * stride, nodes [0, count); dz: d doubles of scratch
// (unused for a fixed count).
template <class Dim>
void node_densities(const std::uint32_t* nodes, std::ptrdiff_t count, const double* records, std::size_t stride,
                    const double* z, Dim dim, double* out, double* dz) {
  const std::size_t d = dim;
  for (std::ptrdiff_t k = 0; k < count; ++k) {
    const double* rec = records + static_cast<std::size_t>(nodes[k]) * stride;
    out[k] = rec[0] > kNegInf ? packed_log_density(z, rec + 1, rec + 1 + d, dim, rec[0], dz) : kNegInf;
  }
}

// node_densities with the channel count as a constant for d <= kFixedChannels, else the general loop.
constexpr std::size_t kFixedChannels = 8;
template <std::size_t... D>
void node_densities_any(std::index_sequence<D...>, std::size_t d, const std::uint32_t* nodes, std::ptrdiff_t count,
                        const double* records, std::size_t stride, const double* z, double* out, double* dz) {
  const bool fixed =
      ((d == D + 1 &&
        (node_densities(nodes, count, records, stride, z, std::integral_constant<std::size_t, D + 1>{}, out, dz), true)) ||
       ...);
  if (!fixed) node_densities(nodes, count, records, stride, z, d, out, dz);
}
}  // namespace

LocalGaussianModel::LocalGaussianModel(std::shared_ptr<const HapticMap> map, std::vector<std::size_t> channels,
                                       LocalGaussianParams params, std::optional<StateLattice> lattice,
                                       std::string name)
    : map_(std::move(map)), channels_(std::move(channels)), params_(params), name_(std::move(name)),
      lattice_(std::move(lattice)) {
  if (!map_) throw ConfigError("model '" + name_ + "': no map");
  detail::check_channels(*map_, channels_, name_);
  sorted_channels_ = channels_;
  std::sort(sorted_channels_.begin(), sorted_channels_.end());
  if (params_.k == 0 || params_.k > map_->size())
    throw ConfigError("model '" + name_ + "': k = " + std::to_string(params_.k) +
                      " must be between 1 and the map size " + std::to_string(map_->size()));
  if (!(params_.floor_fraction >= 0.0) || !std::isfinite(params_.floor_fraction))
    throw ConfigError("model '" + name_ + "': floor_fraction must be >= 0, got " + std::to_string(params_.floor_fraction));
  if (lattice_ && !lattice_->valid()) throw ConfigError("model '" + name_ + "': invalid lattice");
  zc_ = detail::gather_columns(map_->measurements(), channels_);
  floor_ = variance_floor(map_->channel_std(), channels_, params_.floor_fraction);
  if (!lattice_) return;

  const std::size_t d = channels_.size(), packed = d * (d + 1) / 2;
  const std::size_t nodes = lattice_->nodes();
  stride_ = 1 + d + packed;
  nodes_.assign(nodes * stride_, 0.0);
  for (std::size_t c = 0; c < nodes; ++c) nodes_[c * stride_] = kNegInf;
  const double log2pi = std::log(2.0 * std::numbers::pi);
  const auto total = static_cast<long>(nodes);
#pragma omp parallel
  {
    Work w;  // per thread
    w.size_for(params_.k, static_cast<Eigen::Index>(d));
#pragma omp for schedule(static)
    for (long c = 0; c < total; ++c) {
      const long i = c % lattice_->nx, j = c / lattice_->nx;
      knn_moments(*map_, zc_, floor_, params_.k, lattice_->node(i, j), w);
      if (!w.gauss.compute(w.cov)) continue;  // log_c stays -inf
      double* rec = nodes_.data() + static_cast<std::size_t>(c) * stride_;
      rec[0] = -0.5 * (w.gauss.log_det() + static_cast<double>(d) * log2pi);
      // W = L^-1, lower triangular (see packed_log_density).
      w.cov = w.gauss.factor().triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(
          static_cast<Eigen::Index>(d), static_cast<Eigen::Index>(d)));
      double* dst = rec + 1 + d;
      for (std::size_t r = 0; r < d; ++r) {
        rec[1 + r] = w.mean(static_cast<Eigen::Index>(r));
        for (std::size_t q = 0; q <= r; ++q) *dst++ = w.cov(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(q));
      }
    }
  }
}

std::unique_ptr<ModelWorkspace> LocalGaussianModel::make_workspace() const {
  auto ws = std::make_unique<Workspace>();
  const auto d = static_cast<Eigen::Index>(channels_.size());
  ws->zs.resize(d);
  ws->y.resize(channels_.size());
  ws->work.size_for(params_.k, d);
  return ws;
}

void LocalGaussianModel::prepare(const Measurement& z, ModelWorkspace& base) const {
  auto& ws = static_cast<Workspace&>(base);
  detail::check_measurement(*map_, channels_, z, name_);
  for (std::size_t j = 0; j < channels_.size(); ++j)
    ws.zs(static_cast<Eigen::Index>(j)) = z(static_cast<Eigen::Index>(channels_[j]));
}

void LocalGaussianModel::exact_log_likelihood(const double* xy, std::size_t n, double* out, ModelWorkspace& base) const {
  auto& ws = static_cast<Workspace&>(base);
  Work& w = ws.work;
  for (std::size_t r = 0; r < n; ++r) {
    const Point2 x{xy[2 * r], xy[2 * r + 1]};
    if (!std::isfinite(x.x) || !std::isfinite(x.y)) {
      out[r] = kNegInf;
      continue;
    }
    knn_moments(*map_, zc_, floor_, params_.k, x, w);
    w.gauss.compute(w.cov);
    w.dz = ws.zs - w.mean;
    out[r] = w.gauss.log_density(w.dz);
  }
}

void LocalGaussianModel::node_log_likelihood(std::span<const std::uint32_t> nodes, double* out,
                                             ModelWorkspace& base) const {
  auto& ws = static_cast<Workspace&>(base);
  const std::size_t d = channels_.size();
  const auto count = static_cast<std::ptrdiff_t>(nodes.size());
  // Each node alone: threads (large calls only, and d small enough for a scratch on the stack)
  // give bitwise the same values as one.
  constexpr std::size_t kStackChannels = 128;
  const int threads = nodes.size() >= 2048 && d <= kStackChannels ? ws.threads : 1;
  if (threads <= 1) {
    node_densities_any(std::make_index_sequence<kFixedChannels>{}, d, nodes.data(), count, nodes_.data(), stride_,
                       ws.zs.data(), out, ws.y.data());
    return;
  }
  parallel_for(threads, threads, [&](long t) {  // one contiguous range per thread
    double dz[kStackChannels];
    const std::ptrdiff_t lo = count * t / threads, hi = count * (t + 1) / threads;
    node_densities_any(std::make_index_sequence<kFixedChannels>{}, d, nodes.data() + lo, hi - lo, nodes_.data(), stride_,
                       ws.zs.data(), out + lo, dz);
  });
}

void LocalGaussianModel::moments(Point2 x, Eigen::VectorXd& mean_out, Eigen::MatrixXd& cov_out) const {
  Work w;
  w.size_for(params_.k, static_cast<Eigen::Index>(channels_.size()));
  knn_moments(*map_, zc_, floor_, params_.k, x, w);
  mean_out = w.mean;
  cov_out = w.cov;
}

}  // namespace hapticloc
