#include "hapticloc/models/local_gaussian_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <utility>

#include "hapticloc/core/error.hpp"
#include "hapticloc/core/parallel.hpp"
#include "hapticloc/core/simd.hpp"
#include "hapticloc/models/gaussian.hpp"
#include "model_common.hpp"

namespace hapticloc {

namespace {
constexpr double kNegInf = -std::numeric_limits<double>::infinity();

// The low-rank form's record: log_c, |m|^2, c (k), M packed by rows (k(k+1)/2).
constexpr std::size_t low_rank_stride(std::size_t k) { return 2 + k + k * (k + 1) / 2; }

// Scratch of the exact path and of the node precomputation; sized once.
struct Work {
  std::vector<std::uint32_t> idx;
  std::vector<double> dist;
  Eigen::MatrixXd nb;  // k x d neighbour measurements, centred in place
  Eigen::VectorXd mean, dz;
  Eigen::MatrixXd cov;
  CholeskyGaussian gauss;
  void size_for(std::size_t k, Eigen::Index d) {
    idx.reserve(k);
    dist.reserve(k);
    nb.resize(static_cast<Eigen::Index>(k), d);
    mean.resize(d);
    dz.resize(d);
    cov.resize(d, d);
  }
};

struct Workspace final : ModelWorkspace {
  Eigen::VectorXd zs;  // z gathered to the model's channels
  Eigen::VectorXd zt;  // zs scaled (z~)
  Eigen::VectorXd zf;  // node_dots' measurement features
  Eigen::VectorXd dz;  // direct_density's scratch
  Work work;
  // The low-rank form: the whitened measurement y and |y|^2, g = y_i . y per training pair (valid
  // where stamp == epoch, or for all pairs if all_epoch == epoch), v: k per thread.
  Eigen::VectorXd y, w;  // w = D^-1/2 y (whitened_dots)
  double yy = 0.0;
  std::vector<double> g;
  std::vector<std::uint32_t> stamp, missing;
  std::uint32_t epoch = 0, all_epoch = 0;
  std::vector<std::uint32_t> all_rows;  // 0 .. n-1 (the dense pass's row list)
  std::vector<double> v;
  std::size_t k = 0;
  void set_threads(int t) override {
    ModelWorkspace::set_threads(t);
    if (k > 0) v.assign(static_cast<std::size_t>(threads) * k, 0.0);
  }
};

// Eq. 4/5 (6/7): mean and 1/k covariance of the k nearest training measurements, plus the floor.
void knn_moments(const HapticMap& map, const MeasurementMatrix& zc, const Eigen::VectorXd& floor, std::size_t k,
                   Point2 x, Work& w) {
  map.index().knn(x, k, w.idx, w.dist);
  const auto n = static_cast<Eigen::Index>(w.idx.size());
  const Eigen::Index d = zc.cols();
  if (w.nb.rows() != n || w.nb.cols() != d) w.nb.resize(n, d);
  for (Eigen::Index j = 0; j < n; ++j) w.nb.row(j) = zc.row(w.idx[static_cast<std::size_t>(j)]);
  w.mean.noalias() = w.nb.colwise().mean().transpose();
  w.nb.rowwise() -= w.mean.transpose();
  w.cov.noalias() = w.nb.transpose() * w.nb;
  w.cov /= static_cast<double>(n);
  w.cov.diagonal() += floor;
}

// Eq. 6 at a node as one dot product (F, zf) in scaled channels z~ = (z - m) / s (m, s: the corpus
// mean and std per channel): log N = log_c - (z~ - mu~)^T P~ (z~ - mu~) / 2 with P~ = S Sigma^-1 S
// expands to F . zf, F = (-P~_rr / 2 and -P~_rq for q < r packed by rows, P~ mu~, log_c - mu~^T P~
// mu~ / 2), zf = (z~_r z~_q, z~, 1) formed once per measurement. A node costs d(d+1)/2 + d + 1
// multiply-adds instead of d triangular dot products. The expansion's rounding is ~1e-16 |F| |zf|:
// at the default floor (P~ <= 400) below 1e-10 nats (tests/models/test_model_lattice.cpp measures it
// against the exact density at nodes). A node where it could be larger (an ill-conditioned
// neighbourhood: no floor and k <= d, or unit-vector channels, see needs_direct_form) keeps the direct
// form instead: F = (its index among them, 0, ..., 0, NaN), so its dot is NaN and the caller
// evaluates its record (direct_density). A failed factorization stores F = (0, ..., 0, -inf): the
// node is -inf for every z.
//
// Short records are stored in groups of kGroup consecutive nodes, term by term: term q of node u at
// F[(u / kGroup * len + q) kGroup + u % kGroup] (record_at with group kGroup), so a group's kGroup
// dots are one vector of lanes over nodes, its terms read as one stream (the dense box evaluates
// whole rows of nodes). A node's value is its lane's, whether its group is evaluated whole or for it
// alone: the same value either way (and for any thread count). Long ones, one row per node (group 1).
constexpr std::size_t kGroup = 4;
constexpr std::size_t kMaxGroupedTerms = 16;  // d <= 4 channels

inline std::size_t record_at(std::size_t u, std::size_t q, std::size_t len, std::size_t group) {
  return (u / group * len + q) * group + u % group;
}

// The dots of the G groups g[0], ..., g[G - 1] (kGroup nodes each) into out (kGroup G values): G
// independent chains of multiply-adds in flight (one chain waits on each add's latency).
template <int G>
[[gnu::always_inline]] inline void group_dots(const double* F, const std::size_t* g, std::size_t len, const double* zf,
                                             double* out) {
  typedef double v4 __attribute__((vector_size(32)));
  static_assert(sizeof(v4) == kGroup * sizeof(double));
  v4 a[G];
  const double* f[G];
  for (int i = 0; i < G; ++i) {
    f[i] = F + g[i] * len * kGroup;
    v4 x;
    std::memcpy(&x, f[i], sizeof x);
    a[i] = x * zf[0];
  }
  for (std::size_t q = 1; q < len; ++q)
    for (int i = 0; i < G; ++i) {
      v4 x;
      std::memcpy(&x, f[i] + q * kGroup, sizeof x);
      a[i] += x * zf[q];
    }
  for (int i = 0; i < G; ++i) std::memcpy(out + static_cast<std::size_t>(i) * kGroup, &a[i], sizeof a[i]);
}

// How many whole groups (at most 4) the nodes from position k on list in order.
inline int whole_groups(const std::uint32_t* nodes, std::size_t k, std::size_t count) {
  int m = 0;
  for (; m < 4; ++m) {
    const std::size_t at = k + static_cast<std::size_t>(m) * kGroup;
    if (at + kGroup > count || nodes[at] % kGroup != 0) break;
    bool whole = true;
    for (std::size_t l = 1; l < kGroup; ++l) whole = whole && nodes[at + l] == nodes[at] + l;
    if (!whole || (m > 0 && nodes[at] != nodes[at - kGroup] + kGroup)) break;
  }
  return m;
}

HAPTICLOC_SIMD_CLONES
void grouped_dots(const std::uint32_t* nodes, std::size_t count, const double* F, std::size_t len, const double* zf,
                  double* out) {
  // Runs of whole groups (the dense box's rows) stream, four groups at a time. Other nodes (a
  // sparse call's cells) are collected until four groups are pending, whose lanes are then computed
  // together and read by each node; their records, mostly out of cache, are requested when first
  // met (their group's len kGroup-wide terms).
  constexpr std::size_t kLine = 64 / sizeof(double), kPending = 64;
  std::size_t pg[4];                // pending groups
  int np = 0;                       // how many
  std::size_t pk[kPending];         // pending nodes: position in the list
  std::uint8_t ps[kPending];        // and the slot of their group
  std::size_t nk = 0;
  double lanes[4 * kGroup];
  auto flush = [&] {
    if (np == 4) group_dots<4>(F, pg, len, zf, lanes);
    else if (np == 3) group_dots<3>(F, pg, len, zf, lanes);
    else if (np == 2) group_dots<2>(F, pg, len, zf, lanes);
    else if (np == 1) group_dots<1>(F, pg, len, zf, lanes);
    for (std::size_t i = 0; i < nk; ++i) out[pk[i]] = lanes[ps[i] * kGroup + nodes[pk[i]] % kGroup];
    np = 0;
    nk = 0;
  };
  std::size_t k = 0;
  while (k < count) {
    const int m = whole_groups(nodes, k, count);
    if (m > 0) {
      const std::size_t g0 = nodes[k] / kGroup, run[4] = {g0, g0 + 1, g0 + 2, g0 + 3};
      const int take = m == 4 ? 4 : (m >= 2 ? 2 : 1);
      if (take == 4) group_dots<4>(F, run, len, zf, out + k);
      else if (take == 2) group_dots<2>(F, run, len, zf, out + k);
      else group_dots<1>(F, run, len, zf, out + k);
      k += static_cast<std::size_t>(take) * kGroup;
      continue;
    }
    const std::size_t g = nodes[k] / kGroup;
    int slot = 0;
    while (slot < np && pg[slot] != g) ++slot;
    if (slot == np) {
      if (np == 4) {
        flush();
        slot = 0;
      }
      pg[np++] = g;
      const double* f = F + g * len * kGroup;
      for (std::size_t q = 0; q < len * kGroup; q += kLine) __builtin_prefetch(f + q);
    }
    if (nk == kPending) {  // many listings of the pending groups' nodes: compute them now
      flush();
      pg[0] = g;
      np = 1;
      slot = 0;
    }
    pk[nk] = k;
    ps[nk++] = static_cast<std::uint8_t>(slot);
    ++k;
  }
  flush();
}

// The records one row per node (group 1): each node's dot in SIMD lanes over its terms, four nodes
// at a time.
HAPTICLOC_SIMD_CLONES
void row_dots(const std::uint32_t* nodes, std::size_t count, const double* F, std::size_t len, const double* zf,
               double* out) {
  std::size_t k = 0;
  // Records kAhead nodes on are requested now: nodes of few particles spread out (the re-drawn
  // ones) sit anywhere in the map's records, mostly out of cache, and a miss would otherwise wait
  // for the dots before it.
  constexpr std::size_t kAhead = 8, kLine = 64 / sizeof(double);
  for (std::size_t a = 0; a < std::min(kAhead, count); ++a)
    for (std::size_t q = 0; q < len; q += kLine) __builtin_prefetch(F + static_cast<std::size_t>(nodes[a]) * len + q);
  for (; k + 4 <= count; k += 4) {
    for (std::size_t a = k + kAhead; a < std::min(k + kAhead + 4, count); ++a)
      for (std::size_t q = 0; q < len; q += kLine) __builtin_prefetch(F + static_cast<std::size_t>(nodes[a]) * len + q);
    const double* f0 = F + static_cast<std::size_t>(nodes[k]) * len;
    const double* f1 = F + static_cast<std::size_t>(nodes[k + 1]) * len;
    const double* f2 = F + static_cast<std::size_t>(nodes[k + 2]) * len;
    const double* f3 = F + static_cast<std::size_t>(nodes[k + 3]) * len;
    double a0 = 0.0, a1 = 0.0, a2 = 0.0, a3 = 0.0;
#pragma omp simd reduction(+ : a0, a1, a2, a3)
    for (std::size_t q = 0; q < len; ++q) {
      const double z = zf[q];
      a0 += f0[q] * z, a1 += f1[q] * z, a2 += f2[q] * z, a3 += f3[q] * z;
    }
    out[k] = a0, out[k + 1] = a1, out[k + 2] = a2, out[k + 3] = a3;
  }
  for (; k < count; ++k) {
    const double* f0 = F + static_cast<std::size_t>(nodes[k]) * len;
    double a0 = 0.0;
#pragma omp simd reduction(+ : a0)
    for (std::size_t q = 0; q < len; ++q) a0 += f0[q] * zf[q];
    out[k] = a0;
  }
}

// log N(z; mean, Sigma) from a direct-form record (log_c, mean, W = L^-1 packed by rows, Sigma = L
// L^T): log_c - |W (z - mean)|^2 / 2. dz: d doubles of scratch.
double direct_density(const double* rec, const double* z, std::size_t d, double* dz) {
  const double* mean = rec + 1;
  const double* W = rec + 1 + d;
  for (std::size_t r = 0; r < d; ++r) dz[r] = z[r] - mean[r];
  double maha = 0.0;
  for (std::size_t r = 0; r < d; ++r) {
    const double* Wr = W + r * (r + 1) / 2;
    double y = 0.0;
    for (std::size_t q = 0; q <= r; ++q) y += Wr[q] * dz[q];
    maha += y * y;
  }
  const double v = rec[0] - 0.5 * maha;
  return std::isfinite(v) ? v : kNegInf;
}

// Whether a node keeps the direct form: its factorization needed jitter (the covariance is
// numerically singular: the density is set by the jitter, and P~ by its inverse), or the expansion's
// rounding scale for measurements within the corpus's range (|z~|^2 <= r2), eps times the sum of
// the terms' magnitudes, exceeds 1e-6 nats. Measured: the error is below 1/20 of that scale (64
// channels: 1.7e-10 nats against 4.6e-9; 19: 4e-13 relative, tests/models/test_model_lattice.cpp).
bool needs_direct_form(const double* F, std::size_t d, double r2, double jitter) {
  if (jitter > 0.0) return true;
  const std::size_t packed = d * (d + 1) / 2;
  double quad = 0.0, lin = 0.0;
  for (std::size_t q = 0; q < packed; ++q) quad += std::abs(F[q]);
  for (std::size_t q = 0; q < d; ++q) lin += std::abs(F[packed + q]);
  const double scale = 0x1.0p-52 * (quad * r2 + lin * std::sqrt(r2) + std::abs(F[packed + d]));
  return !(scale <= 1e-6);
}
}  // namespace

LocalGaussianModel::LocalGaussianModel(std::shared_ptr<const HapticMap> map, std::vector<std::size_t> channels,
                                       LocalGaussianParams params, std::optional<StateLattice> lattice,
                                       std::string name)
    : map_(std::move(map)), channels_(std::move(channels)), params_(params), name_(std::move(name)),
      lattice_(std::move(lattice)) {
  if (!map_) throw ConfigError("model '" + name_ + "': no map");
  detail::check_channels(*map_, channels_, name_);
  sorted_channels_ = channels_;
  std::sort(sorted_channels_.begin(), sorted_channels_.end());
  if (params_.k == 0 || params_.k > map_->size())
    throw ConfigError("model '" + name_ + "': k = " + std::to_string(params_.k) +
                      " must be between 1 and the map size " + std::to_string(map_->size()));
  if (!(params_.floor_fraction >= 0.0) || !std::isfinite(params_.floor_fraction))
    throw ConfigError("model '" + name_ + "': floor_fraction must be >= 0, got " + std::to_string(params_.floor_fraction));
  if (lattice_ && !lattice_->valid()) throw ConfigError("model '" + name_ + "': invalid lattice");
  zc_ = detail::gather_columns(map_->measurements(), channels_);
  floor_ = variance_floor(map_->channel_std(), channels_, params_.floor_fraction);
  if (!lattice_) return;

  const auto di = static_cast<Eigen::Index>(channels_.size());
  center_ = zc_.colwise().mean().transpose();
  scale_.resize(di);
  for (Eigen::Index c = 0; c < di; ++c) {
    const double sd = map_->channel_std()(static_cast<Eigen::Index>(channels_[static_cast<std::size_t>(c)]));
    scale_(c) = sd > 0.0 && std::isfinite(sd) ? sd : 1.0;
  }
  if (low_rank_applies(channels_.size(), params_.k, params_.floor_fraction) && build_low_rank_form()) return;
  build_quadratic_form();
}

void LocalGaussianModel::build_quadratic_form() {
  const std::size_t d = channels_.size(), packed = d * (d + 1) / 2;
  const auto di = static_cast<Eigen::Index>(d);
  const std::size_t nodes = lattice_->nodes();
  stride_ = packed + d + 1;
  // Short records in groups of kGroup nodes (grouped_dots), the last group padded with nodes that are
  // never read: at 100,000 particles (the dense box) proprio's 10 terms took ~7 % less of the step
  // that way; a lone node then reads its group's kGroup records (a 75-particle call: 8-channel
  // records of 45 terms took 2x longer), so long records stay one row per node (row_dots).
  group_ = stride_ <= kMaxGroupedTerms ? kGroup : 1;
  const std::size_t padded = (nodes + group_ - 1) / group_ * group_;
  nodes_.assign(padded * stride_, 0.0);
  for (std::size_t c = 0; c < padded; ++c) nodes_[record_at(c, stride_ - 1, stride_, group_)] = kNegInf;
  node_log_c_.assign(nodes, kNegInf);  // a failed node's value stays -inf
  const double log2pi = std::log(2.0 * std::numbers::pi);
  const auto total = static_cast<long>(nodes);
  // The corpus's range in scaled channels, for needs_direct_form.
  double r2 = 1.0;
  for (Eigen::Index r = 0; r < zc_.rows(); ++r)
    r2 = std::max(r2, ((zc_.row(r).transpose() - center_).cwiseQuotient(scale_)).squaredNorm());
  std::vector<char> direct(nodes, 0);
#pragma omp parallel
  {
    Work w;  // per thread
    w.size_for(params_.k, di);
    Eigen::MatrixXd P(di, di);
    Eigen::VectorXd mu(di), b(di);
    std::vector<double> rec(stride_);
#pragma omp for schedule(static)
    for (long c = 0; c < total; ++c) {
      const long i = c % lattice_->nx, j = c / lattice_->nx;
      knn_moments(*map_, zc_, floor_, params_.k, lattice_->node(i, j), w);
      if (!w.gauss.compute(w.cov)) continue;  // stays (0, ..., 0, -inf)
      const double log_c = -0.5 * (w.gauss.log_det() + static_cast<double>(d) * log2pi);
      node_log_c_[static_cast<std::size_t>(c)] = log_c;
      // P~ = S Sigma^-1 S from the factor: Sigma^-1 = L^-T L^-1.
      P.setIdentity();
      w.gauss.factor().triangularView<Eigen::Lower>().solveInPlace(P);
      P = (P.transpose() * P).eval();
      P = scale_.asDiagonal() * P * scale_.asDiagonal();
      mu = (w.mean - center_).cwiseQuotient(scale_);
      b.noalias() = P * mu;
      double* f = rec.data();
      for (Eigen::Index r = 0; r < di; ++r) {
        for (Eigen::Index q = 0; q < r; ++q) *f++ = -P(r, q);
        *f++ = -0.5 * P(r, r);
      }
      for (Eigen::Index r = 0; r < di; ++r) *f++ = b(r);
      *f = log_c - 0.5 * mu.dot(b);
      for (std::size_t q = 0; q < stride_; ++q) nodes_[record_at(static_cast<std::size_t>(c), q, stride_, group_)] = rec[q];
      direct[static_cast<std::size_t>(c)] = needs_direct_form(rec.data(), d, r2, w.gauss.jitter());
    }
  }
  // The direct-form records, in node order (so the same for any thread count).
  Work w;
  w.size_for(params_.k, di);
  const std::size_t rec_len = 1 + d + packed;
  for (std::size_t c = 0; c < nodes; ++c) {
    if (!direct[c]) continue;
    const auto i = static_cast<long>(c % static_cast<std::size_t>(lattice_->nx));
    const auto j = static_cast<long>(c / static_cast<std::size_t>(lattice_->nx));
    knn_moments(*map_, zc_, floor_, params_.k, lattice_->node(i, j), w);
    w.gauss.compute(w.cov);
    for (std::size_t q = 0; q < stride_; ++q) nodes_[record_at(c, q, stride_, group_)] = 0.0;
    nodes_[record_at(c, 0, stride_, group_)] = static_cast<double>(direct_.size() / rec_len);
    nodes_[record_at(c, stride_ - 1, stride_, group_)] = std::numeric_limits<double>::quiet_NaN();
    direct_.push_back(-0.5 * (w.gauss.log_det() + static_cast<double>(d) * log2pi));
    for (Eigen::Index r = 0; r < di; ++r) direct_.push_back(w.mean(r));
    // W = L^-1, lower triangular.
    w.cov = w.gauss.factor().triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(di, di));
    for (Eigen::Index r = 0; r < di; ++r)
      for (Eigen::Index q = 0; q <= r; ++q) direct_.push_back(w.cov(r, q));
  }
}

