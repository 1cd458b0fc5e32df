#pragma once
// Rank analysis of the smoothed tactile map (Section III-D): Gamma holds, for every cell of a grid
// over the map's bounds, the Eq. 6 kNN mean of one tactile sensor's channels; its singular values
// say how many independent dimensions of tactile information the sensor carries (the paper:
// 1.9361, 1.2055, 1.0716, 0.7418, 0.2446, 0.1883, 0.0664 for the middle fingertip on the bump).
//
// Gamma is analysed in three forms: uncentred (the mean tactile vector is one of its directions),
// centred (each channel's grid mean removed) and standardized, the paper's form: centred and each
// column scaled to unit norm (its sigma_i^2 sum to 7.000 for its 7 channels, and its sigma_1^2 / 7 =
// 0.54 rules out uncentred columns, where the mean direction dominates). Pure functions over a const
// map: thread-safe.
#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "hapticloc/core/types.hpp"
#include "hapticloc/map/haptic_map.hpp"

namespace hapticloc {

struct TactileSvdConfig {
  std::string sensor = "middle_tip";  ///< channels "tact.<sensor>.*"
  double grid_step = 0.02;            ///< inches (paper: 0.02)
  std::size_t k = 30;                 ///< neighbours of the Eq. 6 mean (paper: 30)
  double rank_rel_tol = 1e-3;         ///< numerical rank: #{sigma_i > rank_rel_tol * sigma_1}
  double rank_energy = 0.99;          ///< energy rank: fewest sigma_i holding this share of sum sigma^2
  std::size_t vectors = 4;            ///< leading singular vectors kept (paper's Fig. 8: 4)
};

/// Singular values of a matrix, largest first, and the two rank measures of TactileSvdConfig.
struct SvdSpectrum {
  Eigen::VectorXd values;      ///< sigma_1 >= sigma_2 >= ...
  Eigen::VectorXd normalized;  ///< values / sigma_1 (all zero if sigma_1 == 0)
  std::size_t rank_tol = 0;    ///< #{sigma_i > rank_rel_tol * sigma_1}
  std::size_t rank_energy = 0; ///< smallest r with sum_{i<=r} sigma_i^2 >= rank_energy * sum sigma^2
};

/// Singular values of `m` (any shape; Eigen's QR-preconditioned JacobiSVD). rank_rel_tol in (0, 1), rank_energy in (0, 1]; ConfigError otherwise.
SvdSpectrum svd_spectrum(const Eigen::MatrixXd& m, double rank_rel_tol, double rank_energy);

/// Gamma in the paper's form (Section III-D): each column's mean removed, then the column scaled to
/// unit norm, so the sigma_i^2 of the result are the eigenvalues of the channels' correlation matrix
/// over the grid and sum to the number of varying columns. A column that does not vary over the grid
/// (centred norm <= 1e-12 times its uncentred norm, or zero) carries no information and stays all
/// zero: it adds a zero singular value instead of blowing rounding noise up to a unit dimension.
Eigen::MatrixXd standardize_columns(const Eigen::MatrixXd& gamma);

/// The paper's shape of the standardized spectrum (Section III-D, bump: 1 : 0.62 : 0.55 : 0.38 : 0.13 :
/// 0.10 : 0.03): four dominant dimensions, sigma_4/sigma_1 >= fourth_min and sigma_5/sigma_1 <= fifth_max.
struct FourDominantShape {
  double fourth_min = 0.3;
  double fifth_max = 0.2;
};
/// Whether a normalized spectrum (sigma / sigma_1, largest first) has that shape; false with fewer than 5 values.
bool four_dominant(const Eigen::VectorXd& normalized, const FourDominantShape& shape = {});

struct TactileSvd {
  std::string sensor;
  std::vector<std::string> channels;  ///< the sensor's channel names, Gamma's column order
  Box2 bounds;                        ///< the map's bounds (inches)
  double grid_step = 0;
  std::size_t nx = 0, ny = 0;         ///< cells along x and y; cell (i, j) is row j * nx + i
  StateMatrix cells;                  ///< n x 2 cell centres, inches
  Eigen::MatrixXd gamma;              ///< n x m: Eq. 6 at each cell (uncentred, as the paper)
  SvdSpectrum uncentred;              ///< spectrum of gamma (the paper's analysis)
  SvdSpectrum centred;                ///< spectrum of gamma minus its column means
  SvdSpectrum standardized;           ///< spectrum of standardize_columns(gamma): the paper's form
  Eigen::MatrixXd left;               ///< n x vectors: leading left singular vectors of gamma (Fig. 8)
  Eigen::MatrixXd right;              ///< m x vectors: the matching channel-space directions
};

/// Grid: cells of side grid_step whose centres lie in the map's bounds, nx = max(1, floor(width /
/// step)) (2.25 in / 0.02 in -> 112), first centre half a step inside the lower edge. ConfigError if
/// the map has no channel "tact.<sensor>.*" (listing its sensors), step <= 0, k == 0 or k > map size,
/// or the grid would exceed 4 million cells.
TactileSvd tactile_svd(const HapticMap& map, const TactileSvdConfig& config = {});

}  // namespace hapticloc
