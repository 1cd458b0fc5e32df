#pragma once
// Error and variance curves over test swipes aligned with the feature centre (Figs. 6d, 7, 9, 11,
// 12): each step's L2 error of the filter mean and its particle variance (trace of the covariance)
// are binned by the true thumb position along the swipe relative to the feature centre.
#include <cstddef>
#include <vector>

#include "hapticloc/core/types.hpp"

namespace hapticloc {

struct CurveBin {
  double position = 0.0;       ///< bin centre, inches along the swipe from the feature centre
  std::size_t count = 0;       ///< steps that fell in the bin
  std::size_t swipes = 0;      ///< distinct swipes that contributed
  double mean_error = 0.0;     ///< inches
  double mean_variance = 0.0;  ///< inches^2
  double mean_prior_error = 0.0;  ///< error of the prior's mean at the same steps, inches
};

/// Position of `state` along the swipe direction `dir` (unit vector), relative to `center`.
double position_along_swipe(Point2 state, Point2 center, Point2 dir);

class SwipeCurve {
 public:
  explicit SwipeCurve(double bin_width = 0.05);
  void add(long swipe_key, double position, double error, double variance, double prior_error);
  /// Non-empty bins in increasing position.
  std::vector<CurveBin> bins() const;
  double bin_width() const { return width_; }
  void merge(const SwipeCurve& other);

 private:
  struct Acc {
    std::size_t count = 0;
    double err = 0, var = 0, prior = 0;
    std::vector<long> swipes;
  };
  double width_;
  std::vector<std::pair<long, Acc>> acc_;  // keyed by bin index, kept sorted
  Acc& at(long bin);
};

/// The summary figures of a curve (docs/evaluation.md defines them). Bins with fewer than
/// `min_swipes` contributing swipes are left out of every figure, so a ragged swipe end with one
/// sample cannot set the minimum.
struct CurveSummary {
  double min_mean_error = 0, min_at = 0;
  double window_mean_error = 0, window_mean_variance = 0;        ///< |pos| <= feature radius
  double pre_contact_mean_error = 0, pre_contact_mean_variance = 0;  ///< pos < -feature radius
  double post_contact_mean_error = 0;                             ///< 0 <= pos <= feature radius
  double final_mean_error = 0;                                    ///< last bin
  double prior_mean_error = 0;                                    ///< the prior's mean, all steps
};
CurveSummary summarize(const std::vector<CurveBin>& bins, double feature_radius, std::size_t min_swipes);

}  // namespace hapticloc