// The low-rank form. In channels whitened by the floor D, y = D^-1/2 (z - center), a node's
// covariance is I + U U^T with U = [y_i - m] / sqrt(k) over its k neighbours (d x k, rank < k).
// Woodbury: (I + U U^T)^-1 = I - U M U^T with M = (I + U^T U)^-1 (k x k), and log det = log det D
// + log det(I + U^T U). So with r = y - m and v = U^T r,
//   log N = log_c - (|r|^2 - v^T M v) / 2,   v_i = ((y_i . y) - mean_I(y_i . y)) / sqrt(k) - c_i,
// c_i = (y_i - m) . m / sqrt(k), |r|^2 = |y|^2 - 2 mean_I(y_i . y) + |m|^2. The dot products
// g_i = y_i . y are per training pair and per measurement, shared by every node whose
// neighbourhood holds i; a node then costs k(k+1)/2 + 3k operations instead of d(d+1)/2 + d.
// Rounding: g_i is off by <= eps |y_i| |y|, and d log N / d g_i = 1/k + ((M v)_i - mean(M v)) /
// sqrt(k) with |M v| <= |r| / 2 (the singular values of M U^T are s / (1 + s^2) <= 1/2). So for
// |y| <= R (the corpus's range) a node's error is below eps (R sum_I |y_i| (1/k + (R + |m|) /
// sqrt(k)) + (R + |m|)^2); the form is used only if that is below 1e-6 nats at every node.
bool LocalGaussianModel::build_low_rank_form() {
  const std::size_t d = channels_.size(), k = params_.k;
  const auto di = static_cast<Eigen::Index>(d), ki = static_cast<Eigen::Index>(k);
  if (!(floor_.minCoeff() > 0.0)) return false;
  white_ = floor_.cwiseSqrt().cwiseInverse();
  double R2 = 1.0;
  for (Eigen::Index r = 0; r < zc_.rows(); ++r)
    R2 = std::max(R2, (zc_.row(r) - center_.transpose()).cwiseProduct(white_.transpose()).squaredNorm());
  const double R = std::sqrt(R2);
  const std::size_t nodes = lattice_->nodes();
  stride_ = low_rank_stride(k);
  nodes_.assign(nodes * stride_, 0.0);
  nbr_.assign(nodes * k, 0);
  for (std::size_t c = 0; c < nodes; ++c) nodes_[c * stride_] = kNegInf;
  node_log_c_.assign(nodes, kNegInf);  // a failed node's value stays -inf
  const double log_c0 = -0.5 * (static_cast<double>(d) * std::log(2.0 * std::numbers::pi) + floor_.array().log().sum());
  const double inv_sqrt_k = 1.0 / std::sqrt(static_cast<double>(k));
  const auto total = static_cast<long>(nodes);
  long rounding_failures = 0;
#pragma omp parallel reduction(+ : rounding_failures)
  {
    std::vector<std::uint32_t> idx;
    std::vector<double> dist;
    Eigen::MatrixXd Y(ki, di), G(ki, ki), M(ki, ki);
    Eigen::VectorXd m(di);
    Eigen::LLT<Eigen::MatrixXd> llt(ki);
#pragma omp for schedule(static)
    for (long c = 0; c < total; ++c) {
      const long i = c % lattice_->nx, j = c / lattice_->nx;
      map_->index().knn(lattice_->node(i, j), k, idx, dist);
      if (idx.size() != k) continue;  // stays -inf (k <= map size is checked above)
      double sum_norm = 0.0;
      for (Eigen::Index q = 0; q < ki; ++q) {
        Y.row(q) = (zc_.row(idx[static_cast<std::size_t>(q)]) - center_.transpose()).cwiseProduct(white_.transpose());
        sum_norm += Y.row(q).norm();
      }
      m = Y.colwise().mean().transpose();
      Y.rowwise() -= m.transpose();
      G.noalias() = Y * Y.transpose();
      G /= static_cast<double>(k);
      G.diagonal().array() += 1.0;
      llt.compute(G);
      if (llt.info() != Eigen::Success) continue;
      M.setIdentity();
      llt.solveInPlace(M);
      double* f = nodes_.data() + static_cast<std::size_t>(c) * stride_;
      const double mm = m.squaredNorm();
      f[0] = log_c0 - llt.matrixLLT().diagonal().array().log().sum();
      node_log_c_[static_cast<std::size_t>(c)] = f[0];
      f[1] = mm;
      for (Eigen::Index q = 0; q < ki; ++q) f[2 + q] = Y.row(q).dot(m) * inv_sqrt_k;
      // M packed by rows, off-diagonals doubled: v^T M v = sum_r v_r sum_{q <= r} f_rq v_q.
      double* p = f + 2 + k;
      for (Eigen::Index r = 0; r < ki; ++r) {
        for (Eigen::Index q = 0; q < r; ++q) *p++ = 2.0 * M(r, q);
        *p++ = M(r, r);
      }
      std::copy(idx.begin(), idx.end(), nbr_.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(c) * k));
      const double rm = R + std::sqrt(mm);
      const double bound = 0x1.0p-52 * (R * sum_norm * (1.0 / static_cast<double>(k) + rm * inv_sqrt_k) + rm * rm);
      if (!(bound <= 1e-6)) ++rounding_failures;
    }
  }
  if (rounding_failures == 0) {
    low_rank_ = true;
    return true;
  }
  nodes_.clear();
  nbr_.clear();
  return false;
}

