#include "hapticloc/filter/resampling.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "hapticloc/core/error.hpp"
#include "hapticloc/core/simd.hpp"

namespace hapticloc {

namespace {
constexpr double kNegInf = -std::numeric_limits<double>::infinity();
}

double normalize_log_weights(Eigen::Ref<Eigen::VectorXd> v) {
  const double uniform = -std::log(static_cast<double>(std::max<Eigen::Index>(1, v.size())));
  const double lse = log_sum_exp(v);
  if (!std::isfinite(lse)) {
    if (lse == std::numeric_limits<double>::infinity()) {
      // Some +inf entries: they share all the mass.
      Eigen::Index count = 0;
      for (Eigen::Index i = 0; i < v.size(); ++i) count += v[i] == lse;
      const double lw = -std::log(static_cast<double>(count));
      for (Eigen::Index i = 0; i < v.size(); ++i) v[i] = v[i] == lse ? lw : kNegInf;
      return lse;
    }
    v.setConstant(uniform);
    return kNegInf;
  }
  for (Eigen::Index i = 0; i < v.size(); ++i) v[i] = std::isnan(v[i]) ? kNegInf : v[i] - lse;
  return lse;
}

double effective_sample_size(const Eigen::Ref<const Eigen::VectorXd>& normalized_log_w) {
  const double s = (2.0 * normalized_log_w.array()).exp().sum();
  return s > 0.0 ? 1.0 / s : 0.0;
}

void systematic_resample(std::span<const double> w, double u, std::span<std::size_t> out) {
  const std::size_t n_in = w.size(), n = out.size();
  if (n == 0 || n_in == 0) return;
  const double step = 1.0 / static_cast<double>(n);
  std::size_t j = 0;
  double cum = w[0];
  for (std::size_t i = 0; i < n; ++i) {
    const double target = (u + static_cast<double>(i)) * step;
    while (target > cum && j + 1 < n_in) cum += w[++j];
    out[i] = j;
  }
}

namespace {

// Pointer counts F(c) = #{i < count : (u + i) * step <= c} for a chunk of running sums, in SIMD lanes
// (AVX2 where the CPU has it): k[j] = floor(g) + 1 clamped to [0, count] with g = c[j] / step - u,
// certain when g is more than kMargin from an integer and from the ends. Returns whether some lane
// is not, which the caller decides by the merge's own comparisons (almost never: near-ties only).
constexpr double kMargin = 1e-6;

HAPTICLOC_SIMD_CLONES_WIDE
bool pointer_counts(const double* c, std::size_t len, double inv_step, double u, double span_end, double* k) {
  // Written as min/max/copysign (a branch, or a select GCC must keep under -ftrapping-math, would
  // keep the loop scalar). r = g rounded to nearest by the 2^52 trick (std::floor does not vectorize
  // there), exact for |g| < 2^51; floor(g) + 1 = r + 1 above r, r below. Below the first pointer that
  // is <= 0 and beyond the last > count, so the clamp gives both ends. A lane is sure where g is
  // outside [-kMargin, count + kMargin] or more than kMargin from an integer.
  double margin = 1.0;
#pragma omp simd reduction(min : margin)
  for (std::size_t j = 0; j < len; ++j) {
    const double g = c[j] * inv_step - u, r = (g + 0x1.0p52) - 0x1.0p52, d = g - r;
    k[j] = std::min(std::max(r + 0.5 + std::copysign(0.5, d), 0.0), span_end);
    const double outside = std::max(-kMargin - g, g - (span_end + kMargin));
    const double inside = std::min(std::abs(d) - kMargin, (span_end - kMargin) - g);
    margin = std::min(margin, std::max(outside, inside));
  }
  return !(margin > 0.0);
}

}  // namespace

void systematic_resample_starts(std::span<const double> w, double total, double u, std::size_t count,
                                std::span<std::uint32_t> pick) {
  const std::size_t n_in = w.size();
  if (count == 0 || n_in == 0) return;
  if (pick.size() < count)
    throw ConfigError("systematic resampling: scratch holds " + std::to_string(pick.size()) + " entries for " +
                      std::to_string(count) + " pointers");
  const double step = total / static_cast<double>(count);
  // The merge of the pointers t_i = (u + i) * step with the running sum C_j (systematic_resample)
  // without its data-dependent branches: pointer i takes the first j with t_i <= C_j, so the
  // pointers up to j number F(C_j) = #{i : t_i <= C_j}; state j is stored at pick[F(C_(j-1))] (a
  // later j with the same start overwrites an earlier one that takes no pointer), and a running
  // maximum fills the repeats. Per chunk: the running sums (the one serial chain, in the merge's
  // order, so the same values), F of each from a division (pointer_counts, in lanes), corrected by
  // the merge's own comparison where the division is within kMargin of an integer, then the stores.
  const auto last = static_cast<long>(count);
  const double inv_step = step > 0.0 ? 1.0 / step : 0.0;
  // g = c / step - u is within ~1e-11 of exact here (|g| <= count < 2^32), far inside kMargin.
  const double span_end = static_cast<double>(count);
  auto exact_count = [&](double c, long k) -> long {
    k = std::clamp(k, 0L, last);
    while (k > 0 && (u + static_cast<double>(k - 1)) * step > c) --k;
    while (k < last && (u + static_cast<double>(k)) * step <= c) ++k;
    return k;
  };
  std::fill_n(pick.data(), count, 0u);
  constexpr std::size_t kChunk = 256;
  alignas(32) double sums[2][kChunk], ks[kChunk];
  const std::size_t n_sums = n_in - 1;  // the last state's sum is never compared (it takes the rest)
  auto chunk_len = [&](std::size_t j0) { return j0 < n_sums ? std::min(kChunk, n_sums - j0) : std::size_t{0}; };
  double cum = 0.0;
  for (std::size_t j = 0, len = chunk_len(0); j < len; ++j) sums[0][j] = cum += w[j];
  long start = 0;
  // The next chunk's running sums are formed inside this chunk's store loop: the add chain's latency
  // then overlaps the stores instead of adding to them (the same sums, in the same order).
  for (std::size_t j0 = 0, c = 0; j0 < n_sums && start < last; j0 += kChunk, c ^= 1) {
    const std::size_t len = chunk_len(j0), next_len = chunk_len(j0 + kChunk);
    const double* cs = sums[c];
    double* next = sums[c ^ 1];
    const double* wn = next_len > 0 ? w.data() + j0 + kChunk : w.data();  // read only if next_len > 0
    const bool unsure = pointer_counts(cs, len, inv_step, u, span_end, ks);
    const std::size_t both = std::min(len, next_len);
    std::size_t j = 0;
    for (; j < both && start < last; ++j) {
      next[j] = cum += wn[j];
      pick[static_cast<std::size_t>(start)] = static_cast<std::uint32_t>(j0 + j);
      start = static_cast<long>(ks[j]);
      if (unsure) start = exact_count(cs[j], start);
    }
    if (start >= last) break;
    for (std::size_t i = j; i < next_len; ++i) next[i] = cum += wn[i];
    for (; j < len && start < last; ++j) {
      pick[static_cast<std::size_t>(start)] = static_cast<std::uint32_t>(j0 + j);
      start = static_cast<long>(ks[j]);
      if (unsure) start = exact_count(cs[j], start);
    }
  }
  // The last state takes every pointer beyond the others (the round-off of the sum), as in the merge.
  if (start < last) pick[static_cast<std::size_t>(start)] = static_cast<std::uint32_t>(n_in - 1);
}

std::uint32_t max_resampling_start(std::span<const std::uint32_t> pick, std::size_t lo, std::size_t hi) {
  // Stored states increase with their position and the rest are 0, so the last nonzero entry is the
  // maximum: one or two reads unless one state takes most of the range's pointers.
  while (hi > lo && pick[hi - 1] == 0) --hi;
  return hi > lo ? pick[hi - 1] : 0;
}

std::uint32_t gather_resampled_rows(std::span<const std::uint32_t> pick, std::size_t lo, std::size_t hi,
                                    std::uint32_t run, const double* src, double* dst) {
  // The running maximum of each chunk of 8 first (independent of `run`), then each against `run`:
  // one max per chunk on the loop-carried chain instead of one per row. A row is one 16-byte copy.
  constexpr std::size_t kChunk = 8;
  std::size_t i = lo;
  for (; i + kChunk <= hi; i += kChunk) {
    std::uint32_t m[kChunk];
    m[0] = pick[i];
    for (std::size_t k = 1; k < kChunk; ++k) m[k] = std::max(m[k - 1], pick[i + k]);
    for (std::size_t k = 0; k < kChunk; ++k)
      std::memcpy(dst + 2 * (i + k), src + 2 * static_cast<std::size_t>(std::max(run, m[k])), 2 * sizeof(double));
    run = std::max(run, m[kChunk - 1]);
  }
  for (; i < hi; ++i) {
    run = std::max(run, pick[i]);
    std::memcpy(dst + 2 * i, src + 2 * static_cast<std::size_t>(run), 2 * sizeof(double));
  }
  return run;
}

void systematic_resample_rows(std::span<const double> w, double total, double u, const double* src, double* dst,
                              std::size_t count, std::span<std::uint32_t> pick) {
  if (count == 0 || w.empty()) return;
  systematic_resample_starts(w, total, u, count, pick);
  gather_resampled_rows(pick, 0, count, 0, src, dst);
}

void systematic_resample(const Eigen::Ref<const Eigen::VectorXd>& normalized_log_w, Rng& rng,
                         std::vector<std::size_t>& out) {
  const Eigen::VectorXd w = normalized_log_w.array().exp();
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  systematic_resample(std::span<const double>(w.data(), static_cast<std::size_t>(w.size())), u01(rng), out);
}

}  // namespace hapticloc
