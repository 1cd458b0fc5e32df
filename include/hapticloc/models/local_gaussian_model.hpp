#pragma once
// The locally weighted Gaussian of Sections III-C and III-D (Eq. 4-7): for a query state x, the
// mean and covariance (1/k normalization) of the measurements of the k training states nearest x,
// plus a diagonal floor, and p(z | x) = N(z; mean(x), Sigma(x)).
//
// The floor (ModelConfig::floor_fraction): (f * corpus std of channel c)^2 on the diagonal. It keeps
// degenerate neighbourhoods (identical measurements, k = 1, or tactile unit vectors whose covariance
// is rank-deficient along the sphere's normal) positive definite, and it is scale-free, so channels
// in any unit get a floor of the same relative size. LLT with a jitter fallback handles the rest.
//
// Off the map the k nearest samples are still the map's edge: the model extends the map by its
// nearest neighbourhood, so results stay finite. Immutable; const calls are thread-safe.
#include <memory>
#include <string>
#include <vector>

#include "hapticloc/map/haptic_map.hpp"
#include "hapticloc/models/measurement_model.hpp"

namespace hapticloc {

class LocalGaussianModel final : public MeasurementModel {
 public:
  /// `channels`: non-empty, distinct indices into map->channels(). Requires 1 <= k <= map->size()
  /// and floor_fraction >= 0 (0 = the paper's Eq. 5 without floor; the jitter fallback then applies).
  /// Throws ConfigError otherwise.
  /// `grid_cell` > 0 (ModelConfig::state_grid): the moments and Cholesky factors are precomputed at the
  /// nodes of a lattice of that spacing (inches) covering the map plus 0.1 in, and a state is scored
  /// at its nearest node; states off that lattice are scored exactly. 0 = exact at every call.
  LocalGaussianModel(std::shared_ptr<const HapticMap> map, std::vector<std::size_t> channels, std::size_t k = 30,
                     double floor_fraction = 0.05, std::string name = "local-gaussian", double grid_cell = 0.0);

  std::string name() const override { return name_; }
  std::vector<std::size_t> channels() const override { return channels_; }
  void log_likelihood(const StateMatrix& states, const Measurement& z,
                      Eigen::Ref<Eigen::VectorXd> out) const override;

  /// Eq. 4/5 (6/7) at x: mean_out (d) and cov_out (d x d) of the k nearest training measurements,
  /// cov_out including the floor (floor_variance() on the diagonal).
  void moments(Point2 x, Eigen::VectorXd& mean_out, Eigen::MatrixXd& cov_out) const;

  /// The diagonal added to every local covariance, one entry per channel of channels().
  const Eigen::VectorXd& floor_variance() const { return floor_; }
  std::size_t k() const { return k_; }
  /// Lattice spacing in use (0 = exact; also 0 if the lattice would exceed 2^21 nodes).
  double grid_cell() const { return grid_.empty() ? 0.0 : h_; }

 private:
  std::shared_ptr<const HapticMap> map_;
  std::vector<std::size_t> channels_;
  std::size_t k_;
  std::string name_;
  MeasurementMatrix zc_;     // training measurements of channels_, contiguous (n x d)
  Eigen::VectorXd floor_;
  // Lattice of precomputed moments: node (ix, iy) = (ix0_ + i, iy0_ + j) * h_, row-major j * nx_ + i.
  struct Node {
    double log_c;  // -(log|Sigma| + d log 2 pi) / 2, or -inf if the factorization failed
  };
  double h_ = 0.0;
  long ix0_ = 0, iy0_ = 0, nx_ = 0, ny_ = 0;
  std::vector<Node> grid_;
  std::vector<double> mean_;   // d per node
  std::vector<double> lower_;  // d x d per node, row-major lower Cholesky factor
};

}  // namespace hapticloc
