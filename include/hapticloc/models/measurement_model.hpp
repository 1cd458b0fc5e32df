#pragma once
// The measurement-model interface (Eq. 2 weights) and its evaluation engine.
//
// Model and workspace (as Pinocchio's Model/Data): a model is immutable after construction and may be
// shared by many threads; every per-call buffer lives in a ModelWorkspace that the caller creates
// once with make_workspace() and passes to every call. After the first call with a given particle
// count, a call allocates nothing and clears nothing lattice-sized (stamps reset what it touched).
//
// The engine (log_likelihood): per measurement, prepare() does the z-dependent work once. A model
// that has a lattice() is then evaluated once per lattice node that some particle's bilinear cell
// touches (node_log_likelihood), and each particle's value is the bilinear interpolation of the log
// likelihood of its cell's four nodes; so the per-step cost is bounded by the nodes the particles
// occupy, not by their number. When the particles outnumber the nodes of their cells' bounding
// box, every node of the box is evaluated, row by row, into a box-sized array; otherwise only the
// touched nodes (or, for cheap nodes, each occupied cell's four), found through a table sized by
// the state count (nothing lattice-sized is allocated or cleared in a workspace). A finite state
// beyond the lattice takes the value at the nearest lattice point (the lattice extends well past
// the map, where every model already is the map edge's nearest neighbourhood); non-finite states
// get exact_log_likelihood (-inf). A model without a lattice is evaluated exactly at every state.
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "hapticloc/core/state_lattice.hpp"
#include "hapticloc/core/types.hpp"

namespace hapticloc {

/// Per-caller scratch of a model (one per thread). Models derive their own; this base holds the
/// engine's buffers.
class ModelWorkspace {
 public:
  virtual ~ModelWorkspace() = default;

  // Engine scratch (see MeasurementModel::log_likelihood). Sized by the state count, never by the
  // lattice: a workspace costs the same on any map, and its first call clears nothing lattice-sized.
  std::vector<std::uint32_t> new_nodes;   ///< nodes the states' cells use, in first-touch order
  std::vector<double> new_values;         ///< their values
  std::vector<std::uint32_t> node_key;    ///< sparse path's table: node (or a cell's lower-left node) + 1, 0 = empty
  std::vector<std::uint32_t> node_pos;    ///< per table slot: the node's (the cell's first node's) position in new_nodes
  std::vector<std::uint32_t> used_slots;  ///< table slots filled this call (emptied at its end)
  std::vector<std::uint32_t> corner;      ///< per state (sparse path): its 4 nodes' positions in new_nodes
  std::vector<std::int32_t> cell_i, cell_j;  ///< per state: lower-left node (i, j); cell_i -1 = off the lattice
  std::vector<double> frac;               ///< per state: fx, fy
  std::vector<std::uint32_t> off_rows;    ///< states off the lattice
  std::vector<double> off_xy, off_out;
  std::vector<double> cell_bound;         ///< sparse path's cull: per state on the lattice, its cell's bound
  std::vector<double> state_bound;        ///< per state: its cell's bound if culled, +inf if kept
  std::vector<std::uint8_t> node_needed;  ///< per listed node: 1 = some kept state uses it, 2 = evaluated
  std::vector<std::uint32_t> eval_nodes, eval_pos;  ///< the listed nodes evaluated by one call, their positions
  std::vector<double> eval_values;
  std::size_t reserved = 0;               ///< largest state count reserve() was called for
  /// Negligible states (the filter's FilterConfig::negligible_nats): a state whose value is more than
  /// this many nats below the best state's may be given an upper bound of its value instead, itself
  /// below the best state's by more than this (sparse path of a model with node bounds). +inf (the
  /// default): every value exact.
  double negligible = std::numeric_limits<double>::infinity();
  std::uint64_t states_culled = 0;        ///< states given a bound this way by this workspace's calls
  /// Calls left that skip the cull: one that culled under 1/16 of its states pauses it for kCullPause
  /// calls, where bounds cost more than they save (a map whose states' measurements all look alike).
  std::uint32_t cull_pause = 0;
  static constexpr std::uint32_t kCullPause = 8;
  std::uint64_t nodes_evaluated = 0;      ///< lattice nodes evaluated by this workspace's calls (benchmarks read it)

  /// OpenMP threads the engine may use for its per-state and per-node loops on large calls (the
  /// filter passes its FilterConfig::threads). Every state's and node's value is computed alone, so
  /// results are bitwise the same for any count. A composite workspace passes it to its parts.
  virtual void set_threads(int t) { threads = t < 1 ? 1 : t; }
  int threads = 1;
};

class MeasurementModel {
 public:
  virtual ~MeasurementModel() = default;

