#pragma once
// Pure steps on plain arrays of log weights; tested alone.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "hapticloc/core/log_math.hpp"
#include "hapticloc/core/types.hpp"

namespace hapticloc {

/// Subtracts log_sum_exp so that sum(exp(v)) == 1. Returns the log normalizer (the step's log
/// evidence). If every entry is -inf (or NaN), sets all to -log(n) and returns -inf; NaN entries
/// become -inf; +inf entries share all the mass.
double normalize_log_weights(Eigen::Ref<Eigen::VectorXd> v);

/// 1 / sum(w^2) for normalized log weights: the one definition of the effective sample size.
double effective_sample_size(const Eigen::Ref<const Eigen::VectorXd>& normalized_log_w);

/// Low-variance (systematic) resampling: out.size() indices drawn in proportion to the weights
/// `w` (normalized, non-negative), pointers at (u + i) / out.size(), u in [0, 1). O(n + out). The
/// last bin takes every pointer beyond the round-off of the cumulative sum.
void systematic_resample(std::span<const double> w, double u, std::span<std::size_t> out);

/// systematic_resample fused with the copy of the chosen states: `count` rows of the interleaved
/// (x, y) states `src` (w.size() of them) into `dst`, pointers at (u + i) * total / count, where
/// `total` is the sum of the (unnormalized, non-negative) weights w. The filter's resampling.
/// `pick` (>= count entries, < 2^32 states) is its scratch; O(w.size() + count) without
/// data-dependent branches, the same states as the merge.
void systematic_resample_rows(std::span<const double> w, double total, double u, const double* src, double* dst,
                              std::size_t count, std::span<std::uint32_t> pick);

/// The first half of systematic_resample_rows: pick[s] = the last state whose pointers start at
/// pointer s, 0 where none starts, for s < count; the running maximum over pick then gives each
/// pointer its state (gather_resampled_rows). Same arguments and scratch check.
void systematic_resample_starts(std::span<const double> w, double total, double u, std::size_t count,
                                std::span<std::uint32_t> pick);

/// max(pick[lo..hi)) of systematic_resample_starts' output (0 if the range is empty).
std::uint32_t max_resampling_start(std::span<const std::uint32_t> pick, std::size_t lo, std::size_t hi);

/// The second half: dst row i = src row max(run, pick[lo..i]) for i in [lo, hi), and returns that
/// maximum at hi - 1 (run if the range is empty). `run` = max(pick[0..lo)), so ranges copied
/// apart (on threads) give the rows of one pass.
std::uint32_t gather_resampled_rows(std::span<const std::uint32_t> pick, std::size_t lo, std::size_t hi,
                                    std::uint32_t run, const double* src, double* dst);

/// The same from normalized log weights, u drawn from rng (out.size() indices).
void systematic_resample(const Eigen::Ref<const Eigen::VectorXd>& normalized_log_w, Rng& rng,
                         std::vector<std::size_t>& out);

}  // namespace hapticloc
