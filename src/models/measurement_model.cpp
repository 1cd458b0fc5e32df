#include "hapticloc/models/measurement_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "hapticloc/core/error.hpp"
#include "hapticloc/core/parallel.hpp"

namespace hapticloc {

namespace {
constexpr double kNegInf = -std::numeric_limits<double>::infinity();
// Calls with fewer states run their loops on one thread: forking costs more than it saves there.
constexpr std::size_t kParallelStates = 8192;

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
// The sparse path's table: a power of two at least twice the nodes a call can touch (load <= 1/2).
void grow_node_table(std::size_t nodes, ModelWorkspace& ws) {
  std::size_t size = 16;
  while (size < 2 * nodes) size *= 2;
  if (ws.node_key.size() >= size) return;
  ws.node_key.assign(size, 0);
  ws.node_pos.assign(size, 0);
}

inline std::size_t node_hash(std::uint32_t node, std::size_t mask) {
  return static_cast<std::size_t>((static_cast<std::uint64_t>(node) * 0x9E3779B97F4A7C15ULL) >> 32) & mask;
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
  // A call lists at most 4n nodes: the sparse path 4 per state, the dense one its box (<= 2n nodes).
  ws.new_nodes.reserve(nodes);
  ws.new_values.reserve(nodes);
  if (lattice()) {
    ws.used_slots.reserve(nodes);
    ws.corner.reserve(4 * n);
    grow_node_table(nodes, ws);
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
  ws.cell.resize(n);
  ws.frac.resize(2 * n);
  ws.new_nodes.clear();
  ws.off_rows.clear();
  const auto nx = static_cast<std::uint32_t>(lat->nx);
  // 1. Locate every state: its cell's lower-left node and fractions, and the cells' bounding box.
  // Beyond the lattice (a quarter of the map's extent past its training states, see choose_lattice)
  // a finite state takes the value at the nearest point of the lattice: the model there is already
  // the map edge's nearest neighbourhood. Keeps the per-step cost bounded by nodes. Lattice
  // coordinates by one multiply (not StateLattice::locate's division), clamped, so truncation is floor.
  const double inv_h = 1.0 / lat->spacing, ox = static_cast<double>(lat->ix0), oy = static_cast<double>(lat->iy0);
  const double gx_max = static_cast<double>(lat->nx - 1), gy_max = static_cast<double>(lat->ny - 1);
  const long cx_max = lat->nx - 2, cy_max = lat->ny - 2;
  long i0 = lat->nx, i1 = -1, j0 = lat->ny, j1 = -1;
  const int threads = n >= kParallelStates ? ws.threads : 1;
  const auto count = static_cast<std::ptrdiff_t>(n);
  std::ptrdiff_t off = 0;
  std::int64_t* cell = ws.cell.data();
  double* frac = ws.frac.data();
  auto locate = [&](std::ptrdiff_t r, long& lo_i, long& hi_i, long& lo_j, long& hi_j, std::ptrdiff_t& outside) {
    const double x = xy[2 * r], y = xy[2 * r + 1];
    if (!(std::isfinite(x) && std::isfinite(y)) || cx_max < 0 || cy_max < 0) {
      cell[r] = -1;
      ++outside;
      return;
    }
    const double gx = std::clamp(x * inv_h - ox, 0.0, gx_max), gy = std::clamp(y * inv_h - oy, 0.0, gy_max);
    const long i = std::min(static_cast<long>(gx), cx_max), j = std::min(static_cast<long>(gy), cy_max);
    cell[r] = (static_cast<std::int64_t>(j) << 32) | static_cast<std::int64_t>(i);
    frac[2 * r] = gx - static_cast<double>(i);
    frac[2 * r + 1] = gy - static_cast<double>(j);
    lo_i = std::min(lo_i, i), hi_i = std::max(hi_i, i), lo_j = std::min(lo_j, j), hi_j = std::max(hi_j, j);
  };
  if (threads > 1) {  // parallel.hpp: a one-thread call never enters OpenMP
#pragma omp parallel for schedule(static) num_threads(threads) reduction(min : i0, j0) reduction(max : i1, j1) \
    reduction(+ : off)
    for (std::ptrdiff_t r = 0; r < count; ++r) locate(r, i0, i1, j0, j1, off);
  } else {
    for (std::ptrdiff_t r = 0; r < count; ++r) locate(r, i0, i1, j0, j1, off);
  }
  if (off > 0)  // in state order, as a serial pass would have listed them
    for (std::size_t r = 0; r < n; ++r)
      if (cell[r] < 0) ws.off_rows.push_back(static_cast<std::uint32_t>(r));
  const std::size_t located = n - ws.off_rows.size();
  // 2. The model at the nodes the cells use, once each. Two ways to find them:
  //  - dense, when particles outnumber the nodes of their cells' bounding box (many particles): every
  //    node of the box, row by row, its values in a box-sized array (cache-resident, no stamps);
  //  - sparse otherwise (few particles spread out): only the nodes of occupied cells, found by the
  //    lattice-sized stamps.
  const long bw = i1 - i0 + 2, bh = j1 - j0 + 2;
  const bool dense = located > 0 && static_cast<double>(bw) * static_cast<double>(bh) <= 2.0 * static_cast<double>(located);
  if (dense) {
    for (long j = j0; j < j0 + bh; ++j)
      for (long i = i0; i < i0 + bw; ++i) ws.new_nodes.push_back(static_cast<std::uint32_t>(lat->index(i, j)));
    ws.new_values.resize(ws.new_nodes.size());
    node_log_likelihood(ws.new_nodes, ws.new_values.data(), ws);
    double* v = ws.new_values.data();
    for (std::size_t k = 0; k < ws.new_values.size(); ++k)
      if (std::isnan(v[k])) v[k] = kNegInf;
    const auto row = static_cast<std::size_t>(bw);
    parallel_for(count, threads, [&](std::ptrdiff_t r) {
      const std::int64_t c = cell[r];
      if (c < 0) return;
      const std::size_t u = static_cast<std::size_t>((c >> 32) - j0) * row + static_cast<std::size_t>((c & 0xFFFFFFFF) - i0);
      out[r] = bilinear(v[u], v[u + 1], v[u + row], v[u + row + 1], frac[2 * r], frac[2 * r + 1]);
    });
  } else {
    // Only the nodes of occupied cells, each once: found through the hash table (its slots are
    // emptied at the end, so the next call starts clean without clearing the table).
    grow_node_table(std::min(lat->nodes(), 4 * located), ws);  // no-op after reserve()
    const std::size_t mask = ws.node_key.size() - 1;
    std::uint32_t* key = ws.node_key.data();
    std::uint32_t* pos = ws.node_pos.data();
    for (const std::uint32_t s : ws.used_slots) key[s] = 0;  // left by a call that threw, if any
    ws.used_slots.clear();
    ws.corner.resize(4 * n);
    auto touch = [&](std::uint32_t node) -> std::uint32_t {
      for (std::size_t s = node_hash(node, mask);; s = (s + 1) & mask) {
        if (key[s] == node + 1) return pos[s];
        if (key[s] == 0) {
          key[s] = node + 1;
          pos[s] = static_cast<std::uint32_t>(ws.new_nodes.size());
          ws.used_slots.push_back(static_cast<std::uint32_t>(s));
          ws.new_nodes.push_back(node);
          return pos[s];
        }
      }
    };
    std::uint32_t* corner = ws.corner.data();
    for (std::size_t r = 0; r < n; ++r) {
      const std::int64_t c = cell[r];
      if (c < 0) continue;
      const auto u = static_cast<std::uint32_t>(lat->index(c & 0xFFFFFFFF, c >> 32));
      corner[4 * r] = touch(u);
      corner[4 * r + 1] = touch(u + 1);
      corner[4 * r + 2] = touch(u + nx);
      corner[4 * r + 3] = touch(u + nx + 1);
    }
    for (const std::uint32_t s : ws.used_slots) key[s] = 0;
    ws.used_slots.clear();
    ws.new_values.resize(ws.new_nodes.size());
    if (!ws.new_nodes.empty()) {
      node_log_likelihood(ws.new_nodes, ws.new_values.data(), ws);
      for (double& v : ws.new_values)
        if (std::isnan(v)) v = kNegInf;
    }
    // 3. Each state: bilinear interpolation of its cell's log values.
    const double* v = ws.new_values.data();
    parallel_for(count, threads, [&](std::ptrdiff_t r) {
      if (cell[r] < 0) return;
      const std::uint32_t* q = corner + 4 * r;
      out[r] = bilinear(v[q[0]], v[q[1]], v[q[2]], v[q[3]], frac[2 * r], frac[2 * r + 1]);
    });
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