// The low-rank form's nodes (see above): g = y_i . y per training pair, computed where a node first
// needs it this measurement (stamps), or for every pair before a large or threaded call.
namespace {
// g[rows[t]] = y_i . y for the training rows zc (n x d, raw): (zc_i - center) . w with w = D^-1/2
// y, the same centred terms as y_i . y. One compiled body for the lazy and the dense passes, so a
// pair's g is bitwise the same either way.
HAPTICLOC_SIMD_CLONES __attribute__((noinline))
void whitened_dots(const std::uint32_t* rows, std::size_t n, const double* zc, const double* center, std::size_t d,
                   const double* w, double* g) {
  constexpr std::size_t ahead = 4;  // the rows are scattered (a node's neighbours): fetch ahead
  for (std::size_t t = 0; t < n; ++t) {
    if (t + ahead < n) {
      const char* next = reinterpret_cast<const char*>(zc + static_cast<std::size_t>(rows[t + ahead]) * d);
      for (std::size_t b = 0; b < d * sizeof(double); b += 64) __builtin_prefetch(next + b);
    }
    const double* zi = zc + static_cast<std::size_t>(rows[t]) * d;
    double a = 0.0;
#pragma omp simd reduction(+ : a)
    for (std::size_t q = 0; q < d; ++q) a += (zi[q] - center[q]) * w[q];
    g[rows[t]] = a;
  }
}

// The low-rank form at count nodes: records F (stride low_rank_stride(k)), neighbours nb (k per
// node), g valid at every neighbour. v: k doubles of scratch.
HAPTICLOC_SIMD_CLONES
void low_rank_nodes(const std::uint32_t* nodes, std::size_t count, const double* F, const std::uint32_t* nb,
                    std::size_t k, const double* g, double yy, double* v, double* out) {
  const std::size_t stride = low_rank_stride(k);
  const double inv_k = 1.0 / static_cast<double>(k), inv_sqrt_k = 1.0 / std::sqrt(static_cast<double>(k));
  for (std::size_t n = 0; n < count; ++n) {
    if (n + 1 < count) {  // the next record: one node's rows are too short for the prefetcher to start
      const char* next = reinterpret_cast<const char*>(F + static_cast<std::size_t>(nodes[n + 1]) * stride);
      for (std::size_t b = 0; b < stride * sizeof(double); b += 64) __builtin_prefetch(next + b);
    }
    const double* f = F + static_cast<std::size_t>(nodes[n]) * stride;
    const std::uint32_t* I = nb + static_cast<std::size_t>(nodes[n]) * k;
    if (f[0] == kNegInf) {
      out[n] = kNegInf;
      continue;
    }
    double gs = 0.0;
    for (std::size_t q = 0; q < k; ++q) gs += (v[q] = g[I[q]]);
    const double gbar = gs * inv_k;
    const double* c = f + 2;
    for (std::size_t q = 0; q < k; ++q) v[q] = (v[q] - gbar) * inv_sqrt_k - c[q];
    const double* p = f + 2 + k;
    double vmv = 0.0;
    for (std::size_t r = 0; r < k; ++r, p += r) {
      double s = 0.0;
#pragma omp simd reduction(+ : s)
      for (std::size_t q = 0; q <= r; ++q) s += p[q] * v[q];
      vmv += v[r] * s;
    }
    const double value = f[0] - 0.5 * ((yy - 2.0 * gbar + f[1]) - vmv);
    out[n] = std::isfinite(value) ? value : kNegInf;
  }
}
}  // namespace

