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
// Below this share of sum phi the prepared sum of phi * psi has lost its precision (psi near the
// denormal range): those calls take the log-space path.
constexpr double kUnderflowGuard = 1e-200;
// Bounds of the separable lattice path (else the per-node path): window half-width in lattice steps,
// and lattice cells (memory: ~3 doubles per cell per thread).
constexpr double kMaxLatticeHalfWindow = 4096;
constexpr double kMaxLatticeCells = 4e6;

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
  if (params_.grid_cell > 0.0) build_separable_lattice();
}

void KernelMixture::build_separable_lattice() {
  const double h = params_.grid_cell;
  const auto n = static_cast<std::size_t>(gx_.rows());
  std::vector<long> lx(n), ly(n);
  for (std::size_t j = 0; j < n; ++j) {
    const double fx = std::round(gx_(static_cast<Eigen::Index>(j), 0) / h);
    const double fy = std::round(gx_(static_cast<Eigen::Index>(j), 1) / h);
    if (!(std::abs(fx) < 1e9) || !(std::abs(fy) < 1e9)) return;  // too far out for lattice indices
    lx[j] = static_cast<long>(fx);
    ly[j] = static_cast<long>(fy);
  }
  const double half = std::ceil(radius_ / h);
  const auto [xmin, xmax] = std::minmax_element(lx.begin(), lx.end());
  const auto [ymin, ymax] = std::minmax_element(ly.begin(), ly.end());
  const double cells = static_cast<double>(*xmax - *xmin + 1 + 2 * static_cast<long>(std::min(half, 1e6))) *
                       static_cast<double>(*ymax - *ymin + 1 + 2 * static_cast<long>(std::min(half, 1e6)));
  if (!(half <= kMaxLatticeHalfWindow) || !(cells <= kMaxLatticeCells)) return;  // node_cache path instead
  half_ = static_cast<long>(half);
  lx0_ = *xmin;
  ly0_ = *ymin;
  lw_ = *xmax - *xmin + 1;
  lh_ = *ymax - *ymin + 1;
  cell_of_.resize(n);
  std::vector<double> count(static_cast<std::size_t>(lw_ * lh_), 0.0);
  for (std::size_t j = 0; j < n; ++j) {
    cell_of_[j] = static_cast<std::uint32_t>((ly[j] - ly0_) * lw_ + (lx[j] - lx0_));
    count[cell_of_[j]] += 1.0;
  }
  lattice_phi_.resize(static_cast<std::size_t>(half_) + 1);
  for (std::size_t k = 0; k < lattice_phi_.size(); ++k) {
    const double d = static_cast<double>(k) * h;
    lattice_phi_[k] = std::exp(-d * d * (0.5 / params_.sigma_x));
  }
  // den_ = the same separable blur of the cell counts, at every node (measurement-independent).
  const long nw = lw_ + 2 * half_, nh = lh_ + 2 * half_;
  std::vector<double> rows(static_cast<std::size_t>(lh_ * nw), 0.0);
  for (long y = 0; y < lh_; ++y)
    for (long xn = 0; xn < nw; ++xn) {
      double acc = 0.0;
      for (long x = std::max(0L, xn - 2 * half_); x <= std::min(lw_ - 1, xn); ++x)
        acc += lattice_phi_[static_cast<std::size_t>(std::abs(x + half_ - xn))] * count[static_cast<std::size_t>(y * lw_ + x)];
      rows[static_cast<std::size_t>(y * nw + xn)] = acc;
    }
  den_.assign(static_cast<std::size_t>(nw * nh), 0.0);
  for (long yn = 0; yn < nh; ++yn)
    for (long y = std::max(0L, yn - 2 * half_); y <= std::min(lh_ - 1, yn); ++y) {
      const double a = lattice_phi_[static_cast<std::size_t>(std::abs(y + half_ - yn))];
      for (long xn = 0; xn < nw; ++xn) den_[static_cast<std::size_t>(yn * nw + xn)] += a * rows[static_cast<std::size_t>(y * nw + xn)];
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
  if (!lattice_phi_.empty()) {
    s.cell_psi.assign(static_cast<std::size_t>(lw_ * lh_), 0.0);
    for (Eigen::Index i = 0; i < n; ++i) s.cell_psi[cell_of_[static_cast<std::size_t>(i)]] += s.psi(i);
    const auto blur_size = static_cast<std::size_t>(lh_ * (lw_ + 2 * half_));
    if (s.row_blur.size() != blur_size || ++s.epoch == 0) {
      s.row_blur.assign(blur_size, 0.0);
      s.row_stamp.assign(blur_size, 0);
      s.epoch = 1;
    }
  }
}

double KernelMixture::separable_log_density(long fx, long fy, Scratch& s) const {
  // num = sum_dy A[|dy|] sum_dx A[|dx|] cell_psi(fx + dx, fy + dy), |dx|, |dy| <= half_, the x-sums
  // cached per (row, node column) for the other nodes of this call.
  const long nw = lw_ + 2 * half_;
  const long xn = fx - lx0_ + half_, yn = fy - ly0_ + half_;
  if (xn < 0 || xn >= nw || yn < 0 || yn >= lh_ + 2 * half_) return std::nan("");  // off the map
  const double den = den_[static_cast<std::size_t>(yn * nw + xn)];
  if (!(den > 0.0)) return std::nan("");
  double num = 0.0;
  for (long y = std::max(0L, yn - 2 * half_); y <= std::min(lh_ - 1, yn); ++y) {
    const auto at = static_cast<std::size_t>(y * nw + xn);
    if (s.row_stamp[at] != s.epoch) {
      double acc = 0.0;
      const double* row = s.cell_psi.data() + y * lw_;
      for (long x = std::max(0L, xn - 2 * half_); x <= std::min(lw_ - 1, xn); ++x)
        acc += lattice_phi_[static_cast<std::size_t>(std::abs(x + half_ - xn))] * row[x];
      s.row_blur[at] = acc;
      s.row_stamp[at] = s.epoch;
    }
    num += lattice_phi_[static_cast<std::size_t>(std::abs(y + half_ - yn))] * s.row_blur[at];
  }
  if (!(num > kUnderflowGuard * den)) return std::nan("");  // psi (nearly) underflowed here
  const double v = log_norm_t_ - s.dz2_min * (0.5 / params_.sigma_t) + std::log(num) - std::log(den);
  return std::isfinite(v) ? v : kNegInf;
}

double KernelMixture::separable_log_space(long fx, long fy, const double* z, Scratch& s) const {
  const double h = params_.grid_cell;
  const Point2 node{static_cast<double>(fx) * h, static_cast<double>(fy) * h};
  const Eigen::Index d = gz_.cols();
  const double inv2sx = 0.5 / params_.sigma_x, inv2st = 0.5 / params_.sigma_t;
  std::size_t n = 0;
  // The window's corners are half * h * sqrt 2 away; a rounded state moves by <= h / sqrt 2.
  visit_within(node, (static_cast<double>(half_) + 1.0) * h * std::numbers::sqrt2, s,
               [&](Eigen::Index, std::uint32_t i, double) {
                 const long cell = static_cast<long>(cell_of_[i]);
                 const long kx = std::abs(cell % lw_ + lx0_ - fx), ky = std::abs(cell / lw_ + ly0_ - fy);
                 if (kx > half_ || ky > half_) return;
                 const double* zi = gz_.data() + static_cast<Eigen::Index>(i) * d;
                 double dz2 = 0.0;
                 for (Eigen::Index c = 0; c < d; ++c) {
                   const double e = z[c] - zi[c];
                   dz2 += e * e;
                 }
                 const auto j = static_cast<Eigen::Index>(n++);
                 s.log_phi[j] = -static_cast<double>(kx * kx + ky * ky) * h * h * inv2sx;
                 s.log_term[j] = s.log_phi[j] - dz2 * inv2st;
               });
  return finish(n, s);
}

double KernelMixture::log_density(Point2 x, const double* z, Scratch& s) const {
  if (!std::isfinite(x.x) || !std::isfinite(x.y)) return kNegInf;
  if (params_.grid_cell > 0.0) {
    const double h = params_.grid_cell;
    const double fx = std::round(x.x / h), fy = std::round(x.y / h);
    if (!(std::abs(fx) < 2e9) || !(std::abs(fy) < 2e9)) return exact_log_density(x, z, s);  // far away: exact
    const Point2 node{fx * h, fy * h};
    if (s.prepared_for != z) return exact_log_density(node, z, s);  // not prepared: no cache
    const bool separable = !lattice_phi_.empty();
    if (separable) {
      const double v = separable_log_density(static_cast<long>(fx), static_cast<long>(fy), s);
      if (!std::isnan(v)) return v;  // else off the map or underflow: once per node below
    }
    const auto key = (static_cast<std::uint64_t>(static_cast<std::uint32_t>(static_cast<std::int32_t>(fx))) << 32) |
                     static_cast<std::uint32_t>(static_cast<std::int32_t>(fy));
    const auto it = s.node_cache.find(key);
    if (it != s.node_cache.end()) return it->second;
    double v = 0.0;
    if (separable) {
      v = separable_log_space(static_cast<long>(fx), static_cast<long>(fy), z, s);
      if (!(v > kNegInf)) v = exact_log_density(node, z, s);  // no pair in the window: off the map
    } else {
      v = prepared_log_density(node, z, s);
    }
    s.node_cache.emplace(key, v);
    return v;
  }
  return prepared_log_density(x, z, s);
}

template <class Visit>
std::size_t KernelMixture::visit_within(Point2 x, double radius, Scratch& s, Visit&& visit) const {
  const double r2 = radius * radius;
  std::size_t n = 0;
  const long cy0 = cell_floor((x.y - radius - y0_) / cell_, 0, ncy_);
  const long cy1 = cell_floor((x.y + radius - y0_) / cell_, -1, ncy_ - 1);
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
  if (!(num > kUnderflowGuard * den)) return exact_log_density(x, z, s);  // (near) underflow: exact log path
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
