#pragma once
// The lazy Gaussian mixture of Eq. 9, exactly, over a set of training pairs (x_i, z_i) of a map
// (all rows, or a subset such as the on-feature pairs of Eq. 11):
//   p(z | x) = eta * sum_i phi_i(x) N(z; z_i, sigma_t I),  phi_i(x) = N(x_i; x, sigma_x I),
//   eta = 1 / sum_i phi_i(x),
// i.e. a proper density in z whose weights are the normalized phi (docs/models.md says why),
// evaluated in log space (log-sum-exp). Only training states within r = cutoff_sigmas *
// sqrt(sigma_x) of x are visited (the map's neighbour index); if none lies there, the fallback_k
// nearest are used instead (the map extends by its nearest samples).
// The reference of the lattice evaluation (lattice_kernel_mixture.hpp) and its fallback.
// Immutable; const calls are thread-safe (scratch is passed in).
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "hapticloc/map/haptic_map.hpp"

namespace hapticloc {

struct KernelMixtureParams {
  double sigma_x = 0.0075;       ///< state kernel variance per axis (map length unit^2)
  double sigma_t = 0.001;        ///< measurement kernel variance per channel (channel units^2)
  double cutoff_sigmas = 4.0;    ///< visit radius in units of sqrt(sigma_x)
  std::size_t fallback_k = 30;   ///< nearest pairs used when none lies within the radius
};

class ExactKernelMixture {
 public:
  struct Scratch {
    NeighborIndex::RadiusScratch radius;
    std::vector<std::uint32_t> idx;
    std::vector<double> dist, log_phi, log_term;
  };

  /// The pairs are rows `rows` of `map` (all rows if empty), channels `channels` (non-empty).
  /// `column_divisors` (empty, or one per channel): the pairs' channel j is divided by it, so the
  /// isotropic kernel over the scaled values is Sigma_t = diag(sigma_t * d_j^2) (the per-channel
  /// shape) without a scaled copy of the map. Throws ConfigError on bad parameters or an empty set.
  ExactKernelMixture(std::shared_ptr<const HapticMap> map, std::vector<std::size_t> channels,
                     std::vector<std::uint32_t> rows, KernelMixtureParams params,
                     const std::vector<double>& column_divisors = {});

  /// A scratch sized for this mixture (no allocation in later calls).
  Scratch make_scratch() const;

  /// log p(z | x) of Eq. 9; `z` points at dim() values (the mixture's channels). Finite, or -inf.
  double log_density(Point2 x, const double* z, Scratch& s) const;

  /// The same, visiting exactly the pairs `members` (positions in 0..size()), in that order: the
  /// brute-force reference for tests, and the lattice's fallback at nodes far from every pair.
  double log_density_over(Point2 x, const double* z, std::span<const std::uint32_t> members, Scratch& s) const;

  /// Eq. 9's normalizer over `members` at x, log sum of phi (z-independent): log_density_over's, bit
  /// for bit. With it, log_density_over(x, z, members, log_phi_sum) is log_density_over(x, z,
  /// members), bit for bit, at half the exps (the lattice precomputes it at its fallback nodes).
  double log_phi_sum(Point2 x, std::span<const std::uint32_t> members, Scratch& s) const;
  double log_density_over(Point2 x, const double* z, std::span<const std::uint32_t> members, double log_phi_sum,
                          Scratch& s) const;

  /// Where no pair lies within radius() of x: the pairs log_density visits there (the fallback_k
  /// nearest, positions in 0..size()), in its order, and true; so log_density_over(x, z, members)
  /// is log_density(x, z) bit for bit, for every z. False (members empty) otherwise.
  bool fallback_members(Point2 x, std::vector<std::uint32_t>& members, Scratch& s) const;

  std::size_t size() const { return rows_.size(); }
  /// Whether the pairs are every row of the map (its neighbour index answers the fallback's
  /// nearest-pair search; a subset's is a pass over its pairs).
  bool whole_map() const { return member_.empty(); }
  std::size_t dim() const { return static_cast<std::size_t>(z_.cols()); }
  double radius() const { return radius_; }
  const KernelMixtureParams& params() const { return params_; }
  const HapticMap& map() const { return *map_; }
  /// Map row of pair m.
  std::uint32_t row(std::size_t m) const { return rows_[m]; }
  /// Measurements of the pairs (size() x dim(), row-major).
  const MeasurementMatrix& measurements() const { return z_; }
  /// -(d/2) log(2 pi sigma_t): the normalizer of N(z; z_i, sigma_t I).
  double log_norm() const { return log_norm_t_; }

 private:
  double finish(std::size_t n, Scratch& s) const;
  double log_phi(std::uint32_t m, Point2 x, double inv2sx) const;  // pair m's log phi at x
  void nearest_members(Point2 x, Scratch& s) const;  // the fallback_k nearest pairs' positions into s.idx

  std::shared_ptr<const HapticMap> map_;
  std::vector<std::uint32_t> rows_;      // pair m -> map row
  std::vector<std::int32_t> member_;     // map row -> pair m, or -1 (empty when all rows are pairs)
  MeasurementMatrix z_;                  // pairs' measurements, pair order
  KernelMixtureParams params_;
  double radius_ = 0.0;
  double log_norm_t_ = 0.0;
};

/// |a - b|^2 over d values: the one squared-distance kernel of the mixtures.
inline double squared_distance(const double* a, const double* b, std::size_t d) {
  double acc = 0.0;
  for (std::size_t c = 0; c < d; ++c) {
    const double e = a[c] - b[c];
    acc += e * e;
  }
  return acc;
}

}  // namespace hapticloc
