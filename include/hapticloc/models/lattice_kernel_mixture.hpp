#pragma once
// Eq. 9 evaluated at the nodes of a StateLattice (spacing h), the speed path of the mixture models.
//
// Each training state is rounded to its nearest node, so phi factorizes: phi = A[|dx|] A[|dy|] with
// A[k] = exp(-(k h)^2 / (2 sigma_x)), |dx|, |dy| <= H = ceil(r / h) lattice steps (the square window
// that contains the cutoff disc). Then, at a node,
//   num = sum over window cells of A A cellpsi,   cellpsi(c) = sum of psi_i over the pairs rounded to c,
//   den = the same blur of the pair counts (measurement-independent, precomputed),
//   log p = -(d/2) log(2 pi sigma_t) + log(num) - log(den),  psi_i = exp(-|z - z_i|^2 / (2 sigma_t)).
// psi spans hundreds of nats over a map, so it is kept relative to a reference per block of
// (H+1) x (H+1) nodes: one shared reference (200 nats) for the blocks whose best pair has
// psi >= exp(-400), so sums across them need no rescaling, else the block's best pair; sums are
// taken per block and rescaled where references differ; psi is computed only for the blocks that
// the nodes asked for touch, once per measurement.
// A window row outside its lattice row's cells holding pairs (swipes leave most rows empty) has the
// x-blur +0, written without its dot: the same value; a dense run's y-blur leaves out its rows with
// no pair under the run (they add +0), unwritten.
// Runs and scattered nodes keep their x-blurs apart (row-major for the runs' lanes, column-major for
// a scattered node's window, contiguous): a scattered node's value does not depend on the runs asked
// for before it in the same call.
// Floor: psi below exp(-450) of its block's best pair counts at that floor (doubles, no subnormals).
// That raises a node's sum by at most exp(-450) den relative to the best pair of its window's blocks:
// only a node > ~440 nats below that pair moves by more than 1e-5 nats, and it stays > ~430 below it.
//
// Approximation (docs/models.md): moving a pair by at most h/sqrt(2) changes its log phi by at most
// (r h/sqrt(2) + h^2/4) / sigma_x; rounding errors are zero-mean, so the mixture is, on average, Eq. 9
// with sigma_x + h^2/12. The test suite checks the lattice values against the exact sum.
// Fallbacks, explicit: a node whose window holds no pair (den = 0) is evaluated by the exact mixture
// at the node; one whose scaled sum underflows (its blocks' references hundreds of nats apart, their
// best pairs outside its window) takes the same lattice sum in log space over its window's pairs
// (log_space_value), from each pair's |z - z_i|^2, unfloored.
// Immutable; const calls are thread-safe (scratch is passed in).
#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

#include "hapticloc/core/state_lattice.hpp"
#include "hapticloc/models/exact_kernel_mixture.hpp"

namespace hapticloc {

class LatticeKernelMixture {
 public:
  /// Largest window half-width H (nodes) the lattice path supports.
  static constexpr long kMaxRows = 256;
  /// Most node rows whose y-blurs row_band sums in one pass over their window rows.
  static constexpr long kBand = 4;
  /// Pairs per tile of the measurement table (compute_block's unit of work).
  static constexpr std::size_t kTile = 32;
  /// Most entries (4 bytes each) of the den-0 nodes' fallback table (16 MiB).
  static constexpr std::size_t kMaxFallbackEntries = std::size_t{1} << 22;

