#include "hapticloc/models/kernel_mixture.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>

#include "hapticloc/core/error.hpp"

namespace hapticloc {

namespace {
constexpr double kNegInf = -std::numeric_limits<double>::infinity();
constexpr long kMaxCellsPerAxis = 4096;  // bounds the grid's memory for sparse, wide corpora

StateMatrix checked(StateMatrix states, const MeasurementMatrix& z) {
  if (states.rows() != z.rows() || z.rows() == 0 || z.cols() == 0)
    throw ConfigError("lazy mixture: need matching, non-empty states and measurements (" +
                      std::to_string(states.rows()) + " states, " + std::to_string(z.rows()) + " x " +
                      std::to_string(z.cols()) + " measurements)");
  return states;
}
// floor(v) as a cell index clamped to [lo, hi] in double first, so huge finite queries cannot overflow.
long cell_floor(double v, long lo, long hi) {
  const double f = std::floor(v);
  if (!(f >= static_cast<double>(lo))) return lo;
  if (f >= static_cast<double>(hi)) return hi;
  return static_cast<long>(f);
}

// Grows the per-visit buffers together (keeping their contents), geometrically.
void reserve(KernelMixture::Scratch& s, std::size_t n) {
  const auto need = static_cast<Eigen::Index>(n);
  if (s.log_phi.size() >= need && s.log_term.size() >= need && s.psi_visit.size() >= need) return;
  const Eigen::Index grow = std::max({2 * need, Eigen::Index{64}, s.log_phi.size(), s.log_term.size(), s.psi_visit.size()});
  s.log_phi.conservativeResize(grow);
  s.log_term.conservativeResize(grow);
  s.psi_visit.conservativeResize(grow);
}
}  // namespace

KernelMixture::KernelMixture(StateMatrix states, MeasurementMatrix z, KernelMixtureParams params)
    : index_(checked(std::move(states), z)), z_(std::move(z)), params_(params) {
  if (!(params_.sigma_x > 0.0) || !std::isfinite(params_.sigma_x))
    throw ConfigError("lazy mixture: gmm_sigma_x must be > 0 (inches^2), got " + std::to_string(params_.sigma_x));
  if (!(params_.sigma_t > 0.0) || !std::isfinite(params_.sigma_t))
    throw ConfigError("lazy mixture: gmm_sigma_t must be > 0, got " + std::to_string(params_.sigma_t));
  if (!(params_.cutoff_sigmas > 0.0) || !std::isfinite(params_.cutoff_sigmas))
    throw ConfigError("lazy mixture: gmm_cutoff_sigmas must be > 0, got " + std::to_string(params_.cutoff_sigmas));
  if (params_.fallback_k == 0) params_.fallback_k = 1;
  if (!(params_.grid_cell >= 0.0) || !std::isfinite(params_.grid_cell))
    throw ConfigError("lazy mixture: state_grid must be >= 0 (inches), got " + std::to_string(params_.grid_cell));
  radius_ = params_.cutoff_sigmas * std::sqrt(params_.sigma_x);
  log_norm_t_ = -0.5 * static_cast<double>(z_.cols()) * std::log(2.0 * std::numbers::pi * params_.sigma_t);

  // Bucket the pairs into the grid (cells of side r/4, enlarged if the patch is huge).
  const StateMatrix& X = index_.points();
  const Box2 b = bounding_box(X);
  x0_ = b.x_min;
  y0_ = b.y_min;
  const double extent = std::max(b.width(), b.height());
  cell_ = std::max(radius_ / 4.0, extent / static_cast<double>(kMaxCellsPerAxis - 1));
  ncx_ = static_cast<long>(b.width() / cell_) + 1;
  ncy_ = static_cast<long>(b.height() / cell_) + 1;
  const auto n = static_cast<std::size_t>(X.rows());
  std::vector<std::uint32_t> cell_of(n), order(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto r = static_cast<Eigen::Index>(i);
    const long cx = std::clamp(static_cast<long>((X(r, 0) - x0_) / cell_), 0L, ncx_ - 1);
    const long cy = std::clamp(static_cast<long>((X(r, 1) - y0_) / cell_), 0L, ncy_ - 1);
    cell_of[i] = static_cast<std::uint32_t>(cy * ncx_ + cx);
  }
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t c) { return cell_of[a] < cell_of[c]; });
  cell_start_.assign(static_cast<std::size_t>(ncx_ * ncy_) + 1, 0);
  for (std::size_t i = 0; i < n; ++i) ++cell_start_[cell_of[i] + 1];
  std::partial_sum(cell_start_.begin(), cell_start_.end(), cell_start_.begin());
  gx_.resize(X.rows(), 2);
  gz_.resize(z_.rows(), z_.cols());
  for (std::size_t j = 0; j < n; ++j) {
    gx_.row(static_cast<Eigen::Index>(j)) = X.row(order[j]);
    gz_.row(static_cast<Eigen::Index>(j)) = z_.row(order[j]);
  }
}

