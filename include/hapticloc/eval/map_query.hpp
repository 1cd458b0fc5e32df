#pragma once
// Inspecting a map through a measurement model (`hapticloc query`): the model's log-likelihood of
// one measurement at given states, per part of a product model (Eq. 8), with the local mean and
// covariance of the parts that have them (LocalGaussianModel, Eq. 4-7); and the same
// log-likelihood over a grid. Const over the model: thread-safe.
#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "hapticloc/core/channels.hpp"
#include "hapticloc/core/types.hpp"
#include "hapticloc/io/corpus.hpp"
#include "hapticloc/models/measurement_model.hpp"

namespace hapticloc {

struct PartQuery {
  std::string name;                   ///< the part's model name, e.g. "proprio+tactile/middle_tip"
  std::vector<std::string> channels;  ///< channel names the part reads
  double log_likelihood = 0;          ///< log p(z_part | x)
  bool has_moments = false;           ///< the part is a local Gaussian: mean and covariance are set
  Eigen::VectorXd mean;               ///< Eq. 4/6 at x (channels order)
  Eigen::MatrixXd covariance;         ///< Eq. 5/7 at x, including the model's floor
};

struct StateQuery {
  Point2 state;
  double log_likelihood = 0;          ///< the whole model: sum of the parts' values
  std::vector<PartQuery> parts;       ///< a ProductModel's parts, else the model itself
};

/// `z` in the layout's channel order (the map's), finite in the model's channels.
StateQuery query_state(const MeasurementModel& model, const ChannelLayout& layout, Point2 state,
                       const Measurement& z);

struct GridQuery {
  std::size_t nx = 0, ny = 0;         ///< grid points along x, y; point (i, j) is row j * nx + i
  StateMatrix points;                 ///< x_min + i * step, y_min + j * step, inside `bounds`
  Eigen::VectorXd log_likelihood;     ///< one per point (finite or -inf)
};

/// The model's log-likelihood of `z` on a grid with spacing `step` over `bounds` (both edges
/// included when the width is a multiple of the step). ConfigError if step <= 0 or the grid would
/// exceed 4 million points.
GridQuery query_grid(const MeasurementModel& model, Box2 bounds, double step, const Measurement& z);

/// Measurement of data row `row` (0-based, the header not counted) of `log`. InputError naming the
/// file and the row's source line if the row does not exist or has a non-finite value.
Measurement measurement_row(const Corpus& log, std::size_t row);

}  // namespace hapticloc