  struct Scratch {
    ExactKernelMixture::Scratch exact;
    std::vector<float> zq;                    // the measurement, centred and scaled like the pairs
    std::vector<float> dz2;                   // per pair (tile order, padded), for the blocks computed this call
    std::vector<double> psi;                  // one block's psi / exp(-ref) (compute_block)
    std::vector<float> psi_tmp;               // one block's exp(t / 8) (compute_block)
    std::vector<double> log_terms;            // log_space_value's terms (a node's window pairs)
    std::vector<double> cell_psi;             // per node: sum of psi / exp(-ref) of its block
    std::vector<double> block_ref;            // per block: the reference its cell_psi is relative to, +inf if empty
    std::vector<std::uint32_t> block_stamp;   // == epoch: block computed this call
    std::vector<double> row_blur;             // per node: the x-blur of its row, for runs (row_span, row_band)
    std::vector<double> col_blur;             // per node, column-major (x ny + y): the x-blurs of scattered
                                              // nodes' windows (column_blur), a column's rows contiguous
    std::vector<std::uint32_t> col_stamp;     // == epoch: col_blur written this call
    std::vector<double> col_ref;              // per block row and column (col_key): the reference of the
                                              // x-blurs there (the least of the blocks the column's window meets)
    std::vector<double> run_acc;              // kBand x 3 x nx: per node row and block row, the y-blur of a run
    std::vector<double> run_num, run_ref;     // nx: a run's sums and their references (run_values)
    std::vector<std::uint32_t> row_stamp;
    std::vector<long> span_lo, span_hi;       // per lattice row: x-blurs known over [lo, hi) (ensure_spans)
    std::vector<std::uint32_t> span_epoch;
    std::vector<long> col_lo, col_hi;         // per lattice column: x-blurs known over rows [lo, hi] (column_blur)
    std::vector<std::uint32_t> col_epoch;
    std::vector<double> bound_lb;             // per bound cell: a lower bound of its pairs' dz2 (bounds_at_cells)
    std::vector<std::uint32_t> lb_stamp;      // == epoch: bound_lb computed this call
    std::uint32_t epoch = 0;
    const double* z = nullptr;                // the prepared measurement (double, for fallbacks)
    bool exact_only = false;                  // the measurement does not fit the float path
    const LatticeKernelMixture* owner = nullptr;  // the mixture whose make_scratch made it (prepare checks)
  };

  /// `lattice` must cover the pairs' states (every pair rounds to a node). Throws ConfigError
  /// otherwise, or if the window half-width H exceeds `max_half_window`.
  LatticeKernelMixture(ExactKernelMixture exact, StateLattice lattice, long max_half_window = 256);

  /// A workspace for this mixture only: prepare() throws ConfigError for one made by another.
  Scratch make_scratch() const;

  /// Per-measurement work; `z` (dim() values) must stay valid until the next prepare().
  void prepare(const double* z, Scratch& s) const;

  /// log p(z | node) of the prepared measurement at lattice nodes `nodes` into out.
  void at_nodes(std::span<const std::uint32_t> nodes, double* out, Scratch& s) const;

  /// For the lattice cells whose lower-left nodes are `cells`: an upper bound of at_nodes' values at
  /// the cell's four nodes (+inf where one takes the exact fallback), from bounding balls in
  /// measurement space (bound cells of ~(H + 1) / 4 nodes, coarser on a sparse lattice): a few
  /// multiply-adds per bound cell.
  void bounds_at_cells(std::span<const std::uint32_t> cells, double* out, Scratch& s) const;

  const ExactKernelMixture& exact() const { return exact_; }
  const StateLattice& lattice() const { return lattice_; }
  long half_window() const { return half_; }
  /// Worst-case change of one pair's log phi by the rounding (the bound above), nats.
  double rounding_bound() const;

 private:
  void compute_block(std::size_t b, Scratch& s) const;
  void column_blur(long xn, long ylo, long yhi, Scratch& s) const;
  void column_rows(long xn, long ylo, long yhi, bool columns, Scratch& s) const;
  void row_span(long y, long xa, long len, bool refs_known, Scratch& s) const;
  bool span_blocks(long by, long lo, long hi, Scratch& s) const;
  void span_refs(long by, long xa, long len, Scratch& s) const;
  double window_dot(long y, long xn, long lo, long hi, const Scratch& s) const;
  std::size_t col_key(long xn, long by) const { return static_cast<std::size_t>(by * lattice_.nx + xn); }
  std::size_t col_index(long xn, long y) const { return static_cast<std::size_t>(xn) * static_cast<std::size_t>(lattice_.ny) + static_cast<std::size_t>(y); }
  bool shared_window(long xn, long ylo, long yhi, bool& any, const Scratch& s) const;
  double window_sum(long xn, long yn, double& R, const Scratch& s) const;
  double node_finish(long xn, long yn, double num, double R, Scratch& s) const;
  void scattered_values(const std::uint32_t* nodes, std::size_t count, double* out, Scratch& s) const;
  void ensure_spans(long xa, long len, long ylo, long yhi, Scratch& s) const;
  void row_band(long xa, long y0, long len, long rows, double* out, Scratch& s) const;
  void run_values(long xa, long yn, long len, const double* acc, double* out, Scratch& s) const;
  double log_space_value(long xn, long yn, Scratch& s) const;

