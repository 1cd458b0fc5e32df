#include "hapticloc/eval/map_query.hpp"

#include <cmath>

#include "hapticloc/core/error.hpp"
#include "hapticloc/models/local_gaussian_model.hpp"
#include "hapticloc/models/product_model.hpp"

namespace hapticloc {

namespace {
double score_one(const MeasurementModel& m, Point2 x, const Measurement& z) {
  StateMatrix s(1, 2);
  s << x.x, x.y;
  Eigen::VectorXd out(1);
  m.log_likelihood(s, z, out);
  return out(0);
}
}  // namespace

StateQuery query_state(const MeasurementModel& model, const ChannelLayout& layout, Point2 state, const Measurement& z) {
  if (static_cast<std::size_t>(z.size()) != layout.size())
    throw ConfigError("measurement has " + std::to_string(z.size()) + " channels, the map " +
                      std::to_string(layout.size()));
  StateQuery q;
  q.state = state;
  q.log_likelihood = score_one(model, state, z);
  const std::vector<const MeasurementModel*> parts = model.components();
  for (const auto* part : parts) {
    PartQuery pq;
    pq.name = part->name();
    for (auto c : part->channels()) pq.channels.push_back(layout.names().at(c));
    pq.log_likelihood = parts.size() == 1 ? q.log_likelihood : score_one(*part, state, z);
    pq.has_moments = part->local_moments(state, pq.mean, pq.covariance);
    q.parts.push_back(std::move(pq));
  }
  return q;
}

GridQuery query_grid(const MeasurementModel& model, Box2 bounds, double step, const Measurement& z) {
  if (!(step > 0) || !std::isfinite(step)) throw ConfigError("grid step must be > 0");
  GridQuery g;
  // Point counts as doubles first: a tiny step would overflow the integer conversion (undefined).
  const double fx = std::floor(bounds.width() / step + 1e-9) + 1, fy = std::floor(bounds.height() / step + 1e-9) + 1;
  if (!(fx * fy <= 4e6))
    throw ConfigError("grid step " + std::to_string(step) + " gives " + std::to_string(fx) + " x " + std::to_string(fy) +
                      " points, more than the limit of 4e6 points");
  g.nx = static_cast<std::size_t>(fx);
  g.ny = static_cast<std::size_t>(fy);
  const auto n = static_cast<Eigen::Index>(g.nx * g.ny);
  g.points.resize(n, 2);
  for (std::size_t j = 0; j < g.ny; ++j)
    for (std::size_t i = 0; i < g.nx; ++i) {
      const auto r = static_cast<Eigen::Index>(j * g.nx + i);
      g.points(r, 0) = bounds.x_min + static_cast<double>(i) * step;
      g.points(r, 1) = bounds.y_min + static_cast<double>(j) * step;
    }
  g.log_likelihood.resize(n);
  // One batched call per chunk: the model's per-measurement work is shared by the whole chunk.
  constexpr Eigen::Index chunk = 4096;
  for (Eigen::Index b = 0; b < n; b += chunk) {
    const Eigen::Index len = std::min(chunk, n - b);
    const StateMatrix block = g.points.middleRows(b, len);
    model.log_likelihood(block, z, g.log_likelihood.segment(b, len));
  }
  return g;
}

Measurement measurement_row(const Corpus& log, std::size_t row) {
  if (row >= log.size())
    throw InputError(log.source, 0, "", "row " + std::to_string(row) + " does not exist: the file has " +
                                            std::to_string(log.size()) + " data rows (0-based, header not counted)");
  Measurement z = log.z.row(static_cast<Eigen::Index>(row)).transpose();
  for (Eigen::Index c = 0; c < z.size(); ++c)
    if (!std::isfinite(z(c)))
      throw InputError(log.source, log.line.empty() ? 0 : log.line[row], log.channels.names()[static_cast<std::size_t>(c)],
                       "the measurement is not finite");
  return z;
}

}  // namespace hapticloc
