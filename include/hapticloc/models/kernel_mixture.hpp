#pragma once
// The lazy Gaussian mixture of Eq. 9 over one fixed set of training pairs (x_i, z_i):
//   p(z | x) = eta * sum_i phi_i(x) N(z; z_i, sigma_t I),  phi_i(x) = N(x_i; x, sigma_x I),
//   eta = 1 / sum_i phi_i(x),
// i.e. a proper density in z whose weights are the normalized phi (docs/models.md says why).
// Only training states within r = cutoff_sigmas * sqrt(sigma_x) of x are visited; if none lie there,
// the `fallback_k` nearest are used instead (the map extends by its nearest samples).
// For speed the pairs are stored sorted into a uniform grid of cells of side r/4 (row-major), so the
// disc around x is a few contiguous runs of memory, one per grid row; the NeighborIndex serves the
// fallback. The exps run vectorized (Eigen) over the visited terms.
// Immutable after construction; const calls are thread-safe (scratch is passed in).
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "hapticloc/core/types.hpp"
#include "hapticloc/map/neighbor_index.hpp"

namespace hapticloc {

struct KernelMixtureParams {
  double sigma_x = 0.0075;       ///< inches^2 (state kernel variance, per axis)
  double sigma_t = 0.001;        ///< channel units^2 (measurement kernel variance, per channel)
  double cutoff_sigmas = 4.0;    ///< visit radius in units of sqrt(sigma_x)
  std::size_t fallback_k = 30;   ///< nearest points used when none lies within the radius
  /// > 0: the state is rounded to the nearest node of a lattice of this spacing (inches), and so are
  /// the training states; phi then factorizes, phi = A[|dx|] A[|dy|] in lattice steps, and Eq. 9 at
  /// a node is a separable Gaussian blur of the per-cell sums of psi (docs/models.md), truncated to
  /// the square of half-side ceil(r / h) steps instead of the disc of radius r. 0 = exact.
  double grid_cell = 0.0;
};

class KernelMixture {
 public:
  /// Per-call scratch (one per thread); reused across particles so the loop does not allocate.
  struct Scratch {
    std::vector<std::uint32_t> idx;
    std::vector<double> dist;
    Eigen::ArrayXd log_phi, log_term;
    // Filled by prepare(): psi_i = exp(-(|z - z_i|^2 - dz2_min) / (2 sigma_t)) in grid order.
    Eigen::ArrayXd psi, psi_visit;
    double dz2_min = 0.0;
    const double* prepared_for = nullptr;
    // Lattice mode: log p at each node visited since prepare() (key = packed node indices) where
    // the separable path does not apply (off, underflow, off the map).
    std::unordered_map<std::uint64_t, double> node_cache;
    // Separable lattice path: psi summed per lattice cell, and its blur along x, computed lazily per
    // (row, node column) and valid where row_stamp == epoch.
    std::vector<double> cell_psi, row_blur;
    std::vector<std::uint32_t> row_stamp;
    std::uint32_t epoch = 0;
  };

  /// `states` (n x 2, inches) and `z` (n x d) pair row by row; n >= 1, d >= 1. Throws ConfigError
  /// on bad sizes or non-positive parameters.
  KernelMixture(StateMatrix states, MeasurementMatrix z, KernelMixtureParams params);

  /// log p(z | x) of Eq. 9; `z` points at d values. Finite, or -inf if every term underflows.
  double log_density(Point2 x, const double* z, Scratch& scratch) const;

  /// Per-measurement work, once per call: the z-dependent factor of every term of Eq. 9. After it,
  /// log_density(x, z, scratch) with the same `z` pointer costs one exp per visited pair instead of
  /// two and no d-dimensional distance; terms that underflow fall back to the exact log path.
  /// Worth it when the particles together visit more pairs than size().
  void prepare(const double* z, Scratch& scratch) const;

  /// The same, visiting exactly the training pairs `idx` (indices in construction order): the
  /// reference for tests and the fallback path.
  double log_density_over(Point2 x, const double* z, const std::vector<std::uint32_t>& idx, Scratch& scratch) const;

  std::size_t size() const { return static_cast<std::size_t>(z_.rows()); }
  std::size_t dim() const { return static_cast<std::size_t>(z_.cols()); }
  double radius() const { return radius_; }
  const KernelMixtureParams& params() const { return params_; }
  const StateMatrix& states() const { return index_.points(); }
  const MeasurementMatrix& measurements() const { return z_; }

 private:
  double finish(std::size_t n, Scratch& s) const;
  void build_separable_lattice();
  double prepared_log_density(Point2 x, const double* z, Scratch& s) const;  // at x, no lattice
  // Eq. 9 at lattice node (fx, fy) by the separable path; NaN if it does not apply there.
  double separable_log_density(long fx, long fy, Scratch& s) const;
  // The same sum in log space (when psi underflowed), visiting the pairs of the window.
  double separable_log_space(long fx, long fy, const double* z, Scratch& s) const;
  double exact_log_density(Point2 x, const double* z, Scratch& s) const;
  /// Calls visit(n, i, |x_i - x|^2) for the n-th grid-sorted training point i within the cutoff
  /// radius of x (Eq. 9's radius query), scratch reserved; returns how many were visited.
  template <class Visit>
  std::size_t visit_within_cutoff(Point2 x, Scratch& s, Visit&& visit) const { return visit_within(x, radius_, s, visit); }
  template <class Visit>
  std::size_t visit_within(Point2 x, double radius, Scratch& s, Visit&& visit) const;

  NeighborIndex index_;       // states in construction order (fallback kNN)
  MeasurementMatrix z_;       // construction order
  // Grid-sorted copies: cell (cx, cy) holds rows cell_start_[cy * ncx_ + cx] .. cell_start_[... + 1].
  StateMatrix gx_;
  MeasurementMatrix gz_;
  std::vector<std::uint32_t> cell_start_;
  double x0_ = 0.0, y0_ = 0.0, cell_ = 1.0;
  long ncx_ = 1, ncy_ = 1;
  KernelMixtureParams params_;
  double radius_;
  double log_norm_t_;   // -(d/2) log(2 pi sigma_t)
  // Separable lattice path (empty lattice_phi_: off). Training states rounded to lattice cells of
  // the box [lx0_, lx0_ + lw_) x [ly0_, ly0_ + lh_) (lattice steps); cell_of_[i] = cell of the i-th
  // grid-sorted pair; lattice_phi_[k] = exp(-(k h)^2 / (2 sigma_x)), k = 0..half_; den_ = sum of phi
  // over the window at every node of the box grown by half_ on each side.
  std::vector<std::uint32_t> cell_of_;
  std::vector<double> lattice_phi_, den_;
  long lx0_ = 0, ly0_ = 0, lw_ = 0, lh_ = 0, half_ = 0;
};

}  // namespace hapticloc