std::unique_ptr<ModelWorkspace> LocalGaussianModel::make_workspace() const {
  auto ws = std::make_unique<Workspace>();
  const auto d = static_cast<Eigen::Index>(channels_.size());
  ws->zs.resize(d);
  ws->zt.resize(d);
  ws->zf.resize(static_cast<Eigen::Index>(stride_));
  ws->dz.resize(d);
  ws->work.size_for(params_.k, d);
  if (low_rank_) {
    const auto n = static_cast<std::size_t>(zc_.rows());
    ws->y.resize(d);
    ws->w.resize(d);
    ws->g.assign(n, 0.0);
    ws->stamp.assign(n, 0);
    ws->missing.reserve(std::max<std::size_t>(4096, 2 * params_.k));
    ws->all_rows.resize(n);
    for (std::size_t r = 0; r < n; ++r) ws->all_rows[r] = static_cast<std::uint32_t>(r);
    ws->k = params_.k;
    ws->set_threads(ws->threads);
  }
  return ws;
}

void LocalGaussianModel::prepare(const Measurement& z, ModelWorkspace& base) const {
  auto& ws = static_cast<Workspace&>(base);
  detail::check_measurement(*map_, channels_, z, name_);
  for (std::size_t j = 0; j < channels_.size(); ++j)
    ws.zs(static_cast<Eigen::Index>(j)) = z(static_cast<Eigen::Index>(channels_[j]));
  if (!lattice_) return;
  if (low_rank_) {
    ws.y = (ws.zs - center_).cwiseProduct(white_);
    ws.yy = ws.y.squaredNorm();
    ws.w = ws.y.cwiseProduct(white_);
    if (++ws.epoch == 0) {  // wrapped: every stamp is stale
      std::fill(ws.stamp.begin(), ws.stamp.end(), 0u);
      ws.epoch = 1;
    }
    return;
  }
  // zf = (z~_r z~_q for q <= r by rows, z~, 1): node_dots' measurement side.
  const auto d = static_cast<Eigen::Index>(channels_.size());
  double* f = ws.zf.data();
  Eigen::VectorXd& zt = ws.zt;
  zt = (ws.zs - center_).cwiseQuotient(scale_);
  for (Eigen::Index r = 0; r < d; ++r)
    for (Eigen::Index q = 0; q <= r; ++q) *f++ = zt(r) * zt(q);
  for (Eigen::Index r = 0; r < d; ++r) *f++ = zt(r);
  *f = 1.0;
}

