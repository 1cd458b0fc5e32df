#include "hapticloc/models/measurement_model.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "hapticloc/core/error.hpp"
#include "hapticloc/core/parallel.hpp"
#include "hapticloc/core/simd.hpp"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(HAPTICLOC_NO_SIMD_CLONES)
#include <immintrin.h>
#define HAPTICLOC_X86_PAIRS 1
#endif

namespace hapticloc {

namespace {
constexpr double kNegInf = -std::numeric_limits<double>::infinity();
constexpr double kInf = std::numeric_limits<double>::infinity();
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
// The lattice as the locate kernel sees it: lattice coordinates g = x / h - origin, clamped to the
// lattice, cells 0..c_max.
struct CellGeometry {
  double inv_h, ox, oy, gx_max, gy_max;
  std::int32_t cx_max, cy_max;
};
// The cells' bounding box and the count of states off the lattice (non-finite). Trivially
// constructible, so the per-range array of a call costs nothing to declare; none() is the empty box.
struct CellBox {
  std::int32_t i0, i1, j0, j1;
  long off;
  static CellBox none() { return {std::numeric_limits<std::int32_t>::max(), -1, std::numeric_limits<std::int32_t>::max(), -1, 0}; }
  void merge(const CellBox& o) {
    i0 = std::min(i0, o.i0), i1 = std::max(i1, o.i1), j0 = std::min(j0, o.j0), j1 = std::max(j1, o.j1);
    off += o.off;
  }
};

// One state's bilinear cell (i, j) and fractions; finite = false for a non-finite coordinate (off
// the lattice). Used inside the SIMD loops below (AVX2 where the CPU has it), so written with
// integer selects only (GCC keeps a double select on a compare as a branch) and 32-bit cells (AVX2
// converts doubles to 32-bit integers only). std::max(0.0, NaN) is 0.0 (the first argument unless
// it is below the second): the clamp maps NaN into the lattice too, so the conversion is defined.
[[gnu::always_inline]] inline void cell_of(double x, double y, const CellGeometry& g, bool& finite, std::int32_t& i,
                                           std::int32_t& j, double& fx, double& fy) {
  finite = (x - x == 0.0) & (y - y == 0.0);
  const double gx = std::min(std::max(0.0, x * g.inv_h - g.ox), g.gx_max);
  const double gy = std::min(std::max(0.0, y * g.inv_h - g.oy), g.gy_max);
  i = std::min(static_cast<std::int32_t>(gx), g.cx_max);
  j = std::min(static_cast<std::int32_t>(gy), g.cy_max);
  fx = gx - static_cast<double>(i);
  fy = gy - static_cast<double>(j);
}

constexpr std::int32_t kBig = std::numeric_limits<std::int32_t>::max();

// Locates states [lo, hi): cell_i, cell_j (cell_i = -1 off the lattice), fractions, and the box.
HAPTICLOC_SIMD_CLONES_WIDE
CellBox locate_cells(const double* xy, std::ptrdiff_t lo, std::ptrdiff_t hi, CellGeometry g, std::int32_t* ci,
                     std::int32_t* cj, double* frac) {
  std::int32_t i0 = kBig, i1 = -1, j0 = kBig, j1 = -1, off = 0;
#pragma omp simd reduction(min : i0, j0) reduction(max : i1, j1) reduction(+ : off)
  for (std::ptrdiff_t r = lo; r < hi; ++r) {
    bool finite;
    std::int32_t i, j;
    cell_of(xy[2 * r], xy[2 * r + 1], g, finite, i, j, frac[2 * r], frac[2 * r + 1]);
    ci[r] = finite ? i : -1;
    cj[r] = j;
    i0 = std::min(i0, finite ? i : kBig), i1 = std::max(i1, finite ? i : -1);
    j0 = std::min(j0, finite ? j : kBig), j1 = std::max(j1, finite ? j : -1);
    off += finite ? 0 : 1;
  }
  return {i0, i1, j0, j1, off};
}

// The dense path's interpolation of states [lo, hi) from the box's node values v (row-major, `row`
// nodes a row, lower-left node (i0, j0)), lerp form, in SIMD lanes (the four corners gathered;
// recomputing the cells here instead of storing them was slower: more registers than AVX2 has).
// Off-lattice states read the box's first cell (overwritten later). Returns false if some result
// is not finite: a -inf corner makes the lerp -inf or NaN, and the caller redoes those by bilinear().
HAPTICLOC_SIMD_CLONES
bool interpolate_box(const std::int32_t* ci, const std::int32_t* cj, const double* frac, std::ptrdiff_t lo,
                     std::ptrdiff_t hi, const double* v, std::int32_t i0, std::int32_t j0, std::int32_t row,
                     double* out) {
  double all_finite = 1.0;
#pragma omp simd reduction(min : all_finite)
  for (std::ptrdiff_t r = lo; r < hi; ++r) {
    const std::int32_t u = ci[r] >= 0 ? (cj[r] - j0) * row + (ci[r] - i0) : 0;
    const double v00 = v[u], v10 = v[u + 1], v01 = v[u + row], v11 = v[u + row + 1];
    const double fx = frac[2 * r], fy = frac[2 * r + 1];
    const double a = v00 + fx * (v10 - v00), b = v01 + fx * (v11 - v01), res = a + fy * (b - a);
    out[r] = res;
    all_finite = std::min(all_finite, res > -std::numeric_limits<double>::infinity() ? 1.0 : 0.0);
  }
  return all_finite > 0.0;
}

#ifdef HAPTICLOC_X86_PAIRS
// interpolate_box on AVX2 with FMA: a state's corners are two adjacent pairs of the box's rows,
// (v00, v10) and (v01, v11), so four states are eight 128-bit loads and a transpose (unpack), where
// the portable loop's four gathers are emulated one lane at a time (GCC's generic tuning). The same
// operations in the same order, with the fused multiply-adds the AVX2 clone's contraction forms.
__attribute__((target("avx2,fma"))) bool interpolate_box_pairs(const std::int32_t* ci, const std::int32_t* cj,
                                                               const double* frac, std::ptrdiff_t lo, std::ptrdiff_t hi,
                                                               const double* v, std::int32_t i0, std::int32_t j0,
                                                               std::int32_t row, double* out) {
  const __m128i vi0 = _mm_set1_epi32(i0), vj0 = _mm_set1_epi32(j0), vrow = _mm_set1_epi32(row);
  const __m128i minus1 = _mm_set1_epi32(-1);
  const __m256d neg_inf = _mm256_set1_pd(-std::numeric_limits<double>::infinity());
  int finite = 0xF;
  std::ptrdiff_t r = lo;
  for (; r + 4 <= hi; r += 4) {
    const __m128i i = _mm_loadu_si128(reinterpret_cast<const __m128i*>(ci + r));
    const __m128i j = _mm_loadu_si128(reinterpret_cast<const __m128i*>(cj + r));
    // Off-lattice states (cell_i -1) read the box's first cell, as in the portable loop.
    const __m128i u = _mm_and_si128(_mm_add_epi32(_mm_mullo_epi32(_mm_sub_epi32(j, vj0), vrow), _mm_sub_epi32(i, vi0)),
                                    _mm_cmpgt_epi32(i, minus1));
    alignas(16) std::int32_t k[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(k), u);
    const __m256d x1 = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(v + k[0])), _mm_loadu_pd(v + k[2]), 1);
    const __m256d x2 = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(v + k[1])), _mm_loadu_pd(v + k[3]), 1);
    const __m256d y1 = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(v + k[0] + row)),
                                            _mm_loadu_pd(v + k[2] + row), 1);
    const __m256d y2 = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(v + k[1] + row)),
                                            _mm_loadu_pd(v + k[3] + row), 1);
    const __m256d v00 = _mm256_unpacklo_pd(x1, x2), v10 = _mm256_unpackhi_pd(x1, x2);
    const __m256d v01 = _mm256_unpacklo_pd(y1, y2), v11 = _mm256_unpackhi_pd(y1, y2);
    // (fx, fy) of the four states, interleaved: unpack gives lanes (0, 2, 1, 3), the permute restores them.
    const __m256d f0 = _mm256_loadu_pd(frac + 2 * r), f1 = _mm256_loadu_pd(frac + 2 * r + 4);
    const __m256d fx = _mm256_permute4x64_pd(_mm256_unpacklo_pd(f0, f1), 0xD8);
    const __m256d fy = _mm256_permute4x64_pd(_mm256_unpackhi_pd(f0, f1), 0xD8);
    const __m256d a = _mm256_fmadd_pd(fx, _mm256_sub_pd(v10, v00), v00);
    const __m256d b = _mm256_fmadd_pd(fx, _mm256_sub_pd(v11, v01), v01);
    const __m256d res = _mm256_fmadd_pd(fy, _mm256_sub_pd(b, a), a);
    _mm256_storeu_pd(out + r, res);
    finite &= _mm256_movemask_pd(_mm256_cmp_pd(res, neg_inf, _CMP_GT_OQ));
  }
  bool all = finite == 0xF;
  for (; r < hi; ++r) {
    const std::int32_t u = ci[r] >= 0 ? (cj[r] - j0) * row + (ci[r] - i0) : 0;
    const double fx = frac[2 * r], fy = frac[2 * r + 1];
    const double a = std::fma(fx, v[u + 1] - v[u], v[u]), b = std::fma(fx, v[u + row + 1] - v[u + row], v[u + row]);
    out[r] = std::fma(fy, b - a, a);
    all = all && out[r] > -std::numeric_limits<double>::infinity();
  }
  return all;
}