void KernelMixture::prepare(const double* z, Scratch& s) const {
  s.node_cache.clear();  // lattice mode: nodes are evaluated once per prepared call
  const Eigen::Index n = gz_.rows(), d = gz_.cols();
  Eigen::ArrayXd dz2(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double* zi = gz_.data() + i * d;
    double acc = 0.0;
    for (Eigen::Index c = 0; c < d; ++c) {
      const double e = z[c] - zi[c];
      acc += e * e;
    }
    dz2(i) = acc;
  }
  s.dz2_min = dz2.minCoeff();
  s.psi = (-(dz2 - s.dz2_min) * (0.5 / params_.sigma_t)).exp();
  s.prepared_for = std::isfinite(s.dz2_min) ? z : nullptr;
}

double KernelMixture::log_density(Point2 x, const double* z, Scratch& s) const {
  if (!std::isfinite(x.x) || !std::isfinite(x.y)) return kNegInf;
  if (params_.grid_cell > 0.0) {
    const double h = params_.grid_cell;
    const double fx = std::round(x.x / h), fy = std::round(x.y / h);
    if (!(std::abs(fx) < 2e9) || !(std::abs(fy) < 2e9)) return exact_log_density(x, z, s);  // far away: exact
    const Point2 node{fx * h, fy * h};
    if (s.prepared_for != z) return exact_log_density(node, z, s);  // not prepared: no cache
    const auto key = (static_cast<std::uint64_t>(static_cast<std::uint32_t>(static_cast<std::int32_t>(fx))) << 32) |
                     static_cast<std::uint32_t>(static_cast<std::int32_t>(fy));
    const auto it = s.node_cache.find(key);
    if (it != s.node_cache.end()) return it->second;
    const double v = prepared_log_density(node, z, s);
    s.node_cache.emplace(key, v);
    return v;
  }
  return prepared_log_density(x, z, s);
}

template <class Visit>
std::size_t KernelMixture::visit_within_cutoff(Point2 x, Scratch& s, Visit&& visit) const {
  const double r2 = radius_ * radius_;
  std::size_t n = 0;
  const long cy0 = cell_floor((x.y - radius_ - y0_) / cell_, 0, ncy_);
  const long cy1 = cell_floor((x.y + radius_ - y0_) / cell_, -1, ncy_ - 1);
  for (long cy = cy0; cy <= cy1; ++cy) {
    // Half-width of the disc over this grid row, from the row's nearest y to the query.
    const double row_lo = y0_ + static_cast<double>(cy) * cell_, row_hi = row_lo + cell_;
    const double dy = x.y < row_lo ? row_lo - x.y : (x.y > row_hi ? x.y - row_hi : 0.0);
    const double half = std::sqrt(std::max(0.0, r2 - dy * dy));
    const long cx0 = cell_floor((x.x - half - x0_) / cell_, 0, ncx_);
    const long cx1 = cell_floor((x.x + half - x0_) / cell_, -1, ncx_ - 1);
    if (cx0 > cx1) continue;
    const std::uint32_t begin = cell_start_[static_cast<std::size_t>(cy * ncx_ + cx0)];
    const std::uint32_t end = cell_start_[static_cast<std::size_t>(cy * ncx_ + cx1) + 1];
    reserve(s, n + (end - begin));
    for (std::uint32_t i = begin; i < end; ++i) {
      const double ex = gx_(i, 0) - x.x, ey = gx_(i, 1) - x.y;
      const double dx2 = ex * ex + ey * ey;
      if (dx2 > r2) continue;
      visit(static_cast<Eigen::Index>(n), i, dx2);
      ++n;
    }
  }
  return n;
}