void LocalGaussianModel::exact_log_likelihood(const double* xy, std::size_t n, double* out, ModelWorkspace& base) const {
  auto& ws = static_cast<Workspace&>(base);
  Work& w = ws.work;
  for (std::size_t r = 0; r < n; ++r) {
    const Point2 x{xy[2 * r], xy[2 * r + 1]};
    if (!std::isfinite(x.x) || !std::isfinite(x.y)) {
      out[r] = kNegInf;
      continue;
    }
    knn_moments(*map_, zc_, floor_, params_.k, x, w);
    w.gauss.compute(w.cov);
    w.dz = ws.zs - w.mean;
    out[r] = w.gauss.log_density(w.dz);
  }
}

void LocalGaussianModel::cell_log_likelihood_bound(std::span<const std::uint32_t> cells, double* out,
                                                   ModelWorkspace&) const {
  // log N(z; mean, Sigma) <= its normalizer log_c (z = mean); the records' rounding near the mean is
  // ~1e-11 nats (needs_direct_form keeps the ill-conditioned ones direct): 1e-6 allowed.
  const auto nx = static_cast<std::size_t>(lattice_->nx);
  for (std::size_t k = 0; k < cells.size(); ++k) {
    const double* c = node_log_c_.data() + cells[k];
    out[k] = std::max(std::max(c[0], c[1]), std::max(c[nx], c[nx + 1])) + 1e-6;
  }
}