bool cpu_has_avx2_fma() {
  static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
}
#endif

// The dense interpolation on the widest path this CPU has.
bool interpolate_dense(const std::int32_t* ci, const std::int32_t* cj, const double* frac, std::ptrdiff_t lo,
                       std::ptrdiff_t hi, const double* v, std::int32_t i0, std::int32_t j0, std::int32_t row,
                       double* out) {
#ifdef HAPTICLOC_X86_PAIRS
  if (cpu_has_avx2_fma()) return interpolate_box_pairs(ci, cj, frac, lo, hi, v, i0, j0, row, out);
#endif
  return interpolate_box(ci, cj, frac, lo, hi, v, i0, j0, row, out);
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

// Evaluates the listed nodes marked 1 in ws.node_needed (then 2) into ws.new_values.
void evaluate_marked(const MeasurementModel& m, ModelWorkspace& ws) {
  ws.eval_nodes.clear();
  ws.eval_pos.clear();
  for (std::size_t k = 0; k < ws.new_nodes.size(); ++k)
    if (ws.node_needed[k] == 1) {
      ws.node_needed[k] = 2;
      ws.eval_nodes.push_back(ws.new_nodes[k]);
      ws.eval_pos.push_back(static_cast<std::uint32_t>(k));
    }
  if (ws.eval_nodes.empty()) return;
  ws.eval_values.resize(ws.eval_nodes.size());
  m.node_log_likelihood(ws.eval_nodes, ws.eval_values.data(), ws);
  ws.nodes_evaluated += ws.eval_nodes.size();
  for (std::size_t k = 0; k < ws.eval_nodes.size(); ++k)
    ws.new_values[ws.eval_pos[k]] = std::isnan(ws.eval_values[k]) ? kNegInf : ws.eval_values[k];
}

// The sparse path's cull of negligible states (ModelWorkspace::negligible, M nats). A state's bound
// U is its cell's (cell_log_likelihood_bound, over the four nodes): its value, a bilinear
// interpolation of theirs with weights >= 0, is at most U. The state of the largest U is evaluated
// first; its value L is a lower bound of the best state's. A state with U < L - M is then more than M
// nats below the best, and so is U: it gets U, and its nodes are evaluated only if a kept state uses
// them. Every kept state's value is the one without the cull (a node's value does not depend on which
// nodes are evaluated with it). Leaves ws.state_bound[r] = U for culled states, +inf for kept ones.
void evaluate_with_cull(const MeasurementModel& m, std::size_t n, const std::int32_t* ci, const double* frac,
                        const std::uint32_t* corner, ModelWorkspace& ws) {
  const std::size_t nodes = ws.new_nodes.size();
  ws.eval_nodes.clear();  // the states' cells (lower-left nodes)
  for (std::size_t r = 0; r < n; ++r)
    if (ci[r] >= 0) ws.eval_nodes.push_back(ws.new_nodes[corner[4 * r]]);
  ws.cell_bound.resize(ws.eval_nodes.size());
  m.cell_log_likelihood_bound(ws.eval_nodes, ws.cell_bound.data(), ws);
  ws.state_bound.resize(n);
  std::size_t best = n;
  for (std::size_t r = 0, k = 0; r < n; ++r) {
    if (ci[r] < 0) continue;
    const double u = std::isnan(ws.cell_bound[k]) ? kInf : ws.cell_bound[k];  // NaN: no bound
    ++k;
    ws.state_bound[r] = u;
    if (best == n || u > ws.state_bound[best]) best = r;
  }
  ws.node_needed.assign(nodes, 0);
  const std::uint32_t* qb = corner + 4 * best;
  for (int c = 0; c < 4; ++c) ws.node_needed[qb[c]] = 1;
  evaluate_marked(m, ws);
  const double* v = ws.new_values.data();
  const double lower = bilinear(v[qb[0]], v[qb[1]], v[qb[2]], v[qb[3]], frac[2 * best], frac[2 * best + 1]);
  const double threshold = lower - ws.negligible;  // -inf if lower is: nothing culled
  for (std::size_t r = 0; r < n; ++r) {
    if (ci[r] < 0) continue;
    if (ws.state_bound[r] < threshold) {
      ++ws.states_culled;
      continue;
    }
    ws.state_bound[r] = kInf;
    const std::uint32_t* q = corner + 4 * r;
    for (int c = 0; c < 4; ++c)
      if (ws.node_needed[q[c]] == 0) ws.node_needed[q[c]] = 1;
  }
  evaluate_marked(m, ws);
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
  // A call lists at most 4n nodes: the sparse path 4 per occupied cell (a cell may be listed twice,
  // so not capped by the lattice's nodes), the dense one its box (<= 2n nodes).
  const std::size_t nodes = lattice() ? 4 * n : 0;
  ws.cell_i.reserve(n);
  ws.cell_j.reserve(n);
  ws.frac.reserve(2 * n);
  ws.off_rows.reserve(n);
  ws.off_xy.reserve(2 * n);
  ws.off_out.reserve(n);
  ws.new_nodes.reserve(nodes);
  ws.new_values.reserve(nodes);
  if (lattice()) {
    ws.used_slots.reserve(4 * n);
    ws.corner.reserve(4 * n);
    if (has_cell_bound()) {
      ws.cell_bound.reserve(n);
      ws.state_bound.reserve(n);
      ws.node_needed.reserve(4 * n);
      ws.eval_nodes.reserve(4 * n);
      ws.eval_pos.reserve(4 * n);
      ws.eval_values.reserve(4 * n);
    }
    grow_node_table(std::min(lattice()->nodes(), 4 * n), ws);
  }
}

void MeasurementModel::node_log_likelihood(std::span<const std::uint32_t>, double*, ModelWorkspace&) const {
  throw ConfigError("model '" + name() + "' has no lattice");
}

void MeasurementModel::cell_log_likelihood_bound(std::span<const std::uint32_t> cells, double* out,
                                                 ModelWorkspace&) const {
  std::fill_n(out, cells.size(), kInf);
}

void MeasurementModel::evaluate_prepared(const double* xy, std::size_t n, double* out, ModelWorkspace& ws) const {
  const StateLattice* lat = lattice();
  if (!lat) {
    exact_log_likelihood(xy, n, out, ws);
    return;
  }
  ws.new_nodes.clear();
  ws.off_rows.clear();
  const auto nx = static_cast<std::uint32_t>(lat->nx);
  // 1. Locate every state: its cell's lower-left node and fractions (cell_of), and the cells'
  // bounding box. Beyond the lattice (a quarter of the map's extent past its training states, see
  // choose_lattice) a finite state takes the value at the nearest point of the lattice: the model
  // there is already the map edge's nearest neighbourhood. Keeps the per-step cost bounded by nodes.
  // Lattice coordinates by one multiply (not StateLattice::locate's division), clamped, so
  // truncation is floor.
  const int threads = n >= kParallelStates ? ws.threads : 1;
  const auto count = static_cast<std::ptrdiff_t>(n);
  // Per thread a contiguous range of states (the same ranges for any call of this size and thread
  // count); the boxes merge in range order.
  constexpr int kMaxRanges = 256;
  const int ranges = std::clamp(threads, 1, kMaxRanges);
  auto range_lo = [&](long k) { return count * k / ranges; };
  const bool has_cells = lat->nx >= 2 && lat->ny >= 2 && lat->nx <= std::numeric_limits<std::int32_t>::max() &&
                         lat->ny <= std::numeric_limits<std::int32_t>::max();
  const CellGeometry geo{1.0 / lat->spacing,
                         static_cast<double>(lat->ix0),
                         static_cast<double>(lat->iy0),
                         static_cast<double>(lat->nx - 1),
                         static_cast<double>(lat->ny - 1),
                         static_cast<std::int32_t>(std::min<long>(lat->nx - 2, kBig)),
                         static_cast<std::int32_t>(std::min<long>(lat->ny - 2, kBig))};
  ws.cell_i.resize(n);
  ws.cell_j.resize(n);
  ws.frac.resize(2 * n);
  std::int32_t* ci = ws.cell_i.data();
  std::int32_t* cj = ws.cell_j.data();
  double* frac = ws.frac.data();
  CellBox box = CellBox::none();
  if (!has_cells) {
    std::fill_n(ci, n, -1);  // no bilinear cell: every state is evaluated exactly
    box.off = count;
  } else {
    std::array<CellBox, kMaxRanges> part;
    parallel_for(ranges, threads, [&](long k) {
      part[static_cast<std::size_t>(k)] = locate_cells(xy, range_lo(k), range_lo(k + 1), geo, ci, cj, frac);
    });
    for (int k = 0; k < ranges; ++k) box.merge(part[static_cast<std::size_t>(k)]);
  }
  const long i0 = box.i0, i1 = box.i1, j0 = box.j0, j1 = box.j1;
  if (box.off > 0)  // in state order
    for (std::size_t r = 0; r < n; ++r)
      if (ci[r] < 0) ws.off_rows.push_back(static_cast<std::uint32_t>(r));
  const std::size_t located = n - ws.off_rows.size();
  // 2. The model at the nodes the cells use, once each. Two ways to find them:
  //  - dense, when particles outnumber the nodes of their cells' bounding box (many particles): every
  //    node of the box, row by row, its values in a box-sized array (cache-resident, no stamps);
  //  - sparse otherwise (few particles spread out): only the nodes of occupied cells, found by the
  //    lattice-sized stamps.
  const long bw = i1 - i0 + 2, bh = j1 - j0 + 2;
  // The dense box's offsets are 32-bit (interpolate_box): a box beyond that takes the sparse path.
  const double box_nodes = static_cast<double>(bw) * static_cast<double>(bh);
  const bool dense = located > 0 && box_nodes <= 2.0 * static_cast<double>(located) &&
                     box_nodes < static_cast<double>(std::numeric_limits<std::int32_t>::max());
  if (dense) {
    // The box's node indices row by row (sized once, then filled: no capacity check per node).
    ws.new_nodes.resize(static_cast<std::size_t>(bw) * static_cast<std::size_t>(bh));
    std::uint32_t* box = ws.new_nodes.data();
    for (long j = j0; j < j0 + bh; ++j, box += bw) {
      const auto first = static_cast<std::uint32_t>(lat->index(i0, j));
      for (long i = 0; i < bw; ++i) box[i] = first + static_cast<std::uint32_t>(i);
    }
    ws.new_values.resize(ws.new_nodes.size());
    node_log_likelihood(ws.new_nodes, ws.new_values.data(), ws);
    ws.nodes_evaluated += ws.new_nodes.size();
    double* v = ws.new_values.data();
    // NaN -> -inf; std::max(-inf, v) is v otherwise, and a max the compiler keeps in lanes.
    for (std::size_t k = 0; k < ws.new_values.size(); ++k) v[k] = std::max(kNegInf, v[k]);
    // The box's offsets fit 32 bits (dense's condition).
    const auto row = static_cast<std::int32_t>(bw);
    std::array<bool, kMaxRanges> finite;
    parallel_for(ranges, threads, [&](long k) {
      finite[static_cast<std::size_t>(k)] = interpolate_dense(ci, cj, frac, range_lo(k), range_lo(k + 1), v,
                                                            static_cast<std::int32_t>(i0), static_cast<std::int32_t>(j0), row, out);
    });
    if (!std::all_of(finite.begin(), finite.begin() + ranges, [](bool f) { return f; }))
      for (std::size_t r = 0; r < n; ++r) {
        if (ci[r] < 0 || out[r] > kNegInf) continue;
        const auto w = static_cast<std::size_t>(row);
        const std::size_t u = static_cast<std::size_t>(cj[r] - j0) * w + static_cast<std::size_t>(ci[r] - i0);
        out[r] = bilinear(v[u], v[u + 1], v[u + w], v[u + w + 1], frac[2 * r], frac[2 * r + 1]);
      }
  } else {
    // The nodes of occupied cells, found through a table sized by the state count (its slots are
    // emptied at the end, so the next call starts clean without clearing it). Two granularities:
    //  - nodes, each once (open addressing, four probes per state): where a node is costly, the
    //    nodes adjacent cells share are worth finding;
    //  - cells (direct-mapped, one probe per state), each cell's four nodes listed together, a node
    //    that two cells share listed twice (and a cell whose slot another took, again): where a
    //    node costs less than the three probes saved (node_cost() <= kCellListingCost). Measured at
    //    75 particles: 13-45 % more nodes listed, a quarter of the probes.
    // Either way a node's value does not depend on where it is listed.
    grow_node_table(std::min(lat->nodes(), 4 * located), ws);  // no-op after reserve()
    const std::size_t mask = ws.node_key.size() - 1;
    std::uint32_t* key = ws.node_key.data();
    std::uint32_t* pos = ws.node_pos.data();
    for (const std::uint32_t s : ws.used_slots) key[s] = 0;  // left by a call that threw, if any
    ws.used_slots.clear();
    ws.corner.resize(4 * n);
    std::uint32_t* corner = ws.corner.data();
    if (node_cost() <= kCellListingCost) {
      for (std::size_t r = 0; r < n; ++r) {
        if (ci[r] < 0) continue;
        const auto u = static_cast<std::uint32_t>(lat->index(ci[r], cj[r]));
        const std::size_t s = node_hash(u, mask);
        if (key[s] != u + 1) {
          if (key[s] == 0) ws.used_slots.push_back(static_cast<std::uint32_t>(s));
          key[s] = u + 1;
          pos[s] = static_cast<std::uint32_t>(ws.new_nodes.size());
          ws.new_nodes.insert(ws.new_nodes.end(), {u, u + 1, u + nx, u + nx + 1});
        }
        for (std::uint32_t c = 0; c < 4; ++c) corner[4 * r + c] = pos[s] + c;
      }
    } else {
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
      for (std::size_t r = 0; r < n; ++r) {
        if (ci[r] < 0) continue;
        const auto u = static_cast<std::uint32_t>(lat->index(ci[r], cj[r]));
        corner[4 * r] = touch(u);
        corner[4 * r + 1] = touch(u + 1);
        corner[4 * r + 2] = touch(u + nx);
        corner[4 * r + 3] = touch(u + nx + 1);
      }
    }
    for (const std::uint32_t s : ws.used_slots) key[s] = 0;
    ws.used_slots.clear();
    ws.new_values.resize(ws.new_nodes.size());
    const bool cull = !(ws.negligible >= kInf) && located > 1 && has_cell_bound() && ws.cull_pause == 0;
    if (ws.cull_pause > 0) --ws.cull_pause;
    if (cull) {
      const std::uint64_t before = ws.states_culled;
      evaluate_with_cull(*this, n, ci, frac, corner, ws);
      if (16 * (ws.states_culled - before) < located) ws.cull_pause = ModelWorkspace::kCullPause;
    } else if (!ws.new_nodes.empty()) {
      node_log_likelihood(ws.new_nodes, ws.new_values.data(), ws);
      ws.nodes_evaluated += ws.new_nodes.size();
      for (double& v : ws.new_values)
        if (std::isnan(v)) v = kNegInf;
    }
    // 3. Each state: bilinear interpolation of its cell's log values (a culled state has its bound).
    const double* v = ws.new_values.data();
    parallel_for(count, threads, [&](std::ptrdiff_t r) {
      if (ci[r] < 0) return;
      const std::uint32_t* q = corner + 4 * r;
      if (cull && ws.state_bound[static_cast<std::size_t>(r)] < kInf)
        out[r] = ws.state_bound[static_cast<std::size_t>(r)];
      else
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