  ExactKernelMixture exact_;
  StateLattice lattice_;
  long half_ = 0, block_ = 1, nbx_ = 0, nby_ = 0;
  std::vector<double> weights_;           // A[|k - H|] for k = 0..2H
  std::vector<double> band_weights_;      // weights_ with kBand zeros before and after (row_band)
  std::vector<double> log_weights_;       // log A[k] for k = 0..H
  std::size_t max_window_pairs_ = 0;      // most pairs in any block's 3 x 3 neighbourhood
  std::size_t max_block_pairs_ = 0;       // most pairs in one block
  std::vector<double> den_;               // per node
  std::vector<double> log_den_;           // per node: log den_ (-inf where 0), measurement-independent
  // Nodes whose window holds no pair (den 0) take the exact mixture, whose fallback there visits the
  // fallback_k nearest pairs whatever z is: found once here (a k-nearest search per call was ~15 %
  // of a 100,000-particle step on the simulator's maps). Node u's are fallback_members_[
  // fallback_start_[u] .. fallback_start_[u + 1]) (empty for den > 0). Without a table (more than
  // kMaxFallbackEntries entries), or where a node's list is empty, the search per call.
  std::vector<std::uint32_t> fallback_start_, fallback_members_;
  // Per listed node (in node order), Eq. 9's normalizer over its pairs (z-independent: half the
  // fallback's exps); used where every list holds fallback_size_ pairs, else empty.
  std::vector<double> fallback_log_phi_;
  std::size_t fallback_size_ = 0;
  double fallback_value(long xn, long yn, Scratch& s) const;
  std::vector<std::uint32_t> block_start_;  // pairs of block b: block_start_[b] .. block_start_[b + 1]
  std::vector<std::uint32_t> pair_node_;  // per pair (block order): its node
  std::vector<std::uint32_t> pair_member_;  // per pair (block order): position in exact_
  std::vector<std::uint32_t> pair_x_, pair_y_;  // per pair (block order): its node's column and row
  // Per lattice row: the first and last column holding pairs (nx and -1 if none). A window row
  // [lo, hi] outside them holds only empty cells (exactly 0): its x-blur is +0 without the dot.
  std::vector<long> row_first_, row_last_;
  bool row_empty(long y, long lo, long hi) const {
    const auto r = static_cast<std::size_t>(y);
    return hi < row_first_[r] || lo > row_last_[r];
  }
  // Row y under the windows of the nodes xa .. xa + len - 1 (a run of the dense box) holds no pair.
  bool span_empty(long y, long xa, long len) const {
    return row_empty(y, std::max(0L, xa - half_), std::min(lattice_.nx - 1, xa + len - 1 + half_));
  }
  // Each block's nodes that hold pairs, grouped by their pair count L (compute_block's sums, one
  // loop of fixed trip count per group): group g lists run_node_[group_first_[g] .. group_first_[g +
  // 1]), the nodes of its m runs of group_len_[g] pairs, whose pairs the table holds pair-major from
  // the block's slot group_base_[g] (run i's pair q at slot group_base_[g] + q m + i); block b's
  // groups are block_group_[b] .. block_group_[b + 1]. pair_slot_: per pair (block order), its slot.
  std::vector<std::uint32_t> run_node_, group_first_, group_len_, group_base_, block_group_, pair_slot_;
  std::vector<std::uint32_t> tile_start_;  // tiles of block b: tile_start_[b] .. tile_start_[b + 1]
  std::vector<float> zt_;                 // per tile t, channel-major: zt_[(t d + c) kTile + i], (z - mean_c) * scale_
                                          // (slot i of the tile; +inf past a block's last pair)
  long bound_cell_ = 1, nbcx_ = 0, nbcy_ = 0;  // bound cells: squares of bound_cell_ nodes (bounds_at_cells)
  std::vector<double> bound_center_;      // per bound cell, d values: the mean of its pairs' zt (its ball's centre)
  std::vector<double> bound_radius_;      // per bound cell: the largest |zt - centre| of its pairs, rounded up; -1: none
  std::vector<double> mean_;              // per channel
  double scale_ = 1.0;                    // 1 / sqrt(2 sigma_t)
};

}  // namespace hapticloc
