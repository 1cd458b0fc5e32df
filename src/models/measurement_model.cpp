#include "hapticloc/models/measurement_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "hapticloc/core/error.hpp"

namespace hapticloc {

namespace {
constexpr double kNegInf = -std::numeric_limits<double>::infinity();

// Bilinear interpolation of log values; a corner at -inf with positive weight gives -inf.
inline double bilinear(double v00, double v10, double v01, double v11, double fx, double fy) {
  if (v00 > kNegInf && v10 > kNegInf && v01 > kNegInf && v11 > kNegInf) {
    // Lerp form: equal corners give exactly their value.
    const double a = v00 + fx * (v10 - v00), b = v01 + fx * (v11 - v01);
    return a + fy * (b - a);
  }
  const double w00 = (1.0 - fx) * (1.0 - fy), w10 = fx * (1.0 - fy), w01 = (1.0 - fx) * fy, w11 = fx * fy;
  double acc = 0.0;
  const double v[4] = {v00, v10, v01, v11}, w[4] = {w00, w10, w01, w11};
  for (int k = 0; k < 4; ++k) {
    if (w[k] == 0.0) continue;
    if (!(v[k] > kNegInf)) return kNegInf;
    acc += w[k] * v[k];
  }
  return acc;
}
}  // namespace

void MeasurementModel::log_likelihood(const StateMatrix& states, const Measurement& z,
                                      Eigen::Ref<Eigen::VectorXd> out, ModelWorkspace& ws) const {
  if (out.size() != states.rows())
    throw ConfigError("model '" + name() + "': output has " + std::to_string(out.size()) + " entries for " +
                      std::to_string(states.rows()) + " states");
  const auto n = static_cast<std::size_t>(states.rows());
  if (n > ws.reserved) {
    reserve(n, ws);
    ws.reserved = n;
  }
  prepare(z, ws);
  if (out.innerStride() != 1) throw ConfigError("model '" + name() + "': output must be contiguous");
  evaluate_prepared(states.data(), static_cast<std::size_t>(states.rows()), out.data(), ws);
}

void MeasurementModel::log_likelihood(const StateMatrix& states, const Measurement& z,
                                      Eigen::Ref<Eigen::VectorXd> out) const {
  const auto ws = make_workspace();
  log_likelihood(states, z, out, *ws);
}

void MeasurementModel::reserve(std::size_t n, ModelWorkspace& ws) const {
  const std::size_t nodes = lattice() ? std::min(lattice()->nodes(), 4 * n) : 0;
  ws.cell.reserve(n);
  ws.frac.reserve(2 * n);
  ws.off_rows.reserve(n);
  ws.off_xy.reserve(2 * n);
  ws.off_out.reserve(n);
  ws.new_nodes.reserve(nodes);
  ws.new_values.reserve(nodes);
  if (lattice() && ws.node_stamp.size() != lattice()->nodes()) {
    ws.node_stamp.assign(lattice()->nodes(), 0);
    ws.node_value.assign(lattice()->nodes(), 0.0);
    ws.epoch = 0;
  }
}

void MeasurementModel::node_log_likelihood(std::span<const std::uint32_t>, double*, ModelWorkspace&) const {
  throw ConfigError("model '" + name() + "' has no lattice");
}

void MeasurementModel::evaluate_prepared(const double* xy, std::size_t n, double* out, ModelWorkspace& ws) const {
  const StateLattice* lat = lattice();
  if (!lat) {
    exact_log_likelihood(xy, n, out, ws);
    return;
  }
  const std::size_t nodes = lat->nodes();
  if (ws.node_stamp.size() != nodes) {
    ws.node_stamp.assign(nodes, 0);
    ws.node_value.assign(nodes, 0.0);
    ws.epoch = 0;
  }
  if (++ws.epoch == 0) {  // wrapped: stamps of 2^32 calls ago would look current
    std::fill(ws.node_stamp.begin(), ws.node_stamp.end(), 0u);
    ws.epoch = 1;
  }
  const std::uint32_t epoch = ws.epoch;
  ws.cell.resize(n);
  ws.frac.resize(2 * n);
  ws.new_nodes.clear();
  ws.off_rows.clear();
  const auto nx = static_cast<std::uint32_t>(lat->nx);
  auto touch = [&](std::uint32_t node) {
    if (ws.node_stamp[node] != epoch) {
      ws.node_stamp[node] = epoch;
      ws.new_nodes.push_back(node);
    }
  };
  // 1. Locate every state; collect the nodes of their cells not yet known this call.
  for (std::size_t r = 0; r < n; ++r) {
    long i = 0, j = 0;
    double fx = 0.0, fy = 0.0;
    Point2 x{xy[2 * r], xy[2 * r + 1]};
    if (std::isfinite(x.x) && std::isfinite(x.y)) {
      // Beyond the lattice (a quarter of the map's extent past its training states, see
      // choose_lattice) a state takes the value at the nearest point of the lattice: the model there
      // is already the map edge's nearest neighbourhood. Keeps the per-step cost bounded by nodes.
      const Point2 lo = lat->node(0, 0), hi = lat->node(lat->nx - 1, lat->ny - 1);
      x = {std::clamp(x.x, lo.x, hi.x), std::clamp(x.y, lo.y, hi.y)};
    }
    if (!lat->locate(x, i, j, fx, fy)) {
      ws.cell[r] = -1;
      ws.off_rows.push_back(static_cast<std::uint32_t>(r));
      continue;
    }
    const auto c = static_cast<std::uint32_t>(lat->index(i, j));
    ws.cell[r] = c;
    ws.frac[2 * r] = fx;
    ws.frac[2 * r + 1] = fy;
    touch(c);
    touch(c + 1);
    touch(c + nx);
    touch(c + nx + 1);
  }
  // 2. The model at the new nodes, once each.
  if (!ws.new_nodes.empty()) {
    ws.new_values.resize(ws.new_nodes.size());
    node_log_likelihood(ws.new_nodes, ws.new_values.data(), ws);
    for (std::size_t k = 0; k < ws.new_nodes.size(); ++k) {
      const double v = ws.new_values[k];
      ws.node_value[ws.new_nodes[k]] = std::isnan(v) ? kNegInf : v;
    }
  }
  // 3. Each state: bilinear interpolation of its cell's log values.
  const double* nv = ws.node_value.data();
  for (std::size_t r = 0; r < n; ++r) {
    const std::int64_t c = ws.cell[r];
    if (c < 0) continue;
    const auto u = static_cast<std::size_t>(c);
    out[r] = bilinear(nv[u], nv[u + 1], nv[u + nx], nv[u + nx + 1], ws.frac[2 * r], ws.frac[2 * r + 1]);
  }
  // 4. States off the lattice: exactly.
  if (!ws.off_rows.empty()) {
    const std::size_t m = ws.off_rows.size();
    ws.off_xy.resize(2 * m);
    ws.off_out.resize(m);
    for (std::size_t k = 0; k < m; ++k) {
      ws.off_xy[2 * k] = xy[2 * ws.off_rows[k]];
      ws.off_xy[2 * k + 1] = xy[2 * ws.off_rows[k] + 1];
    }
    exact_log_likelihood(ws.off_xy.data(), m, ws.off_out.data(), ws);
    for (std::size_t k = 0; k < m; ++k) out[ws.off_rows[k]] = std::isnan(ws.off_out[k]) ? kNegInf : ws.off_out[k];
  }
}

}  // namespace hapticloc
