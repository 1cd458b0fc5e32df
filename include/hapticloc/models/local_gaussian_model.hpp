#pragma once
// The locally weighted Gaussian of Sections III-C and III-D (Eq. 4-7): for a query state x, the
// mean and covariance (1/k normalization) of the measurements of the k training states nearest x,
// plus a diagonal floor, and p(z | x) = N(z; mean(x), Sigma(x)).
//
// The floor (LocalGaussianParams::floor_fraction): (f * corpus std of channel c)^2 on the diagonal.
// It keeps degenerate neighbourhoods (identical measurements, k = 1, or tactile unit vectors whose
// covariance is rank-deficient along the sphere's normal) positive definite, and it is scale-free,
// so channels in any unit get a floor of the same relative size. LLT with a jitter fallback handles
// the rest.
//
// With a lattice, each node's Gaussian is precomputed (construction) and the engine interpolates
// the log-likelihood between nodes (measurement_model.hpp). A node's record is either the
// coefficients of its log density, a quadratic in z (d(d+1)/2 + d + 1 doubles), or, where the k
// neighbours span at most half the channels (d >= 2k, floor > 0), the same density through
// Woodbury's identity in the neighbourhood's k dimensions (k(k+1)/2 + k + 2 doubles and k indices):
// exact algebra, not an approximation (local_gaussian_model.cpp, low-rank form). Off the map the k
// nearest samples are still the map's edge: the model extends the map by its nearest neighbourhood,
// so results stay finite. Immutable; const calls are thread-safe.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hapticloc/map/haptic_map.hpp"
#include "hapticloc/models/measurement_model.hpp"

namespace hapticloc {

struct LocalGaussianParams {
  std::size_t k = 30;           ///< neighbours (Eq. 4-7); 1 <= k <= map size
  double floor_fraction = 0.05; ///< >= 0; 0 = the paper's Eq. 5 without floor
};

class LocalGaussianModel final : public MeasurementModel {
 public:
  /// `channels`: non-empty, distinct indices into map->channels(). `lattice`: nodes at which the
  /// moments are precomputed (nullopt: exact at every call). Throws ConfigError on bad arguments.
  LocalGaussianModel(std::shared_ptr<const HapticMap> map, std::vector<std::size_t> channels,
                     LocalGaussianParams params = {}, std::optional<StateLattice> lattice = std::nullopt,
                     std::string name = "local-gaussian");

  std::string name() const override { return name_; }
  const std::vector<std::size_t>& channels() const override { return sorted_channels_; }
  std::unique_ptr<ModelWorkspace> make_workspace() const override;
  const StateLattice* lattice() const override { return lattice_ ? &*lattice_ : nullptr; }
  void prepare(const Measurement& z, ModelWorkspace& ws) const override;
  void exact_log_likelihood(const double* xy, std::size_t n, double* out, ModelWorkspace& ws) const override;
  void node_log_likelihood(std::span<const std::uint32_t> nodes, double* out, ModelWorkspace& ws) const override;
  bool has_cell_bound() const override { return lattice_.has_value(); }
  /// The largest of the cell's nodes' Gaussian normalizers, their values' maximum over z.
  void cell_log_likelihood_bound(std::span<const std::uint32_t> cells, double* out, ModelWorkspace& ws) const override;
  /// A node reads its record once: about one multiply-add per double.
  double node_cost() const override { return node_bytes() / sizeof(double); }
  double node_bytes() const override {
    return static_cast<double>(stride_ * sizeof(double) + (low_rank_ ? params_.k * sizeof(std::uint32_t) : 0));
  }

  /// Eq. 4/5 (6/7) at x: mean_out (d) and cov_out (d x d) of the k nearest training measurements,
  /// cov_out including the floor (floor_variance() on the diagonal). Channels in the order given.
  void moments(Point2 x, Eigen::VectorXd& mean_out, Eigen::MatrixXd& cov_out) const;
  bool local_moments(Point2 x, Eigen::VectorXd& mean, Eigen::MatrixXd& cov) const override {
    moments(x, mean, cov);
    return true;
  }

  /// The diagonal added to every local covariance, one entry per channel in the order given.
  const Eigen::VectorXd& floor_variance() const { return floor_; }
  std::size_t k() const { return params_.k; }
  const LocalGaussianParams& params() const { return params_; }
  /// Lattice nodes kept in the direct form because their neighbourhood is ill-conditioned (see
  /// local_gaussian_model.cpp, needs_direct_form): 0 at the default floor on a well-sampled map.
  std::size_t direct_form_nodes() const {
    const std::size_t d = channels_.size();
    return direct_.size() / (1 + d + d * (d + 1) / 2);
  }
  /// Whether the lattice's records use the low-rank (Woodbury) form: d >= 2k, a floor, and its
  /// rounding bound below 1e-6 nats at every node (else the quadratic form).
  bool low_rank() const { return low_rank_; }
  /// Whether a model of d channels and k neighbours may use the low-rank form (given a floor).
  static bool low_rank_applies(std::size_t d, std::size_t k, double floor_fraction) {
    return floor_fraction > 0.0 && d >= 2 * k;
  }
  /// Doubles per lattice node of the quadratic form for d channels: the lattice's memory budget
  /// (choose_lattice). The budget does not count the smaller low-rank form on purpose: the record
  /// form is a speed choice and changes values only by rounding, so it must not change the lattice
  /// (whose spacing sets the interpolation's error, and so the filter's results).
  static double doubles_per_node(std::size_t d) { return 1.0 + static_cast<double>(d) + 0.5 * static_cast<double>(d * (d + 1)); }
  /// Bytes a node's record takes in the low-rank form (k neighbours): its doubles and k indices.
  static double low_rank_node_bytes(std::size_t k) {
    return 8.0 * (2.0 + static_cast<double>(k) + 0.5 * static_cast<double>(k * (k + 1))) + 4.0 * static_cast<double>(k);
  }

 private:
  std::shared_ptr<const HapticMap> map_;
  std::vector<std::size_t> channels_, sorted_channels_;
  LocalGaussianParams params_;
  std::string name_;
  MeasurementMatrix zc_;     // training measurements of channels_, contiguous (n x d)
  Eigen::VectorXd floor_;
  std::optional<StateLattice> lattice_;
  // The quadratic form: per node, Eq. 6 as a dot product with the measurement's features
  // (local_gaussian_model.cpp, node_dots), in channels scaled by center_ and scale_ (the corpus mean
  // and std of each channel); short records term by term in groups of four consecutive nodes
  // (record_at, group_ = 4), long ones one row per node (group_ = 1).
  std::vector<double> nodes_;
  Eigen::VectorXd center_, scale_;
  // The nodes kept in the direct form (ill-conditioned, see needs_direct_form): per node (log_c,
  // mean, W = L^-1 packed by rows); their rows in nodes_ point here.
  std::vector<double> direct_;
  std::size_t stride_ = 0;
  std::size_t group_ = 1;  // the quadratic form's records: nodes per group (1: one row per node)
  // The low-rank form (local_gaussian_model.cpp): per node (log_c, |m|^2, c (k), M packed by rows)
  // in nodes_, its k neighbours in nbr_; channels whitened by the floor: y = (z - center_) .* white_.
  bool low_rank_ = false;
  Eigen::VectorXd white_; // 1 / sqrt(floor_)
  std::vector<std::uint32_t> nbr_;
  std::vector<double> node_log_c_;  // per node: log of its Gaussian's normalizer (cell_log_likelihood_bound)

  void build_quadratic_form();
  bool build_low_rank_form();
};

}  // namespace hapticloc