void LocalGaussianModel::node_log_likelihood(std::span<const std::uint32_t> nodes, double* out,
                                             ModelWorkspace& base) const {
  auto& ws = static_cast<Workspace&>(base);
  const auto count = static_cast<std::ptrdiff_t>(nodes.size());
  // Each node alone: threads (large calls only) give bitwise the same values as one.
  const int threads = nodes.size() >= 2048 ? ws.threads : 1;
  if (low_rank_) {
    const std::size_t k = params_.k, d = channels_.size(), n = ws.g.size();
    // Every pair's g at once when the nodes' neighbourhoods would touch most pairs, or when
    // threads share g (a lazy fill would race); then the nodes read g only.
    if (ws.all_epoch != ws.epoch && (threads > 1 || nodes.size() * k >= n)) {
      const long blocks = static_cast<long>(std::min<std::size_t>(static_cast<std::size_t>(threads), n));
      parallel_for(blocks, threads, [&](long b) {
        const std::size_t lo = n * static_cast<std::size_t>(b) / static_cast<std::size_t>(blocks);
        const std::size_t hi = n * static_cast<std::size_t>(b + 1) / static_cast<std::size_t>(blocks);
        whitened_dots(ws.all_rows.data() + lo, hi - lo, zc_.data(), center_.data(), d, ws.w.data(), ws.g.data());
      });
      ws.all_epoch = ws.epoch;
    }
    if (ws.all_epoch != ws.epoch) {  // one thread: each pair's g where a node first needs it
      ws.missing.clear();
      for (std::size_t c = 0; c < nodes.size(); ++c) {
        const std::uint32_t* nb = nbr_.data() + static_cast<std::size_t>(nodes[c]) * k;
        for (std::size_t q = 0; q < k; ++q)
          if (ws.stamp[nb[q]] != ws.epoch) {
            ws.stamp[nb[q]] = ws.epoch;
            ws.missing.push_back(nb[q]);
          }
        if (ws.missing.size() + k > ws.missing.capacity() || c + 1 == nodes.size()) {
          whitened_dots(ws.missing.data(), ws.missing.size(), zc_.data(), center_.data(), d, ws.w.data(), ws.g.data());
          ws.missing.clear();
        }
      }
    }
    parallel_for(threads, threads, [&](long t) {
      const std::ptrdiff_t lo = count * t / threads, hi = count * (t + 1) / threads;
      low_rank_nodes(nodes.data() + lo, static_cast<std::size_t>(hi - lo), nodes_.data(), nbr_.data(), k, ws.g.data(),
                     ws.yy, ws.v.data() + static_cast<std::size_t>(t) * k, out + lo);
    });
    return;
  }
  parallel_for(threads, threads, [&](long t) {  // one contiguous range per thread
    const std::ptrdiff_t lo = count * t / threads, hi = count * (t + 1) / threads;
    (group_ == kGroup ? grouped_dots : row_dots)(nodes.data() + lo, static_cast<std::size_t>(hi - lo), nodes_.data(),
                                                 stride_, ws.zf.data(), out + lo);
  });
  // NaN: a direct-form node (its record), or an overflowing z (-inf, as the exact density's
  // non-finite values); +inf: -inf.
  const std::size_t d = channels_.size(), rec_len = 1 + d + d * (d + 1) / 2;
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    if (out[k] < std::numeric_limits<double>::infinity()) continue;
    const std::size_t u = nodes[k];
    out[k] = std::isnan(nodes_[record_at(u, stride_ - 1, stride_, group_)])
                 ? direct_density(direct_.data() + static_cast<std::size_t>(nodes_[record_at(u, 0, stride_, group_)]) * rec_len,
                                  ws.zs.data(), d, ws.dz.data())
                 : kNegInf;
  }
}

void LocalGaussianModel::moments(Point2 x, Eigen::VectorXd& mean_out, Eigen::MatrixXd& cov_out) const {
  Work w;
  w.size_for(params_.k, static_cast<Eigen::Index>(channels_.size()));
  knn_moments(*map_, zc_, floor_, params_.k, x, w);
  mean_out = w.mean;
  cov_out = w.cov;
}

}  // namespace hapticloc