  /// Registry name, e.g. "proprio", "proprio+tactile-gmm".
  virtual std::string name() const = 0;

  /// Indices into the map's ChannelLayout that this model reads, sorted.
  virtual const std::vector<std::size_t>& channels() const = 0;

  /// A workspace for this model (and its parts). Create once per thread; reuse for every call.
  virtual std::unique_ptr<ModelWorkspace> make_workspace() const { return std::make_unique<ModelWorkspace>(); }

  /// out(i) = log p(z | states.row(i)). `z` is a full measurement in map channel order whose
  /// channels() are finite. Results are finite or -infinity, never NaN. Throws ConfigError if
  /// sizes disagree or a channel the model reads is not finite.
  void log_likelihood(const StateMatrix& states, const Measurement& z, Eigen::Ref<Eigen::VectorXd> out,
                      ModelWorkspace& ws) const;

  /// The same with a temporary workspace: convenient for single queries, allocates.
  void log_likelihood(const StateMatrix& states, const Measurement& z, Eigen::Ref<Eigen::VectorXd> out) const;

  // ---- Capabilities for queries and reports (no casts needed) ----

  /// The parts a query reports: a product's parts; any other model is its own single part.
  virtual std::vector<const MeasurementModel*> components() const { return {this}; }

  /// Eq. 4-7's local moments at x (mean d, covariance d x d, in channels() order as the model
  /// stores them) if the model is a local Gaussian; false otherwise.
  virtual bool local_moments(Point2 x, Eigen::VectorXd& mean, Eigen::MatrixXd& cov) const {
    (void)x, (void)mean, (void)cov;
    return false;
  }

  // ---- The engine's steps (what a model implements; callers use log_likelihood) ----

  /// The lattice this model is evaluated on, or nullptr (exact at every state).
  virtual const StateLattice* lattice() const { return nullptr; }

  /// Per-measurement work for z (a full measurement in map channel order): validates it (throws
  /// ConfigError on a wrong size or a non-finite channel the model reads), then does the
  /// z-dependent work once. Called once per call, before any evaluation below.
  virtual void prepare(const Measurement& z, ModelWorkspace& ws) const = 0;

  /// Evaluates the prepared measurement at `states` (prepared before). Uses the lattice if the
  /// model has one (then this is the engine), else exact_log_likelihood.
  /// `xy` holds n states as interleaved (x, y) pairs (a row-major StateMatrix's data()).
  void evaluate_prepared(const double* xy, std::size_t n, double* out, ModelWorkspace& ws) const;

  /// log p(z | x) exactly (no lattice) at the n states `xy` (interleaved x, y); z as given to
  /// prepare(). Finite or -inf.
  virtual void exact_log_likelihood(const double* xy, std::size_t n, double* out, ModelWorkspace& ws) const = 0;

  /// Grows the workspace's buffers for calls with up to n states, so later calls do not allocate.
  /// Called by log_likelihood when n exceeds what was reserved; models with buffers extend it.
  virtual void reserve(std::size_t n, ModelWorkspace& ws) const;

  /// Bytes of precomputed model data one node's evaluation reads (its record), for the benchmarks'
  /// memory-traffic bound; 0 for a model that computes its nodes from the training pairs instead.
  virtual double node_bytes() const { return 0.0; }
  /// About how many multiply-adds node_log_likelihood spends per node. The engine's sparse path
  /// lists each occupied cell's four nodes without looking for the nodes adjacent cells share when
  /// this is at most kCellListingCost (a node then costs less than the lookups). The default, for
  /// models that compute nodes from many training pairs: costly.
  virtual double node_cost() const { return std::numeric_limits<double>::infinity(); }
  static constexpr double kCellListingCost = 256.0;
  /// log p(z | node) at the lattice nodes `nodes` (StateLattice::index order); only called if
  /// lattice() is non-null. out has nodes.size() entries.
  virtual void node_log_likelihood(std::span<const std::uint32_t> nodes, double* out, ModelWorkspace& ws) const;
  /// Whether cell_log_likelihood_bound gives finite bounds (the engine's cull of negligible states).
  virtual bool has_cell_bound() const { return false; }
  /// For the lattice cells whose lower-left nodes are `cells`: an upper bound of node_log_likelihood
  /// at the cell's four nodes for the prepared measurement, much cheaper than the values (+inf where
  /// there is none; the default everywhere). Only called if lattice() is non-null.
  virtual void cell_log_likelihood_bound(std::span<const std::uint32_t> cells, double* out, ModelWorkspace& ws) const;
};

using MeasurementModelPtr = std::shared_ptr<const MeasurementModel>;

}  // namespace hapticloc
