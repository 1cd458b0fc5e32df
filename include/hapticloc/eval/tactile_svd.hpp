#pragma once
// Rank analysis of the smoothed tactile map (Section III-D): Gamma holds, for every cell of a grid
// over the map's bounds, the Eq. 6 kNN mean of one tactile sensor's channels; its singular values
// say how many independent dimensions of tactile information the sensor carries (the paper:
// 1.9361, 1.2055, 1.0716, 0.7418, 0.2446, 0.1883, 0.0664 for the middle fingertip on the bump).
//
// Gamma is analysed as the paper does, uncentred (the mean tactile vector is one of its
// directions), and also with each channel's grid mean removed (the spread about the mean); both
// spectra are reported. Pure functions over a const map: thread-safe.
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

/// BDCSVD of `m` (any shape). rank_rel_tol in (0, 1), rank_energy in (0, 1]; ConfigError otherwise.
SvdSpectrum svd_spectrum(const Eigen::MatrixXd& m, double rank_rel_tol, double rank_energy);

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
  Eigen::MatrixXd left;               ///< n x vectors: leading left singular vectors of gamma (Fig. 8)
  Eigen::MatrixXd right;              ///< m x vectors: the matching channel-space directions
};

/// Grid: cells of side grid_step whose centres lie in the map's bounds, nx = max(1, floor(width /
/// step)) (2.25 in / 0.02 in -> 112), first centre half a step inside the lower edge. ConfigError if
/// the map has no channel "tact.<sensor>.*" (listing its sensors), step <= 0, k == 0 or k > map size,
/// or the grid would exceed 4 million cells.
TactileSvd tactile_svd(const HapticMap& map, const TactileSvdConfig& config = {});

}  // namespace hapticloc
