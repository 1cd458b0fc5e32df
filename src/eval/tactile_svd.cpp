#include "hapticloc/eval/tactile_svd.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "hapticloc/core/error.hpp"
#include "hapticloc/core/limits.hpp"

namespace hapticloc {

SvdSpectrum svd_spectrum(const Eigen::MatrixXd& m, double rank_rel_tol, double rank_energy) {
  if (!(rank_rel_tol > 0 && rank_rel_tol < 1)) throw ConfigError("SVD rank tolerance must be in (0, 1)");
  if (!(rank_energy > 0 && rank_energy <= 1)) throw ConfigError("SVD energy share must be in (0, 1]");
  SvdSpectrum s;
  if (m.size() == 0) return s;
  // JacobiSVD (QR-preconditioned): as accurate for these few-column matrices, and a third of
  // BDCSVD's compile time (BDCSVD instantiates JacobiSVD too).
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(m);
  s.values = svd.singularValues();
  const double s1 = s.values.size() ? s.values(0) : 0.0;
  s.normalized = s1 > 0 ? Eigen::VectorXd(s.values / s1) : Eigen::VectorXd::Zero(s.values.size());
  const double total = s.values.squaredNorm();
  double acc = 0;
  for (Eigen::Index i = 0; i < s.values.size(); ++i) {
    if (s.values(i) > rank_rel_tol * s1) ++s.rank_tol;
    if (total > 0 && acc < rank_energy * total) {
      acc += s.values(i) * s.values(i);
      ++s.rank_energy;
    }
  }
  return s;
}

Eigen::MatrixXd standardize_columns(const Eigen::MatrixXd& gamma) {
  Eigen::MatrixXd c = gamma.rowwise() - gamma.colwise().mean();
  for (Eigen::Index j = 0; j < c.cols(); ++j) {
    const double n = c.col(j).norm();
    if (n > 1e-12 * gamma.col(j).norm() && std::isfinite(n))
      c.col(j) /= n;
    else
      c.col(j).setZero();  // a constant channel: no information, no unit dimension of rounding noise
  }
  return c;
}

bool four_dominant(const Eigen::VectorXd& s, const FourDominantShape& shape) {
  return s.size() >= 5 && s(3) >= shape.fourth_min && s(4) <= shape.fifth_max;
}

TactileSvd tactile_svd(const HapticMap& map, const TactileSvdConfig& cfg) {
  if (!(cfg.grid_step > 0) || !std::isfinite(cfg.grid_step)) throw ConfigError("SVD grid step must be > 0");
  if (cfg.k == 0 || cfg.k > map.size() || cfg.k > limits::kMaxK)
    throw ConfigError("SVD k must be in [1, " + std::to_string(map.size()) + "] (the map's size)");
  TactileSvd r;
  r.sensor = cfg.sensor;
  const std::string prefix = "tact." + cfg.sensor + ".";
  std::vector<std::size_t> cols;
  for (std::size_t c = 0; c < map.channels().size(); ++c)
    if (map.channels().names()[c].rfind(prefix, 0) == 0) {
      cols.push_back(c);
      r.channels.push_back(map.channels().names()[c]);
    }
  if (cols.empty()) {
    std::string list;
    for (const auto& s : map.channels().tactile_sensors()) list += (list.empty() ? "" : ", ") + s;
    throw ConfigError("the map has no tactile sensor '" + cfg.sensor + "' (channels " + prefix +
                      "*); its sensors: " + (list.empty() ? "none" : list));
  }
  r.bounds = map.bounds();
  r.grid_step = cfg.grid_step;
  // Cell counts as doubles first: a tiny step would overflow the integer conversion (undefined).
  const double fx = std::max(1.0, std::floor(r.bounds.width() / cfg.grid_step + 1e-9));
  const double fy = std::max(1.0, std::floor(r.bounds.height() / cfg.grid_step + 1e-9));
  if (!(fx * fy <= limits::kMaxGridPoints))
    throw ConfigError("SVD grid step " + std::to_string(cfg.grid_step) + " gives " + std::to_string(fx) + " x " +
                      std::to_string(fy) + " cells, more than the limit of 4e6 cells");
  r.nx = static_cast<std::size_t>(fx);
  r.ny = static_cast<std::size_t>(fy);
  const std::size_t n = r.nx * r.ny, m = cols.size();
  r.cells.resize(static_cast<Eigen::Index>(n), 2);
  r.gamma.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(m));
  std::vector<std::uint32_t> idx;
  std::vector<double> dist;
  const auto& z = map.measurements();
  for (std::size_t j = 0; j < r.ny; ++j)
    for (std::size_t i = 0; i < r.nx; ++i) {
      const auto row = static_cast<Eigen::Index>(j * r.nx + i);
      // Cell centres: the grid is centred in the bounds when the width is not a multiple of the step.
      const double ox = 0.5 * (r.bounds.width() - static_cast<double>(r.nx) * cfg.grid_step);
      const double oy = 0.5 * (r.bounds.height() - static_cast<double>(r.ny) * cfg.grid_step);
      const Point2 c{r.bounds.x_min + std::max(0.0, ox) + (static_cast<double>(i) + 0.5) * cfg.grid_step,
                     r.bounds.y_min + std::max(0.0, oy) + (static_cast<double>(j) + 0.5) * cfg.grid_step};
      r.cells(row, 0) = c.x;
      r.cells(row, 1) = c.y;
      map.index().knn(c, cfg.k, idx, dist);
      for (std::size_t q = 0; q < m; ++q) {
        double s = 0;
        for (auto t : idx) s += z(t, static_cast<Eigen::Index>(cols[q]));
        r.gamma(row, static_cast<Eigen::Index>(q)) = s / static_cast<double>(idx.size());  // Eq. 6
      }
    }
  r.uncentred = svd_spectrum(r.gamma, cfg.rank_rel_tol, cfg.rank_energy);
  const Eigen::MatrixXd centred = r.gamma.rowwise() - r.gamma.colwise().mean();
  r.centred = svd_spectrum(centred, cfg.rank_rel_tol, cfg.rank_energy);
  r.standardized = svd_spectrum(standardize_columns(r.gamma), cfg.rank_rel_tol, cfg.rank_energy);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(r.gamma, Eigen::ComputeThinU | Eigen::ComputeThinV);
  // The thin U has min(cells, channels) columns: a grid of fewer cells than `vectors` has fewer vectors.
  const auto v = std::min({static_cast<Eigen::Index>(cfg.vectors), svd.matrixU().cols(), svd.matrixV().cols()});
  r.left = svd.matrixU().leftCols(v);
  r.right = svd.matrixV().leftCols(v);
  // Sign convention: each vector's largest-magnitude grid entry is positive (SVD signs are arbitrary).
  for (Eigen::Index q = 0; q < v; ++q) {
    Eigen::Index at = 0;
    r.left.col(q).cwiseAbs().maxCoeff(&at);
    if (r.left(at, q) < 0) {
      r.left.col(q) *= -1;
      r.right.col(q) *= -1;
    }
  }
  return r;
}

}  // namespace hapticloc
