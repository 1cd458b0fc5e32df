#include "hapticloc/models/exact_kernel_mixture.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>

#include "hapticloc/core/error.hpp"
#include "hapticloc/core/log_math.hpp"
#include "model_common.hpp"

namespace hapticloc {

namespace {
constexpr double kNegInf = -std::numeric_limits<double>::infinity();
}

ExactKernelMixture::ExactKernelMixture(std::shared_ptr<const HapticMap> map, std::vector<std::size_t> channels,
                                       std::vector<std::uint32_t> rows, KernelMixtureParams params,
                                       const std::vector<double>& column_divisors)
    : map_(std::move(map)), rows_(std::move(rows)), params_(params) {
  if (!map_) throw ConfigError("lazy mixture: no map");
  if (channels.empty()) throw ConfigError("lazy mixture: no channels");
  if (!(params_.sigma_x > 0.0) || !std::isfinite(params_.sigma_x))
    throw ConfigError("lazy mixture: gmm_sigma_x must be > 0, got " + std::to_string(params_.sigma_x));
  if (!(params_.sigma_t > 0.0) || !std::isfinite(params_.sigma_t))
    throw ConfigError("lazy mixture: gmm_sigma_t must be > 0, got " + std::to_string(params_.sigma_t));
  if (!(params_.cutoff_sigmas > 0.0) || !std::isfinite(params_.cutoff_sigmas))
    throw ConfigError("lazy mixture: gmm_cutoff_sigmas must be > 0, got " + std::to_string(params_.cutoff_sigmas));
  if (rows_.empty()) {
    rows_.resize(map_->size());
    std::iota(rows_.begin(), rows_.end(), 0u);
  } else {
    member_.assign(map_->size(), -1);
    for (std::size_t m = 0; m < rows_.size(); ++m) {
      if (rows_[m] >= map_->size()) throw ConfigError("lazy mixture: row index outside the map");
      member_[rows_[m]] = static_cast<std::int32_t>(m);
    }
  }
  if (rows_.empty()) throw ConfigError("lazy mixture: no training pairs");
  params_.fallback_k = std::clamp<std::size_t>(params_.fallback_k, 1, rows_.size());
  radius_ = params_.cutoff_sigmas * std::sqrt(params_.sigma_x);
  z_ = detail::gather_columns(map_->measurements(), channels, member_.empty() ? std::vector<std::uint32_t>{} : rows_);
  if (!column_divisors.empty()) {
    if (column_divisors.size() != channels.size())
      throw ConfigError("lazy mixture: " + std::to_string(column_divisors.size()) + " column divisors for " +
                        std::to_string(channels.size()) + " channels");
    for (std::size_t j = 0; j < column_divisors.size(); ++j) {
      if (!(column_divisors[j] > 0.0) || !std::isfinite(column_divisors[j]))
        throw ConfigError("lazy mixture: column divisors must be finite and > 0");
      z_.col(static_cast<Eigen::Index>(j)) /= column_divisors[j];
    }
  }
  log_norm_t_ = -0.5 * static_cast<double>(z_.cols()) * std::log(2.0 * std::numbers::pi * params_.sigma_t);
}

ExactKernelMixture::Scratch ExactKernelMixture::make_scratch() const {
  Scratch s;
  const std::size_t cap = std::max<std::size_t>(size(), 64);
  s.idx.reserve(cap);
  s.dist.reserve(cap);
  s.log_phi.reserve(cap);
  s.log_term.reserve(cap);
  s.radius.matches.reserve(map_->size());
  return s;
}

double ExactKernelMixture::log_density(Point2 x, const double* z, Scratch& s) const {
  if (!std::isfinite(x.x) || !std::isfinite(x.y)) return kNegInf;
  const StateMatrix& X = map_->states();
  const auto d = dim();
  const double inv2sx = 0.5 / params_.sigma_x, inv2st = 0.5 / params_.sigma_t;
  map_->index().radius(x, radius_, s.idx, s.radius);
  s.log_phi.clear();
  s.log_term.clear();
  for (std::uint32_t r : s.idx) {
    const std::int32_t m = member_.empty() ? static_cast<std::int32_t>(r) : member_[r];
    if (m < 0) continue;
    const double ex = X(r, 0) - x.x, ey = X(r, 1) - x.y;
    const double lp = -(ex * ex + ey * ey) * inv2sx;
    s.log_phi.push_back(lp);
    s.log_term.push_back(lp - squared_distance(z, z_.data() + static_cast<Eigen::Index>(m) * z_.cols(), d) * inv2st);
  }
  if (!s.log_phi.empty()) return finish(s.log_phi.size(), s);
  // Off the map: the fallback_k nearest pairs (Eq. 9 over them).
  nearest_members(x, s);
  return log_density_over(x, z, s.idx, s);
}

void ExactKernelMixture::nearest_members(Point2 x, Scratch& s) const {
  const StateMatrix& X = map_->states();
  const std::size_t k = params_.fallback_k;
  if (member_.empty()) {
    map_->index().knn(x, k, s.idx, s.dist);  // map rows, which are the pairs' positions here
    return;
  }
  // A subset: brute force (rare: only beyond the cutoff radius of every pair).
  s.dist.resize(size());
  s.idx.resize(size());
  for (std::size_t m = 0; m < size(); ++m) {
    const double ex = X(rows_[m], 0) - x.x, ey = X(rows_[m], 1) - x.y;
    s.dist[m] = ex * ex + ey * ey;
    s.idx[m] = static_cast<std::uint32_t>(m);
  }
  std::nth_element(s.idx.begin(), s.idx.begin() + static_cast<std::ptrdiff_t>(k - 1), s.idx.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return s.dist[a] < s.dist[b] || (s.dist[a] == s.dist[b] && a < b); });
  s.idx.resize(k);
}