double KernelMixture::prepared_log_density(Point2 x, const double* z, Scratch& s) const {
  if (s.prepared_for != z) return exact_log_density(x, z, s);
  // Prepared path: log p = log_norm_t - dz2_min / (2 st) + log(sum phi_i psi_i) - log(sum phi_i).
  const double inv2sx = 0.5 / params_.sigma_x;
  const std::size_t n = visit_within_cutoff(x, s, [&](Eigen::Index j, std::uint32_t i, double dx2) {
    s.log_phi[j] = -dx2 * inv2sx;
    s.psi_visit[j] = s.psi[static_cast<Eigen::Index>(i)];
  });
  if (n == 0) return exact_log_density(x, z, s);  // fallback to the nearest samples
  const auto m = static_cast<Eigen::Index>(n);
  const double max_phi = s.log_phi.head(m).maxCoeff();
  s.log_phi.head(m) = (s.log_phi.head(m) - max_phi).exp();  // phi / max phi, in (0, 1]
  const double den = s.log_phi.head(m).sum();
  const double num = (s.log_phi.head(m) * s.psi_visit.head(m)).sum();
  if (!(num > 0.0) || !(den > 0.0)) return exact_log_density(x, z, s);  // underflow: exact log path
  const double v = log_norm_t_ - s.dz2_min * (0.5 / params_.sigma_t) + std::log(num) - std::log(den);
  return std::isfinite(v) ? v : kNegInf;
}

double KernelMixture::exact_log_density(Point2 x, const double* z, Scratch& s) const {
  // Eq. 9 with eta = 1 / sum phi: log p = LSE(log phi_i + log N_i) - LSE(log phi_i). The constant of
  // phi cancels; that of N is added once in finish().
  const Eigen::Index d = gz_.cols();
  const double inv2sx = 0.5 / params_.sigma_x, inv2st = 0.5 / params_.sigma_t;
  const std::size_t n = visit_within_cutoff(x, s, [&](Eigen::Index j, std::uint32_t i, double dx2) {
    const double* zi = gz_.data() + static_cast<Eigen::Index>(i) * d;  // row-major, contiguous
    double dz2 = 0.0;
    for (Eigen::Index c = 0; c < d; ++c) {
      const double e = z[c] - zi[c];
      dz2 += e * e;
    }
    const double lp = -dx2 * inv2sx;
    s.log_phi[j] = lp;
    s.log_term[j] = lp - dz2 * inv2st;
  });
  if (n == 0) {  // off the map: the map extends by its nearest samples
    index_.knn(x, params_.fallback_k, s.idx, s.dist);
    return log_density_over(x, z, s.idx, s);
  }
  return finish(n, s);
}

double KernelMixture::log_density_over(Point2 x, const double* z, const std::vector<std::uint32_t>& idx,
                                       Scratch& s) const {
  const std::size_t n = idx.size();
  const Eigen::Index d = z_.cols();
  const StateMatrix& X = index_.points();
  const double inv2sx = 0.5 / params_.sigma_x, inv2st = 0.5 / params_.sigma_t;
  reserve(s, n);
  for (std::size_t j = 0; j < n; ++j) {
    const Eigen::Index i = idx[j];
    const double dx = X(i, 0) - x.x, dy = X(i, 1) - x.y;
    const double lp = -(dx * dx + dy * dy) * inv2sx;
    const double* zi = z_.data() + i * d;
    double dz2 = 0.0;
    for (Eigen::Index c = 0; c < d; ++c) {
      const double e = z[c] - zi[c];
      dz2 += e * e;
    }
    s.log_phi[static_cast<Eigen::Index>(j)] = lp;
    s.log_term[static_cast<Eigen::Index>(j)] = lp - dz2 * inv2st;
  }
  return finish(n, s);
}

double KernelMixture::finish(std::size_t n, Scratch& s) const {
  if (n == 0) return kNegInf;
  const auto m = static_cast<Eigen::Index>(n);
  const double max_phi = s.log_phi.head(m).maxCoeff();
  const double max_term = s.log_term.head(m).maxCoeff();
  if (!(max_term > kNegInf) || !(max_phi > kNegInf)) return kNegInf;
  // Vectorized exps; terms far below the max underflow to 0, harmlessly.
  const double sum_phi = (s.log_phi.head(m) - max_phi).exp().sum();
  const double sum_term = (s.log_term.head(m) - max_term).exp().sum();
  const double v = log_norm_t_ + (max_term + std::log(sum_term)) - (max_phi + std::log(sum_phi));
  return std::isfinite(v) ? v : kNegInf;
}

}  // namespace hapticloc
