#pragma once
// Pure steps on plain arrays of log weights; tested alone.
#include <vector>

#include "hapticloc/core/types.hpp"

namespace hapticloc {

/// log(sum(exp(v))), stable; -inf for an empty vector or all -inf entries; NaN entries count as -inf.
double log_sum_exp(const Eigen::Ref<const Eigen::VectorXd>& v);

/// Subtracts log_sum_exp so that sum(exp(v)) == 1. Returns the log normalizer (the step's log
/// evidence). If every entry is -inf (or NaN), sets all to -log(n) and returns -inf.
double normalize_log_weights(Eigen::Ref<Eigen::VectorXd> v);

/// 1 / sum(w^2) for normalized log weights.
double effective_sample_size(const Eigen::Ref<const Eigen::VectorXd>& normalized_log_w);

/// Low-variance (systematic) resampling: n = out.size() indices drawn in proportion to
/// exp(normalized_log_w). The last bin is guarded against round-off in the cumulative sum.
void systematic_resample(const Eigen::Ref<const Eigen::VectorXd>& normalized_log_w, Rng& rng,
                         std::vector<std::size_t>& out);

}  // namespace hapticloc