bool ExactKernelMixture::fallback_members(Point2 x, std::vector<std::uint32_t>& members, Scratch& s) const {
  members.clear();
  if (!std::isfinite(x.x) || !std::isfinite(x.y)) return false;
  map_->index().radius(x, radius_, s.idx, s.radius);
  for (std::uint32_t r : s.idx)
    if (member_.empty() || member_[r] >= 0) return false;  // a pair within the radius: log_density visits those
  nearest_members(x, s);
  members.assign(s.idx.begin(), s.idx.end());
  return true;
}

double ExactKernelMixture::log_phi(std::uint32_t m, Point2 x, double inv2sx) const {
  const StateMatrix& X = map_->states();
  const std::uint32_t r = rows_[m];
  const double ex = X(r, 0) - x.x, ey = X(r, 1) - x.y;
  return -(ex * ex + ey * ey) * inv2sx;
}

double ExactKernelMixture::log_density_over(Point2 x, const double* z, std::span<const std::uint32_t> members,
                                            Scratch& s) const {
  const double inv2sx = 0.5 / params_.sigma_x, inv2st = 0.5 / params_.sigma_t;
  s.log_phi.clear();
  s.log_term.clear();
  for (std::uint32_t m : members) {
    const double lp = log_phi(m, x, inv2sx);
    s.log_phi.push_back(lp);
    s.log_term.push_back(lp - squared_distance(z, z_.data() + static_cast<Eigen::Index>(m) * z_.cols(), dim()) * inv2st);
  }
  return finish(s.log_phi.size(), s);
}

double ExactKernelMixture::log_phi_sum(Point2 x, std::span<const std::uint32_t> members, Scratch& s) const {
  const double inv2sx = 0.5 / params_.sigma_x;
  s.log_phi.clear();
  for (std::uint32_t m : members) s.log_phi.push_back(log_phi(m, x, inv2sx));
  return log_sum_exp(s.log_phi);
}

double ExactKernelMixture::log_density_over(Point2 x, const double* z, std::span<const std::uint32_t> members,
                                            double log_phi_sum, Scratch& s) const {
  // finish's value with its second sum given.
  if (members.empty()) return kNegInf;
  const double inv2sx = 0.5 / params_.sigma_x, inv2st = 0.5 / params_.sigma_t;
  s.log_term.clear();
  for (std::uint32_t m : members)
    s.log_term.push_back(log_phi(m, x, inv2sx) -
                         squared_distance(z, z_.data() + static_cast<Eigen::Index>(m) * z_.cols(), dim()) * inv2st);
  const double v = log_norm_t_ + log_sum_exp(s.log_term) - log_phi_sum;
  return std::isfinite(v) ? v : kNegInf;
}

double ExactKernelMixture::finish(std::size_t n, Scratch& s) const {
  // log p = LSE(log phi_i + log N_i) - LSE(log phi_i); phi's constant cancels, N's is added once.
  if (n == 0) return kNegInf;
  const double num = log_sum_exp(s.log_term), den = log_sum_exp(s.log_phi);
  const double v = log_norm_t_ + num - den;
  return std::isfinite(v) ? v : kNegInf;
}

}  // namespace hapticloc
